"""What the nodes' parameters share: a descriptor in one call."""

from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


def descriptor(
    description: str,
    kind: int,
    *,
    read_only: bool = False,
    floating: tuple[float, float] | None = None,
    integer: tuple[int, int] | None = None,
    constraints: str = "",
) -> ParameterDescriptor:
    """A ParameterDescriptor of type ``kind`` (``ParameterType.PARAMETER_*``) with its range
    (``floating`` or ``integer``: closed bounds) and constraints text."""
    d = ParameterDescriptor(
        description=description,
        type=kind,
        read_only=read_only,
        additional_constraints=constraints,
    )
    if floating is not None:
        d.floating_point_range = [
            FloatingPointRange(from_value=floating[0], to_value=floating[1], step=0.0)
        ]
    if integer is not None:
        d.integer_range = [IntegerRange(from_value=integer[0], to_value=integer[1], step=1)]
    return d
