"""Settings every test needs, whether run through ``make test`` or ``pytest`` directly."""

from __future__ import annotations

import os
from pathlib import Path

# rclpy.init fails with "Failed to get logging directory" without a writable log folder.
os.environ.setdefault("ROS_LOG_DIR", str(Path(__file__).resolve().parents[1] / "build" / "ros_log"))

# The solver's matrices are small (about 100 x 100): a multithreaded BLAS only adds thread
# hand-offs (measured here: a 90 x 90 product 1000x slower on a loaded 2-core machine). Set
# before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
