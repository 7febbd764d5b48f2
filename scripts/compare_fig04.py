"""Prints the Fig. 4 periods measured from a `tether simulate` file next to the paper's values.

The periods come from interpolated upward zero crossings: of the lateral displacement x of S
for the lateral period, and of the rate of the longitudinal displacement for the longitudinal
period (the same method as the C++ tests, analysis/periods.hpp).
"""
import sys

import h5py
import numpy as np


def upward_crossings(t, y):
    i = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    return t[i] + (t[i + 1] - t[i]) * (-y[i]) / (y[i + 1] - y[i])


def mean_period(c):
    return (c[-1] - c[0]) / (len(c) - 1) if len(c) > 1 else float("nan")


def main(path):
    with h5py.File(path, "r") as f:
        ts = f["timeseries"]
        t = ts["time"][:]
        lateral = mean_period(upward_crossings(t, ts["lateral"][:]))
        longitudinal = mean_period(upward_crossings(t, np.gradient(ts["longitudinal"][:], t)))
    rows = [("lateral period", lateral, 3167.3), ("longitudinal period", longitudinal, 89.7)]
    print(f"{'quantity':<22}{'tether':>12}{'paper':>12}{'difference':>12}")
    for name, ours, paper in rows:
        print(f"{name:<22}{ours:>10.2f} s{paper:>10.1f} s{100 * (ours - paper) / paper:>+11.3f}%")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/fig04.h5")
