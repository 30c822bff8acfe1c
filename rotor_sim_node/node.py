"""The ``rotor-sim-node`` entry point.

The node that steps the solver in time is not written yet: the solver it would step is still
being built. Until then this command says so and exits with status 2 instead of pretending.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Run the rotor_sim ROS 2 node (not implemented yet)."""
    del argv
    print(
        "rotor-sim-node: the ROS 2 node is not implemented yet; the interfaces "
        "(rotor_sim_msgs), the recorder round trip and the solver are being built first.",
        file=sys.stderr,
    )
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
