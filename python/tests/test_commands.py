"""The commands from Python: the command line's numbers and files, bit for bit."""
import math
import os
import re
import shutil

import h5py
import numpy as np
import pytest

import tether
from conftest import case_path, datasets, parameters

# A small orbit diagram: reduced model, 6 eccentricities, 5 + 10 perigee passages.
SMALL_SWEEP = {"analysis.count": 6, "analysis.to": 0.35, "analysis.transient_orbits": 5, "analysis.samples": 10}


def test_fig04_periods(cli, tmp_path):
    """Fig. 4 (full n = 20 model, theta'0 = 5e-5 rad/s): the periods the command line prints
    (README: 3168.37 s and 89.54 s), within 0.05% and 0.2% of the paper's 3167.3 s and 89.7 s."""
    case = tether.Case(case_path("fig04_free_oscillation.ini"))
    sim = tether.simulate(case)
    assert sim.run_status == "ok"
    assert sim.time.shape == (10981,) and sim.time[-1] == 10980.0
    p = cli("simulate", case_path("fig04_free_oscillation.ini"), "-o", tmp_path / "fig04.h5")
    lateral = float(re.search(r"lateral period .*?([\d.]+) s", p.stdout).group(1))
    longitudinal = float(re.search(r"longitudinal period .*?([\d.]+) s", p.stdout).group(1))
    assert f"{sim.lateral_period:.2f}" == f"{lateral:.2f}" == "3168.37"
    assert f"{sim.longitudinal_period:.2f}" == f"{longitudinal:.2f}" == "89.54"
    assert abs(sim.lateral_period / 3167.3 - 1) < 5e-4
    assert abs(sim.longitudinal_period / 89.7 - 1) < 2e-3
    assert datasets(tmp_path / "fig04.h5", "/timeseries") == datasets(sim.save(tmp_path / "py.h5"), "/timeseries")
    assert sim.work["rhs_calls"] > 0 and sim.units["pitch"] == "rad"


def test_the_four_equilibria(cli, tmp_path):
    """The reduced model's four equilibria, as `tether equilibria --model.type=reduced` writes
    them, and their known values: theta = 0, pi, +-(pi/2 - l/(2 r0)); the down one's periods."""
    eq = tether.equilibria(model_type="reduced")
    assert list(eq.name) == ["down", "up", "along+", "along-"]
    assert list(eq.type) == ["centre", "centre", "saddle", "saddle"]
    r0 = 6378137.0 + 350e3  # R_E + the default perigee altitude (physics.md §1, §5)
    along = math.pi / 2 - 10e3 / (2 * r0)
    assert eq.pitch == pytest.approx([0.0, math.pi, along, -along], abs=1e-6)
    assert np.nanmax(eq.periods[0]) == pytest.approx(3167.8202, abs=1e-4)
    assert np.nanmin(eq.periods[0]) == pytest.approx(88.8461, abs=1e-4)
    assert eq.y[0] == pytest.approx(-10007.8708, abs=1e-4)
    cli("equilibria", "--model.type=reduced", "-o", tmp_path / "cli.h5")
    assert datasets(tmp_path / "cli.h5") == datasets(eq.save(tmp_path / "py.h5"))


def test_a_small_sweep_is_the_command_lines_bit_for_bit(cli, tmp_path):
    """tether.bifurcation on 2 threads against `tether bifurcation --threads 1`: every dataset
    of /bifurcation (NaNs, statuses, work counters) and every parameter identical."""
    overrides = " ".join(f"--{k}={v}" for k, v in SMALL_SWEEP.items()).split()
    cli("bifurcation", case_path("fig14_bifurcation.ini"), *overrides, "--threads", "1", "--quiet",
        "-o", tmp_path / "cli.h5")
    calls = []
    b = tether.bifurcation(case_path("fig14_bifurcation.ini"), threads=2, progress=lambda d, t: calls.append((d, t)),
                           **{k.replace(".", "_"): v for k, v in SMALL_SWEEP.items()})
    saved = b.save(tmp_path / "py.h5")
    assert datasets(tmp_path / "cli.h5") == datasets(saved)
    assert parameters(tmp_path / "cli.h5") == parameters(saved)
    assert b.pitch.shape == (6, 10) and b.values == pytest.approx(np.linspace(0, 0.35, 6), abs=1e-15)
    assert sorted(calls) == [(i, 6) for i in range(1, 7)]


