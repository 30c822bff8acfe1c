"""The trimmed rotors of the paper's Sec. IV (forward flight), for tests/solver/test_section4.py.

Each case is one ``rotor-sim trim`` (`solver.commands.trim_command`: C81 NACA 0012, Pitt-Peters
inflow, wind-tunnel trim to C_T, beta_1c, beta_1s) of a Sec. IV preset at a flight state, at
the azimuth step `AZIMUTH_STEP_DEG`. `TrimCache` runs each distinct case once and keeps its
result, so that the tests of one module share the baselines (the ratio's denominator: the
blade without an absorber at the same flight state) and the repeated absorber cases.

Also here: `tip_moment_of_offset` (Sec. IV-D, ``M_tip = m_a Omega^2 R x_a``) and
`squared_parabola_minimum`, the tuning frequency of a sweep.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from solver.commands import trim_command

BASELINE = "stiff-inplane-baseline"
ABSORBER_1REV = "stiff-inplane-1rev-absorber"
ABSORBER_2REV = "stiff-inplane-2rev-absorber"

AZIMUTH_STEP_DEG = 1.0
"""1 deg everywhere (docs/section-iv.md: at 2 deg the small 2/rev residuals move by several per
cent)."""

ABSORBER_MASS_KG = 6.0  # Sec. IV-A, both absorbers
ROTOR_SPEED_RAD_S = 300.0 * 2.0 * math.pi / 60.0  # Table 3, 300 rpm
RADIUS_M = 6.0  # Table 3
CHORD_M = 0.4  # Table 3

FLIGHT_KEYS = (
    "advance_ratio",
    "thrust_coefficient",
    "beta1c_deg",
    "beta1s_deg",
    "shaft_angle_deg",
    "air_density",
)
ABSORBER_KEYS = ("absorber_frequency", "absorber_damping", "absorber_chord_offset")


@dataclass(frozen=True)
class Trimmed:
    """The loads of one trimmed case (N m, m; offsets positive toward the leading edge)."""

    preset: str
    case: tuple[tuple[str, float], ...]
    converged: bool
    revolutions: int
    message: str
    harmonics: dict[int, float]
    """Root lag moment amplitude per n/rev, n = 1..4 (N m, hub frame)."""
    tip_lag_moment_mean: float
    offset_mean: float | None
    stroke_peak_to_peak: float | None
    wall_time_s: float

    def harmonic(self, n: int) -> float:
        return self.harmonics[n]


def run_case(preset: str, case: Mapping[str, float], max_revolutions: int | None = None) -> Trimmed:
    """Trim ``preset`` at ``case`` (keys of `FLIGHT_KEYS` and `ABSORBER_KEYS`, the rest at the
    preset's values) and return its loads, converged or not."""
    unknown = set(case) - set(FLIGHT_KEYS) - set(ABSORBER_KEYS)
    if unknown:
        raise ValueError(f"unknown case keys {sorted(unknown)}")
    options: dict[str, Any] = dict(case)  # floats, the keys checked above
    data = trim_command(
        preset,
        azimuth_step_deg=AZIMUTH_STEP_DEG,
        max_revolutions=max_revolutions,
        **options,
    )
    harmonics = {int(n): float(v) for n, v in data["root_lag_moment_harmonics"].items()}
    return Trimmed(
        preset=preset,
        case=tuple(sorted(case.items())),
        converged=bool(data["converged"]),
        revolutions=int(data["revolutions"]),
        message=str(data["message"]),
        harmonics=harmonics,
        tip_lag_moment_mean=float(data["tip_lag_moment_mean"]),
        offset_mean=data["absorber_offset_mean"],
        stroke_peak_to_peak=data["absorber_stroke_peak_to_peak"],
        wall_time_s=float(data["wall_time_s"]),
    )


class TrimCache:
    """Each distinct (preset, case) trimmed once; `trimmed` insists on a converged trim."""

    def __init__(self) -> None:
        self._results: dict[tuple[str, tuple[tuple[str, float], ...]], Trimmed] = {}

    def trimmed(self, preset: str, **case: float) -> Trimmed:
        key = (preset, tuple(sorted(case.items())))
        if key not in self._results:
            self._results[key] = run_case(preset, case)
        result = self._results[key]
        assert result.converged, f"{preset} {case}: {result.message}"
        return result

    def baseline(self, **flight: float) -> Trimmed:
        """The blade without absorber at the flight state (absorber keys are ignored)."""
        return self.trimmed(BASELINE, **{k: v for k, v in flight.items() if k in FLIGHT_KEYS})

    def ratio(self, preset: str, n: int, **case: float) -> float:
        """n/rev root lag moment, ``preset`` at ``case`` over the baseline at its flight state
        (the paper's moment ratio, Sec. IV-A)."""
        return self.trimmed(preset, **case).harmonic(n) / self.baseline(**case).harmonic(n)

    @property
    def results(self) -> list[Trimmed]:
        return list(self._results.values())


def tip_moment_of_offset(offset_m: float) -> float:
    """Sec. IV-D: ``m_a Omega^2 R x_a`` (N m) for the absorber at ``x_a`` from the pitch axis
    (the moment of its centrifugal force about the tip section). The sign is the solver's
    tip lag moment: positive for an absorber behind the pitch axis (``x_a < 0``)."""
    return -ABSORBER_MASS_KG * ROTOR_SPEED_RAD_S**2 * RADIUS_M * offset_m


def squared_parabola_minimum(frequencies: list[float], amplitudes: list[float]) -> float:
    """The frequency of the smallest amplitude of a sweep: the vertex of the parabola
    through the squared amplitudes of the three best consecutive points.

    Near a tuned absorber's optimum the complex n/rev moment is close to linear in the
    tuning, ``M(f) ~ a + b f``, so ``|M|^2`` is a parabola and ``|M|`` a rounded V; a parabola
    through ``|M|`` itself would be biased toward the better neighbour. The best point must be
    interior to the sweep."""
    if len(frequencies) != len(amplitudes) or len(frequencies) < 3:
        raise ValueError("need at least three points, one amplitude per frequency")
    if any(b <= a for a, b in itertools.pairwise(frequencies)):
        raise ValueError("frequencies must be ascending")
    best = min(range(len(amplitudes)), key=amplitudes.__getitem__)
    if best in (0, len(amplitudes) - 1):
        raise ValueError(f"the smallest amplitude is at the end of the sweep ({frequencies[best]})")
    (x0, x1, x2) = frequencies[best - 1 : best + 2]
    (y0, y1, y2) = (a * a for a in amplitudes[best - 1 : best + 2])
    # y = y0 + d01 (x - x0) + curvature (x - x0) (x - x1): zero slope at the vertex
    d01, d12 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    curvature = (d12 - d01) / (x2 - x0)
    if curvature <= 0.0:
        raise ValueError("the three best points do not bracket a minimum")
    return 0.5 * (x0 + x1) - d01 / (2.0 * curvature)
