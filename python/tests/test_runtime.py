"""The GIL is released while a command runs; Ctrl-C stops it and raises KeyboardInterrupt."""
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

import tether
from conftest import BUILD_DIR, SOURCE_DIR, case_path

LONG_SWEEP = dict(analysis_count=2000, analysis_transient_orbits=50, analysis_samples=100)


def test_the_gil_is_released_during_a_run():
    ticks = 0
    t = threading.Thread(target=tether.simulate, kwargs=dict(initial_pitch_rate=5e-5, output_duration=10980.0))
    t.start()
    start = time.monotonic()
    while t.is_alive():
        ticks += 1  # Python bytecode on this thread, while the other one integrates
        time.sleep(0.001)
    t.join()
    elapsed = time.monotonic() - start
    assert elapsed > 0.1 and ticks > 50


INTERRUPTED = """
import os, signal, sys, time, tether
sys.path.insert(0, {tests!r})
from conftest import case_path
signal.signal(signal.SIGINT, signal.default_int_handler)  # even if started with SIGINT ignored
print("running", flush=True)
start = time.monotonic()
try:
    {call}
    print("finished")
except KeyboardInterrupt:
    print(f"interrupted after {{time.monotonic() - start:.1f}} s")
# the interpreter's own Ctrl-C handling is back (a signal left at SIG_DFL would kill us here)
try:
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(5)
except KeyboardInterrupt:
    print("Ctrl-C raises KeyboardInterrupt again")
print("next run:", list(tether.equilibria(model_type="reduced").name))
"""


@pytest.mark.parametrize("call", [
    f"tether.bifurcation(case_path('fig14_bifurcation.ini'), threads=2, **{LONG_SWEEP!r})",
    "tether.simulate(output_duration=1e7, output_interval=10.0)",
    "tether.poincare(analysis_samples=1000000)",
    "tether.lyapunov(analysis_lyapunov_time=1e9, analysis_renormalisation_interval=1e3)",
])
def test_ctrl_c_interrupts_a_long_run(call):
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(tether.__file__)))
    p = subprocess.Popen([sys.executable, "-c", INTERRUPTED.format(tests=os.path.dirname(__file__), call=call)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline() == "running\n"
    time.sleep(1.5)  # into the run
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("interrupted after"), out
    assert float(lines[0].split()[2]) < 10.0  # the run stops within a step, not at its end (minutes)
    assert lines[1:] == ["Ctrl-C raises KeyboardInterrupt again", "next run: ['down', 'up', 'along+', 'along-']"]


def test_the_installed_package_imports(tmp_path):
    """cmake --install puts the package under <prefix>/lib/python3.X/site-packages."""
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", BUILD_DIR, "--prefix", prefix, "--component", "tether_python"],
                   check=True, capture_output=True)
    site = prefix / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    code = "import tether; print(tether.__file__); print(list(tether.equilibria(model_type='reduced').name))"
    p = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=str(site)),
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.splitlines() == [str(site / "tether" / "__init__.py"), "['down', 'up', 'along+', 'along-']"]