def test_a_small_map_is_the_command_lines_bit_for_bit(cli, tmp_path):
    """tether.map on 2 threads against `tether map --threads 1`: every dataset of /map identical."""
    axes = {"x": "orbit.eccentricity:0:0.1:2", "y": "initial.pitch:0.01:0.02:2"}
    small = {"model_type": "reduced", "analysis_transient_orbits": 1, "analysis_lyapunov_time": 11000,
             "analysis_renormalisation_interval": 550}
    cli("map", *(f"--map.{k}={v}" for k, v in axes.items()),
        *(f"--{k.replace('_', '.', 1)}={v}" for k, v in small.items()), "--threads", "1", "--quiet",
        "-o", tmp_path / "cli.h5")
    calls = []
    m = tether.map(threads=2, progress=lambda d, t: calls.append((d, t)), **axes, **small)
    assert datasets(tmp_path / "cli.h5", "/map") == datasets(m.save(tmp_path / "py.h5"), "/map")
    assert m.megno.shape == (2, 2) and (m.status == 0).all()
    assert m.to_xarray().megno.dims == ("initial_pitch", "orbit_eccentricity")
    assert sorted(calls) == [(i, 4) for i in range(1, 5)]


def test_a_failing_progress_callback_stops_the_sweep():
    def stop(done, total):
        raise RuntimeError(f"stop after {done} of {total}")

    with pytest.raises(RuntimeError, match="stop after 1 of 6"):
        tether.bifurcation(case_path("fig14_bifurcation.ini"), threads=1, progress=stop,
                           **{k.replace(".", "_"): v for k, v in SMALL_SWEEP.items()})
    # and the next sweep runs: the stop request was cleared
    b = tether.bifurcation(case_path("fig14_bifurcation.ini"), threads=1, analysis_count=2, analysis_samples=3,
                           analysis_transient_orbits=1)
    assert list(b.status) == [0, 0]


def test_a_stopped_sweep_keeps_its_points_and_resumes_to_the_same_bits(tmp_path):
    """A sweep stopped by its progress callback after 2 of 6 points: the exception's note names
    the output whose checkpoint holds them, with the other two points integrated with them in
    the reduced model's lanes (4 kept); resuming there finishes the sweep (2 more points, in a
    half-empty set of lanes) and gives the bits of an uninterrupted sweep, and the checkpoint
    is gone."""
    small = {k.replace(".", "_"): v for k, v in SMALL_SWEEP.items()}

    def stop(done, total):
        if done == 2:
            raise RuntimeError("stop")

    with pytest.raises(RuntimeError) as caught:
        tether.bifurcation(case_path("fig14_bifurcation.ini"), threads=1, progress=stop, **small)
    path = re.search(r"output='([^']+)'", "\n".join(caught.value.__notes__)).group(1)
    assert os.path.exists(path + ".checkpoint")
    calls = []
    resumed = tether.bifurcation(case_path("fig14_bifurcation.ini"), threads=1, output=path, resume=True,
                                 progress=lambda d, t: calls.append((d, t)), **small)
    assert [d for d, _ in calls] == [5, 6]  # 4 from the checkpoint, 2 computed
    whole = tether.bifurcation(case_path("fig14_bifurcation.ini"), threads=1, **small)
    assert datasets(path, "/bifurcation") == datasets(whole.save(tmp_path / "whole.h5"), "/bifurcation")
    assert not os.path.exists(path + ".checkpoint")
    del resumed
    assert os.path.exists(path)  # an output given by the caller is the caller's
    shutil.rmtree(os.path.dirname(path))


