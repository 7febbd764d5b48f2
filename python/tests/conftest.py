"""Shared fixtures: the built `tether` program beside the module, and file comparisons.

The ctest python_module sets TETHER_EXECUTABLE, TETHER_SOURCE_DIR and TETHER_BUILD_DIR; run by
hand from the top of a checkout after a build,
    PYTHONPATH=build/release/python /usr/bin/python3 -m pytest python/tests
finds build/release the same way.
"""
import os
import subprocess

import h5py
import numpy as np
import pytest

SOURCE_DIR = os.environ.get("TETHER_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
BUILD_DIR = os.environ.get("TETHER_BUILD_DIR", os.path.join(SOURCE_DIR, "build", "release"))
EXECUTABLE = os.environ.get("TETHER_EXECUTABLE", os.path.join(BUILD_DIR, "sweeps", "tether"))


def case_path(name):
    return os.path.join(SOURCE_DIR, "sweeps", "cases", name)


def run_cli(*args, check=True):
    """Runs the tether program; returns the CompletedProcess (text)."""
    p = subprocess.run([EXECUTABLE, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"tether {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
    return p


def datasets(path, group="/"):
    """{name: (raw bytes, dtype, shape, attributes)} of every dataset under group: equal means
    bit for bit equal (NaNs included)."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj.asstr()[()] if h5py.check_string_dtype(obj.dtype) else obj[()]
                raw = repr(data.tolist()) if h5py.check_string_dtype(obj.dtype) else np.ascontiguousarray(data).tobytes()
                attrs = {k: repr(v) for k, v in obj.attrs.items() if k not in ("DIMENSION_LIST", "REFERENCE_LIST")}
                out[name] = (raw, str(obj.dtype), obj.shape, attrs)
        f[group].visititems(visit)
    return out


def parameters(path):
    with h5py.File(path, "r") as f:
        return {k: repr(v) for k, v in f["parameters"].attrs.items()}


@pytest.fixture
def cli():
    if not os.access(EXECUTABLE, os.X_OK):
        pytest.fail(f"the tether program {EXECUTABLE} is not built (cmake --build build/release --target tether)")
    return run_cli
