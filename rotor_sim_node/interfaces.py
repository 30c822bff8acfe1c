"""The ROS 2 interfaces rotor-sim carries, by name, and their rosbag2 schema text.

The message classes come from ``rotor_sim_msgs``, which ``pip install`` builds from
``msg_defs/`` into the environment. The schema text is what rosbag2 writes into an MCAP file
for a ``ros2msg`` schema: the type's ``.msg`` file, then each type it depends on after a line of
80 ``=`` as ``MSG: pkg/Name`` (without ``/msg/``), depth first, each type once.
"""

from __future__ import annotations

import importlib
import os
import re
import sysconfig
from functools import cache
from pathlib import Path
from typing import Any

#: Every message type of rotor_sim_msgs, as ``pkg/msg/Name``.
ROTOR_SIM_MESSAGE_TYPES: tuple[str, ...] = (
    "rotor_sim_msgs/msg/PitchControl",
    "rotor_sim_msgs/msg/FlightState",
    "rotor_sim_msgs/msg/AbsorberCommand",
    "rotor_sim_msgs/msg/RotorLoads",
    "rotor_sim_msgs/msg/AbsorberState",
    "rotor_sim_msgs/msg/BladeDeflection",
    "rotor_sim_msgs/msg/LoadHarmonics",
    "rotor_sim_msgs/msg/TrimState",
)

_PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 "
    "string wstring".split()
)
_SEPARATOR = "=" * 80


def _split_type_name(type_name: str) -> tuple[str, str]:
    """``'pkg/msg/Name'`` or ``'pkg/Name'`` -> ``('pkg', 'Name')``."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a ROS 2 message type name: {type_name!r} (expected 'pkg/msg/Name')")


def message_class(type_name: str) -> Any:
    """The Python class of a message type given as ``pkg/msg/Name``."""
    package, name = _split_type_name(type_name)
    module = importlib.import_module(f"{package}.msg")
    try:
        return getattr(module, name)
    except AttributeError:
        raise ValueError(f"package {package!r} has no message {name!r}") from None


def type_name_of(message: Any) -> str:
    """``pkg/msg/Name`` of a message instance or class."""
    cls = message if isinstance(message, type) else type(message)
    package = cls.__module__.split(".")[0]
    return f"{package}/msg/{cls.__name__}"


def _prefixes() -> list[Path]:
    """Install prefixes holding ROS packages: ``AMENT_PREFIX_PATH``, then this environment's.

    The ROS 2 wheels and ``pip install`` of rotor-sim lay packages out under the environment
    prefix (``<prefix>/share/<package>``), so no ROS set-up script is needed.
    """
    listed = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [*listed, Path(sysconfig.get_paths()["data"])]


@cache
def msg_file_text(type_name: str) -> str:
    """The installed ``.msg`` file of a type, as text."""
    package, name = _split_type_name(type_name)
    candidates = [prefix / "share" / package / "msg" / f"{name}.msg" for prefix in _prefixes()]
    for path in candidates:
        if path.is_file():
            return path.read_text()
    raise FileNotFoundError(
        f"no .msg file for {package}/msg/{name}; looked in: " + ", ".join(map(str, candidates))
    )


def _field_types(package: str, text: str) -> list[tuple[str, str]]:
    """Non-primitive field types of a ``.msg`` text, as (package, Name), in order."""
    found = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or "=" in line.split()[0] or len(line.split()) < 2:
            continue
        if re.match(r"^\S+\s+[A-Z][A-Z0-9_]*\s*=", line):  # a constant
            continue
        base = re.sub(r"\[.*\]$", "", line.split()[0])  # drop array bounds
        base = re.sub(r"<=\d+$", "", base)  # bounded strings
        if base in _PRIMITIVES:
            continue
        if "/" in base:
            dep_package, dep_name = _split_type_name(base)
        else:
            dep_package, dep_name = ("std_msgs", "Header") if base == "Header" else (package, base)
        found.append((dep_package, dep_name))
    return found


@cache
def ros2msg_schema(type_name: str) -> str:
    """The rosbag2 ``ros2msg`` schema text of a type, its dependencies appended.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Name``, e.g. ``rotor_sim_msgs/msg/RotorLoads``.
    """
    package, name = _split_type_name(type_name)
    main = msg_file_text(f"{package}/msg/{name}")
    seen: set[tuple[str, str]] = {(package, name)}
    parts = [main.rstrip("\n")]

    def visit(dep_package: str, text: str) -> None:
        for dep in _field_types(dep_package, text):
            if dep in seen:
                continue
            seen.add(dep)
            dep_text = msg_file_text(f"{dep[0]}/msg/{dep[1]}")
            parts.append(f"{_SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{dep_text.rstrip(chr(10))}")
            visit(dep[0], dep_text)

    visit(package, main)
    return "\n".join(parts) + "\n"