def test_poincare_and_lyapunov_are_the_command_lines(cli, tmp_path):
    small = {"model.type": "reduced", "orbit.eccentricity": 0.1, "analysis.transient_orbits": 2,
             "analysis.samples": 20, "analysis.lyapunov_time": 20 * 5480.0}
    words = [f"--{k}={v}" for k, v in small.items()]
    case = tether.Case(small)
    p = tether.poincare(case)
    cli("poincare", *words, "-o", tmp_path / "p.h5")
    assert datasets(tmp_path / "p.h5") == datasets(p.save(tmp_path / "py-p.h5"))
    assert p.pitch.shape == (20,)
    ly = tether.lyapunov(case)
    cli("lyapunov", *words, "-o", tmp_path / "l.h5")
    assert datasets(tmp_path / "l.h5") == datasets(ly.save(tmp_path / "py-l.h5"))
    assert ly.exponents.shape == (5,) and ly["two_trajectory/exponents"].shape == (1,)  # (x, x', y, y', nu)


def test_to_xarray_has_the_hdf5_names_and_units():
    sim = tether.simulate(model_type="reduced", output_duration=100.0)
    ts = sim.to_xarray()
    for name in ("pitch", "pitch_rate", "out_of_plane", "lateral", "longitudinal", "true_anomaly"):
        assert name in ts.data_vars and ts[name].dims == ("time",)
        assert ts[name].attrs["units"] == sim.units[name]
        np.testing.assert_array_equal(ts[name].values, sim[name])
    assert ts.time.attrs["units"] == "s" and ts.pitch.attrs["units"] == "rad"
    eq = tether.equilibria(model_type="reduced").to_xarray()
    assert eq.eigenvalues_real.dims == ("equilibrium", "eigenvalue") and eq.eigenvalues_real.attrs["units"] == "1/s"
    ly = tether.lyapunov(model_type="reduced", orbit_eccentricity=0.1, analysis_transient_orbits=0,
                         analysis_lyapunov_time=5480.0)
    assert "exponents" in ly.to_xarray() and "exponents" in ly.to_xarray("/lyapunov/two_trajectory")
    ens = tether.lyapunov(model_type="reduced", orbit_eccentricity=0.1, analysis_transient_orbits=0,
                          analysis_lyapunov_time=5480.0, analysis_ensemble=3)
    assert ens["ensemble/exponents"].shape == (3, 5) and ens.units["ensemble/mean"] == "1/s"
    np.testing.assert_array_equal(ens["ensemble/exponents"][0], ly.exponents)  # start 0 is the plain run
    assert "mean" in ens.to_xarray("/lyapunov/ensemble")
    orbits = tether.lyapunov(model_type="reduced", orbit_eccentricity=0.1, analysis_transient_orbits=0,
                             analysis_lyapunov_orbits=2, analysis_exponents=1).to_xarray().attrs
    assert orbits["total_time"] == 2 * orbits["orbital_period"]  # lyapunov_time = 0: that many orbits


def test_save_refuses_an_existing_file(tmp_path):
    eq = tether.equilibria(model_type="reduced")
    path = eq.save(tmp_path / "eq.h5")
    with pytest.raises(FileExistsError):
        eq.save(path)
    eq.save(path, force=True)
    with h5py.File(path) as f:
        assert "tether equilibria" in f.attrs["command_line"] and f.attrs["software"] == "tether"


def test_a_bad_request_raises_value_error():
    with pytest.raises(ValueError, match="equilibria exist on a circular orbit only"):
        tether.equilibria(model_type="reduced", orbit_eccentricity=0.1)
    with pytest.raises(ValueError, match="integrator.stepper = rkf78 is not allowed for tether poincare"):
        tether.poincare(model_type="reduced", integrator_stepper="rkf78")


def test_a_failed_integration_keeps_its_samples_and_warns():
    with pytest.warns(RuntimeWarning, match="failed"):
        sim = tether.simulate(model_type="reduced", integrator_max_steps=10, output_duration=1000.0)
    assert sim.run_status.startswith("failed:") and 0 < sim.time.size < 1001
