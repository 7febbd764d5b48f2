"""The paper's Fig. 4 two-orbit run in SciPy: the peer that scripts/bench times tether against.

The full n = 20 lumped-mass model of physics.md §3 in its ideal form (point gravity and the
Kelvin-Voigt tension with slack; no J2, drag, solar pressure or heating), written as a
competent numpy user would write it: one vectorised RHS over (N, 3) arrays, integrated with
scipy.integrate.solve_ivp(method="DOP853", rtol=1e-10, atol=1e-10).

The state layout is tether's (libtether/include/tether/models/full_model.hpp), Encke-style:
    x = [r_M, rho_1 .. rho_{n+1} | v_M, rhodot_1 .. rhodot_{n+1}]     (N = n + 2 nodes)
M's inertial position and velocity, every other node relative to M. The initial state and the
parameters are read from a tether output: `tether simulate CASE --output.full_state=true`
stores the state at every sample in /timeseries/state and every resolved case key in
/parameters, so both programs start from the same bits and the same case.

It then compares its trajectory with tether's at the same sample times and prints
    scipy_cpu_s=...   CPU time of solve_ivp alone (time.process_time)
    scipy_nfev=...    RHS evaluations
    max_dpitch=...    largest |theta_scipy - theta_tether| over the samples [rad]
    end_dpitch=...    the same at the last sample [rad]
    max_drho_s=...    largest |rho_S,scipy - rho_S,tether|, S's position relative to M [m]
and exits with status 1 if max_dpitch exceeds --tolerance (1e-11 rad) or max_drho_s exceeds
--distance-tolerance (1e-6 m). Why those values (results/BENCHMARKS.md, "Fig. 4 against SciPy"):
tether's own runs at rtol = atol = 1e-8, 1e-9 and 1e-10 differ from its 1e-12 run by 1.2-1.5e-13
rad in pitch (the round-off floor of the pitch, computed from M's 6.7e6 m coordinates) and, at
1e-10, by 1.2e-8 m in rho_S; the bounds leave a margin of 70-80 over those. A model error is
far above them: EA changed by 1e-5 of itself moves the pitch by 3.5e-9 rad and rho_S by 3.3e-4 m.

Usage: /usr/bin/python3 scripts/fig04_scipy.py REFERENCE.h5 [--tolerance RAD] [--distance-tolerance M]
"""
import argparse
import sys
import time

import h5py
import numpy as np
from scipy.integrate import solve_ivp

MU = 3.986e14  # μ_E [m^3/s^2], physics.md §1 (tether's constants.hpp)


def read_reference(path):
    with h5py.File(path, "r") as f:
        if "state" not in f["timeseries"]:
            sys.exit(f"{path}: no /timeseries/state; run tether simulate with --output.full_state=true")
        par = dict(f["parameters"].attrs)
        for key, expected in (("model.type", "full"), ("environment.j2", "false"), ("environment.drag", "false"),
                              ("environment.solar_pressure", "false"), ("environment.heating", "false")):
            value = par[key].decode() if isinstance(par[key], bytes) else str(par[key])
            if value != expected:
                sys.exit(f"{path}: {key} = {value}; this program models only the ideal full model ({key} = {expected})")
        ts = f["timeseries"]
        return par, ts["time"][:], ts["state"][:], ts["pitch"][:]


