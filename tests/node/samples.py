"""Sample messages with a distinct value in every field, for round-trip tests.

The values are generated from the message's own field list, so a field added to a ``.msg``
file is covered without touching the tests.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotor_sim_node.interfaces import message_class

_INTS = {"uint8": 255, "int8": 127, "uint16": 65535, "int16": 32767, "uint32": 2**32 - 1}
_INTS |= {"int32": 2**31 - 1, "uint64": 2**64 - 1, "int64": 2**63 - 1, "byte": 255, "char": 255}


def sample_message(type_name: str, seed: int = 0) -> Any:
    """An instance of ``type_name`` whose every field holds a distinct, non-default value."""
    rng = np.random.default_rng(seed)
    return _fill(message_class(type_name)(), rng, 0)


def _fill(message: Any, rng: np.random.Generator, depth: int) -> Any:
    for index, (name, type_text) in enumerate(message.get_fields_and_field_types().items()):
        value = getattr(message, name)
        if hasattr(value, "get_fields_and_field_types"):
            _fill(value, rng, depth + 1)
            continue
        if type_text.startswith("sequence<double") or type_text.startswith("double["):
            length = 3 + index + depth
            setattr(
                message, name, (rng.standard_normal(length) * 10.0 ** rng.integers(-3, 5)).tolist()
            )
        elif type_text == "double" or type_text == "float":
            # a value with all 53 mantissa bits used, negative for odd fields
            setattr(message, name, float((-1) ** index * (index + 1 + rng.random()) * 1e3))
        elif type_text == "boolean":
            setattr(message, name, True)
        elif type_text == "string":
            setattr(message, name, f"{name}-{rng.integers(1_000_000)}")
        elif type_text in _INTS or type_text in {"octet"}:
            top = _INTS.get(type_text, 255)
            if name == "tuning_mode":  # an enumeration: use a defined non-zero value
                setattr(message, name, 1)
            else:
                setattr(message, name, int(rng.integers(1, top, endpoint=True)))
        else:
            raise TypeError(f"sample_message does not know field type {type_text!r} ({name})")
    return message


def assert_same_message(expected: Any, got: Any, path: str = "") -> None:
    """Field-by-field equality of a ROS 2 message and any object with the same attributes.

    ``got`` may be an rclpy message or a ``rosbags`` dataclass (arrays as numpy arrays).
    Floats must be bit-identical: the transports are lossless.
    """
    for name in expected.get_fields_and_field_types():
        want = getattr(expected, name)
        have = getattr(got, name)
        where = f"{path}.{name}" if path else name
        if hasattr(want, "get_fields_and_field_types"):
            assert_same_message(want, have, where)
        elif isinstance(want, str | bool | int | float):
            assert type(have) is not type(None), where
            assert have == want, f"{where}: {have!r} != {want!r}"
        else:
            np.testing.assert_array_equal(np.asarray(have), np.asarray(want), err_msg=where)
