"""Settings every test needs, whether run through ``make test`` or ``pytest`` directly."""

from __future__ import annotations

import os
from pathlib import Path

# rclpy.init fails with "Failed to get logging directory" without a writable log folder.
os.environ.setdefault("ROS_LOG_DIR", str(Path(__file__).resolve().parents[1] / "build" / "ros_log"))
