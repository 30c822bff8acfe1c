"""Per-revolution loads: harmonics 1..H/rev, mean and peak-to-peak of the step outputs
(paper Sec. II-G), and the periodicity test that says when they have settled.

`RevolutionRecorder.push(outputs)` takes the `solver.simulation.Outputs` of every azimuth step;
after the last step of each revolution it returns a `RevolutionSummary`: for each channel the
mean and the n/rev amplitude and phase in the convention of `solver.harmonics` (``x(psi) =
mean + sum a_n cos(n psi + phase_n)``, psi the blade azimuth, zero over the tail) and the
peak-to-peak over the revolution's samples. The summary's ``change`` is the largest change of
any channel's harmonics from the revolution before, relative to that channel's largest
harmonic (`solver.harmonics.steady_state_reached`'s measure); the response is taken as
periodic once it is below ``rtol`` (default 1e-3). These are the numbers of LoadHarmonics.msg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver.harmonics import HarmonicContent, harmonic_content
from solver.validation import check_integer, check_real

FloatArray = NDArray[np.float64]

CHANNELS = (
    "root_lag_moment_hub_nm",
    "root_flap_moment_hub_nm",
    "root_torsion_moment_hub_nm",
    "root_lag_moment_blade_nm",
    "root_flap_moment_blade_nm",
    "root_torsion_moment_blade_nm",
    "tip_lag_moment_nm",
    "stroke_m",
)
"""The outputs recorded by default (N m, m)."""


@dataclass(frozen=True)
class RevolutionSummary:
    """One completed revolution.

    Attributes
    ----------
    revolution : int
        Index of the revolution (0 = the first one recorded).
    end_time_s : float
        Simulation time at its last step (s).
    rotor_speed_rad_s : float
        Omega in force at its last step (rad/s).
    channels : tuple of str
    harmonics : HarmonicContent
        Of every channel (channel axis last): ``mean``, ``amplitude[n]``, ``phase[n]`` (n/rev,
        rad), ``peak_to_peak``; units of each channel.
    change : float
        Periodicity measure against the revolution before (-), inf for the first.
    """

    revolution: int
    end_time_s: float
    rotor_speed_rad_s: float
    channels: tuple[str, ...]
    harmonics: HarmonicContent
    change: float

    @property
    def on_stop_fraction(self) -> float:
        """The fraction of the revolution's steps with the absorber beyond one of its stops
        (-, the mean of the ``on_stop`` channel); NaN when that channel is not recorded."""
        if "on_stop" not in self.channels:
            return math.nan
        return float(self.harmonics.mean[self.channels.index("on_stop")])

    def of(self, channel: str) -> dict[str, float | list[float]]:
        """Plain data of one channel: mean, amplitudes and phases of 1..H/rev, peak-to-peak."""
        k = self.channels.index(channel)
        h = self.harmonics
        return {
            "mean": float(h.mean[k]),
            "amplitude": [float(a) for a in h.amplitude[1:, k]],
            "phase_rad": [float(p) for p in h.phase[1:, k]],
            "peak_to_peak": float(h.peak_to_peak[k]),
        }


class RevolutionRecorder:
    """Collects the step outputs of each revolution (module docstring).

    Parameters
    ----------
    steps_per_revolution : int
        Azimuth steps in one revolution (360 for 1 deg steps); the harmonics need more than
        ``2 n_harmonics``.
    n_harmonics : int
        H, the highest n/rev reported (4 by default, as the paper's loads).
    channels : tuple of str
        Output field names recorded (`CHANNELS` by default; NaN fields, the absorber's without
        absorber, give NaN harmonics).
    """

    def __init__(
        self,
        steps_per_revolution: int,
        n_harmonics: int = 4,
        channels: tuple[str, ...] = CHANNELS,
    ) -> None:
        self.steps = check_integer(steps_per_revolution, "steps_per_revolution", minimum=3)
        self.n_harmonics = check_integer(
            n_harmonics, "n_harmonics", minimum=1, maximum=(self.steps - 1) // 2
        )
        self.channels = tuple(channels)
        self._samples = np.zeros((self.steps, len(self.channels)))
        self._count = 0
        self._psi0 = 0.0
        self._revolution = 0
        self._previous: HarmonicContent | None = None
        self.last_changes: FloatArray | None = None
        """Per channel, the change of the last revolution's harmonics from the one before
        (relative to the channel's largest harmonic; NaN for a channel without any)."""

    @classmethod
    def for_azimuth_step(cls, azimuth_step_deg: float, **kwargs) -> RevolutionRecorder:
        """The recorder of a simulation stepping ``azimuth_step_deg`` (360 / step an integer)."""
        step = check_real(azimuth_step_deg, "azimuth_step_deg", minimum=0.0, exclusive_minimum=True)
        steps = 360.0 / step
        if abs(steps - round(steps)) > 1e-9 * steps:
            raise ValueError(f"360 deg is not a whole number of {step} deg steps")
        return cls(round(steps), **kwargs)

    def restart(self) -> None:
        """Start the next revolution at the next push (the samples so far are dropped; the
        last completed revolution stays the reference of the periodicity measure)."""
        self._count = 0

    def push(self, outputs) -> RevolutionSummary | None:
        """Record one step's outputs; the summary when it completes a revolution, else None."""
        if self._count == 0:
            self._psi0 = float(outputs.azimuth_rad)
        row = self._samples[self._count]
        for k, name in enumerate(self.channels):
            row[k] = getattr(outputs, name)
        self._count += 1
        if self._count < self.steps:
            return None
        self._count = 0
        h = harmonic_content(self._samples, self.steps, self.n_harmonics, psi0=self._psi0)
        change = math.inf
        if self._previous is not None:
            scale = np.max(np.abs(h.coefficients), axis=0)
            diff = np.max(np.abs(h.coefficients - self._previous.coefficients), axis=0)
            with np.errstate(invalid="ignore", divide="ignore"):
                relative = np.where(scale > 0.0, diff / scale, 0.0)
            change = float(np.nanmax(relative)) if np.any(np.isfinite(relative)) else math.inf
            self.last_changes = np.where(np.isfinite(scale) & (scale > 0.0), relative, np.nan)
        self._previous = h
        summary = RevolutionSummary(
            revolution=self._revolution,
            end_time_s=float(outputs.time_s),
            rotor_speed_rad_s=float(outputs.inputs.rotor_speed_rad_s),
            channels=self.channels,
            harmonics=h,
            change=change,
        )
        self._revolution += 1
        return summary
