"""Checks a scripts/reproduce-paper output folder: every figure exists and is a valid PNG of
reasonable size, and REPRODUCTION.md has a filled row for every paper quantity (physics.md §8).

usage: check_reproduction.py OUTPUT_DIR
"""
import os
import struct
import sys

FIGURES = [
    "fig03_equilibrium", "fig04_free_oscillation", "fig05_down_small", "fig06_down_pi50", "fig07_up",
    "fig08_along_plus", "fig09_along_minus", "fig10_density", "fig11_temperature", "fig12_lateral",
    "fig13_longitudinal", "fig14_bifurcation", "fig15_e0218", "fig16_e3625",
]
# One fragment per quantity of physics.md §8 that the table must carry.
QUANTITIES = [
    "orbital period", "free lateral period, θ̇0", "free lateral period (analytic)", "free longitudinal period (numerical)",
    "free longitudinal period (analytic", "along-orbit equilibria", "down and up equilibria",
    "lateral amplitude of S, J2", "lateral amplitude of S, drag", "lateral amplitude of S, solar pressure",
    "lateral amplitude of S, heating", "longitudinal oscillation of S, J2", "longitudinal oscillation of S, drag",
    "longitudinal oscillation of S, solar pressure", "longitudinal oscillation of S, heating",
    "heating: temperature", "e = 0.0218", "e = 0.3625", "onset of chaos",
]


def check_png(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    width, height = struct.unpack(">II", head[16:24])
    assert width >= 600 and height >= 300, f"{path} is only {width}x{height}"
    assert os.path.getsize(path) > 20_000, f"{path} is suspiciously small ({os.path.getsize(path)} bytes)"


def check_table(path):
    rows = [line for line in open(path, encoding="utf-8") if line.startswith("| ") and not line.startswith("| quantity")]
    for fragment in QUANTITIES:
        matching = [r for r in rows if fragment in r]
        assert matching, f"REPRODUCTION.md has no row for '{fragment}'"
        cells = [c.strip() for c in matching[0].strip().strip("|").split("|")]
        assert len(cells) == 5 and all(cells) and "nan" not in cells[2].lower(), f"empty cell in: {matching[0]}"


def main(out):
    for name in FIGURES:
        check_png(os.path.join(out, "figures", name + ".png"))
    check_table(os.path.join(out, "REPRODUCTION.md"))
    print(f"{len(FIGURES)} figures and {len(QUANTITIES)} table rows checked")


if __name__ == "__main__":
    main(sys.argv[1])
