"""The shipped sample recording (recordings/samples/, made by ``make sample-recording``):
an independent reader (rosbags' AnyReader) reads its topics, and today's solver reproduces it
(``replay --resimulate``). A failure of the second after an intended change of the solver's
results means: regenerate the sample with ``make sample-recording``."""

from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from rotor_sim_node.resimulate import resimulate

STEPS = round(2.0 / (4.0 / 360.0 / 5.0))
"""2 simulated seconds at 4 deg and 300 rpm (5 rev/s): 900 steps, each published."""
SAMPLE = Path(__file__).resolve().parents[2] / "recordings/samples/baseline-1rev-absorber-4deg.mcap"


def test_the_sample_reads_with_rosbags() -> None:
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([SAMPLE], default_typestore=typestore) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert reader.duration > 0
    expected = {
        "/rotor_loads", "/absorber_state", "/blade_deflection", "/root_wrench",
        "/load_harmonics", "/trim_state", "/clock", "/diagnostics",
    }  # fmt: skip
    assert expected <= set(counts)
    assert counts["/rotor_loads"] == STEPS


@pytest.mark.slow
@pytest.mark.numerics  # bit for bit on any kernels: the solver's own arithmetic decides
def test_the_sample_is_reproduced_by_the_solver() -> None:
    report = resimulate(SAMPLE)
    assert report.matches, (
        "the solver no longer reproduces recordings/samples/: if its results changed on "
        f"purpose, run `make sample-recording`; report: {report.to_json()}"
    )
    assert report.topics["rotor_loads"].compared == STEPS