class IdealTether:
    """RHS of the ideal lumped-mass model, in tether's state layout."""

    def __init__(self, par):
        n = int(par["model.nodes"])
        self.N = n + 2
        le = par["tether.length"] / n
        self.EA = par["tether.youngs_modulus"] * par["tether.area"]
        self.alpha = par["tether.damping"]
        mass = np.full(self.N, par["tether.linear_density"] * le)
        mass[0], mass[-1] = par["satellites.mother_mass"], par["satellites.sub_mass"]
        self.inv_mass = 1.0 / mass[:, None]
        self.natural = np.full(n + 1, le)  # segment j joins nodes j-1 and j: l_e/2, l_e, ..., l_e/2
        self.natural[0] = self.natural[-1] = 0.5 * le
        self.nfev = 0

    def __call__(self, t, x):
        self.nfev += 1
        N = self.N
        pos = x[: 3 * N].reshape(N, 3)
        vel = x[3 * N:].reshape(N, 3)
        rel, rel_v = pos.copy(), vel.copy()
        rel[0] = rel_v[0] = 0.0                     # node 0 is M itself
        r = rel + pos[0]                            # inertial positions
        d = rel[1:] - rel[:-1]                      # segment vectors, upper node -> lower node
        dv = rel_v[1:] - rel_v[:-1]
        ell = np.sqrt(np.einsum("ij,ij->i", d, d))
        strain = ell / self.natural - 1.0
        P = self.EA * (strain + self.alpha * np.einsum("ij,ij->i", d, dv) / (ell * self.natural))
        P = np.where((strain > 0.0) & (P > 0.0), P, 0.0)  # slack: a tether cannot push
        pull = (P / ell)[:, None] * d
        force = np.zeros((N, 3))
        force[:-1] += pull                          # each end pulled toward the other
        force[1:] -= pull
        r2 = np.einsum("ij,ij->i", r, r)
        acc = -MU * r / (r2 * np.sqrt(r2))[:, None] + force * self.inv_mass
        acc[1:] -= acc[0]                           # relative to M
        return np.concatenate((vel.ravel(), acc.ravel()))


def pitch(x, N):
    """θ = atan2(ρ_x, −ρ_y) of S in M's orbital frame (y = r̂_M, z = ĥ, x = y × z), per sample."""
    rM, vM = x[:, 0:3], x[:, 3 * N:3 * N + 3]
    rho = x[:, 3 * (N - 1):3 * N]
    y = rM / np.linalg.norm(rM, axis=1)[:, None]
    h = np.cross(rM, vM)
    z = h / np.linalg.norm(h, axis=1)[:, None]
    xo = np.cross(y, z)
    return np.arctan2(np.einsum("ij,ij->i", rho, xo), -np.einsum("ij,ij->i", rho, y))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reference", help="tether simulate output of the Fig. 4 case with output.full_state=true")
    parser.add_argument("--tolerance", type=float, default=1e-11, help="largest |Δθ| accepted [rad]")
    parser.add_argument("--distance-tolerance", type=float, default=1e-6, help="largest |Δρ_S| accepted [m]")
    parser.add_argument("--rtol", type=float, default=1e-10)
    parser.add_argument("--atol", type=float, default=1e-10)
    args = parser.parse_args()

    par, t_samples, states_tether, pitch_tether = read_reference(args.reference)
    model = IdealTether(par)
    start = time.process_time()
    sol = solve_ivp(model, (t_samples[0], t_samples[-1]), states_tether[0], method="DOP853", rtol=args.rtol,
                    atol=args.atol, t_eval=t_samples)
    cpu = time.process_time() - start
    if not sol.success:
        sys.exit(f"solve_ivp failed: {sol.message}")
    states = sol.y.T
    dpitch = np.abs(pitch(states, model.N) - pitch_tether)
    S = slice(3 * (model.N - 1), 3 * model.N)  # S relative to M
    drho = np.linalg.norm(states[:, S] - states_tether[:, S], axis=1)
    print(f"scipy_cpu_s={cpu:.3f}")
    print(f"scipy_nfev={sol.nfev}")
    print(f"samples={len(t_samples)}")
    print(f"max_dpitch={dpitch.max():.3e}")
    print(f"end_dpitch={dpitch[-1]:.3e}")
    print(f"max_drho_s={drho.max():.3e}")
    print(f"end_pitch_scipy={pitch(sol.y.T[-1:], model.N)[0]:.15e}")
    print(f"end_pitch_tether={pitch_tether[-1]:.15e}")
    failed = False
    if not dpitch.max() <= args.tolerance:
        print(f"fig04_scipy: |Δθ| = {dpitch.max():.3e} rad exceeds --tolerance {args.tolerance:g} rad", file=sys.stderr)
        failed = True
    if not drho.max() <= args.distance_tolerance:
        print(f"fig04_scipy: |Δρ_S| = {drho.max():.3e} m exceeds --distance-tolerance {args.distance_tolerance:g} m",
              file=sys.stderr)
        failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
