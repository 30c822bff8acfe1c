"""Settings every test needs, whether run through ``make test`` or ``pytest`` directly."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# rclpy.init fails with "Failed to get logging directory" without a writable log folder.
os.environ.setdefault("ROS_LOG_DIR", str(Path(__file__).resolve().parents[1] / "build" / "ros_log"))

# The solver's matrices are small (about 100 x 100): a multithreaded BLAS only adds thread
# hand-offs (measured here: a 90 x 90 product 1000x slower on a loaded 2-core machine). Set
# before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _openblas_kernels() -> str:
    """The kernels of every loaded OpenBLAS (numpy's and scipy's), e.g. ``Haswell``."""
    import numpy  # noqa: F401  (loads numpy's OpenBLAS)
    import scipy.linalg  # noqa: F401  (and scipy's)
    import threadpoolctl

    names = {i.get("architecture", "?") for i in threadpoolctl.threadpool_info()}
    return ", ".join(sorted(names))


def pytest_report_header() -> str:
    forced = os.environ.get("OPENBLAS_CORETYPE")
    return f"OpenBLAS kernels: {_openblas_kernels()}" + (
        f" (OPENBLAS_CORETYPE={forced})" if forced else ""
    )


def pytest_configure() -> None:
    """Under ``OPENBLAS_CORETYPE`` (`make test-portable`), stop unless OpenBLAS took it: an
    unknown name silently leaves the machine's own kernels, and the run would repeat the
    native one."""
    forced = os.environ.get("OPENBLAS_CORETYPE")
    if not forced:
        return
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    code = "from tests.conftest import _openblas_kernels; print(_openblas_kernels())"
    root = Path(__file__).resolve().parents[1]
    native = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=root, capture_output=True, text=True, check=True
    ).stdout.strip()
    kernels = _openblas_kernels()
    if kernels == native and forced.lower() != native.lower():
        raise pytest.UsageError(
            f"OPENBLAS_CORETYPE={forced} left OpenBLAS on the machine's own kernels ({native}): "
            "not a core type this OpenBLAS knows (e.g. Haswell, Sandybridge, Prescott)"
        )
