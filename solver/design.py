"""Absorber design search (``rotor-sim design``): the absorber tuning with the lowest worst-case
root lag moment whose motion fits the blade's cavity.

The paper (Sec. IV-B to IV-D) warns that the best tuning depends on the flight state ("the
worst design working states of the absorber should be paid attention to") and that the stroke
is limited by the cavity in the blade. The search therefore solves

    minimise over x = (f_a0, zeta_a[, y_a0])   J(x) = max_k  A_n,k(x)
    subject to                                 E_k(x) <= E_max  for every state k,

with ``A_n,k`` the amplitude (N m) of the n/rev harmonic of the root lag moment in the hub frame
(``--analysis trim``) or of the forcing-frequency harmonic of the root lag moment
(``--analysis shake``, the nonrotating Sec. III blade) in state ``k`` of the given set
(flight states, or forcing frequencies for shake), ``f_a0`` the absorber's nonrotating
frequency (Hz), ``zeta_a`` its damping ratio (-), ``y_a0`` its initial chordwise position
(m, + toward the leading edge; optional, trim only) and the absorber mass fixed.

Stroke limit
------------
The cavity is an interval ``[c - E_max, c + E_max]`` of chordwise positions (m), ``c`` its
centre (``cavity_centre_m``, default the preset absorber's initial position) and ``E_max`` the
``--max-stroke``. The constrained quantity is the excursion from the centre,

    E_k = |ybar_k - c| + s_k / 2        (m),

with ``s_k`` the stroke peak to peak and ``ybar_k`` the mean chordwise position over the period:
the static offset (the centrifugal pull of the coned, lagged tip, about 9 % chord backward on
the 1/rev absorber, Fig. 20) counts as much as the vibration. It is the largest excursion
exactly when the motion is symmetric about its mean (a single harmonic, as the absorber's
nearly is); the trim reports only the peak to peak and the mean. In the nonrotating shake
there is no centrifugal offset: ``ybar`` is the initial position.

Method
------
1. A coarse grid over the box (frequency linear, damping logarithmic, position linear), every
   design in every state, on Dask through `solver.sweep.run_sweep` (rows of the
   ``shake_command`` / ``trim_command`` of each point; trims warm-started by the sweep module
   when it offers it); a LocalCluster made once for the whole search, or a scheduler by address,
   or serial with ``workers=0``.
2. From the best feasible grid design, a bounded local refinement by COBYQA
   (`scipy.optimize.minimize`, derivative-free, explicit constraints) in coordinates scaled to
   the unit box, each new design one run per state, alternating two forms of the problem:
   the epigraph ``min t  s.t.  t >= A_k(x) / J_0, E_k(x) / E_max <= 1`` (each state's
   amplitude a smooth constraint: the kinked max is never modelled) and the direct
   ``min max_k A_k(x) / J_0  s.t.  E_k(x) / E_max <= 1``. Each run ends at a trust radius of
   `FINAL_RADIUS` (of the box) and the next starts from the best feasible design so far with
   half the previous radius, until both forms in a row gain less than `RESTART_GAIN` or
   ``max_evaluations`` designs are spent. Why both: on the two-mass tuned-mass damper (the
   test's twin, 48 cases of mass ratio, grid, box and stroke limit) the epigraph alone
   stalled up to 4 % above the optimum when the stroke limit was active, the direct form
   alone up to 2 % when it was not; alternating, 0.25 % on average, in about 50 designs with
   the grid. The refinement is local: the worst case over a few discrete states can have more
   than one minimum (the 7-frequency band of the test has two for a mass ratio of 0.2, 3 %
   apart), and the coarse grid decides which is refined; a finer ``grid`` lowers that risk.
   Last, a search along the cavity limit: the excursion of the 1/rev absorber changes little
   with damping until the static offset and the stroke fit, then fast, and the refinement's
   models of that constraint can leave it stranded well inside or just outside (the case
   that showed it: docs/design.md). So the segment from the best feasible design to the
   infeasible design of lowest worst moment is bisected for the limit, up to
   `BOUNDARY_EVALUATIONS` more designs.
3. The result is the best feasible design of all evaluated (grid and refinement); the
   trade-off curve is the Pareto front of the evaluated designs: the lowest worst-case moment
   found for each allowed excursion.

A design whose run fails in any state (an error, or a trim that did not converge, as near the
1/rev absorber's coupled resonance) has no worst case: it is never chosen and the refinement
sees it as infeasible.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from solver.params import BladeModel, ParameterError
from solver.sweep import ALIASES, Vary, local_cluster, option_names, parse_vary, run_sweep

__all__ = [
    "DESIGN_ANALYSES",
    "Design",
    "DesignResult",
    "Evaluation",
    "design_rows",
    "pareto_front",
    "parse_flight",
    "parse_range",
    "parse_values",
    "plot_tradeoff",
    "run_design",
    "state_label",
]

DESIGN_ANALYSES = ("trim", "shake")
TUNED_FREQUENCY_BOX = (0.85, 1.02)
"""Default frequency range of a trim search, in units of `tuned_frequency_hz` (-)."""
SHAKE_FREQUENCY_BOX = (0.6, 1.05)
"""Default frequency range of a shake search, in units of the bare blade's 1L frequency (-)."""
DAMPING_BOX = (0.005, 0.4)
"""Default damping-ratio range (-), searched on a logarithmic axis."""
GRID = {2: (4, 4), 3: (3, 3, 3)}
"""Default grid points per axis: frequency, damping[, chordwise position]."""
MAX_EVALUATIONS = 30
"""Default budget of the local refinement (designs)."""
FINAL_RADIUS = 0.01
"""COBYQA's final trust radius in the unit box (-): 1 % of each range."""
RESTART_GAIN = 1e-4
"""A COBYQA run gains when it lowers the best feasible worst moment by more than this (relative
to the grid's best, -); the refinement stops after a run of each form without gain."""
BOUNDARY_EVALUATIONS = 8
"""Designs of the final search along the cavity limit (`_boundary_search`), beyond
``max_evaluations``."""
FAILED = 10.0
"""What a failed design counts as in the refinement, in units of J_0 and E_max (-)."""


def tuned_frequency_hz(rotor_speed_rad_s: float, harmonic: int) -> float:
    """The nonrotating absorber frequency that the centrifugal softening tunes to n/rev (Hz):
    ``f_Omega sqrt(n^2 + 1)``, ``f_Omega = Omega / (2 pi)`` (the rotating absorber's
    frequency is ``sqrt(f_a0^2 - f_Omega^2)``)."""
    return rotor_speed_rad_s / (2.0 * math.pi) * math.sqrt(harmonic**2 + 1.0)


STATE_KEYS = {
    "mu": "advance_ratio",
    "ct": "thrust_coefficient",
    "beta1c": "beta1c_deg",
    "beta1s": "beta1s_deg",
    "shaft": "shaft_angle_deg",
    "rho": "air_density",
    "f": "force_frequency",
}
"""Short names ``--flight`` takes, beside an option's own name and the preset paths of
`solver.sweep.ALIASES` (``flight.advance_ratio``)."""
_DESIGN_OPTIONS = ("absorber_frequency", "absorber_damping", "absorber_chord_offset")
_MOMENT = {"shake": "root_lag_moment_amplitude", "trim": "root_lag_moment_harmonics.{n}"}


@dataclass(frozen=True)
class Design:
    """One absorber tuning: nonrotating frequency (Hz), damping ratio (-), initial chordwise
    position (m, + toward the leading edge; None: the preset's, not searched)."""

    frequency_hz: float
    damping_ratio: float
    chord_offset_m: float | None = None

    def options(self) -> dict[str, float]:
        """As the command options of `solver.commands`."""
        out = {"absorber_frequency": self.frequency_hz, "absorber_damping": self.damping_ratio}
        if self.chord_offset_m is not None:
            out["absorber_chord_offset"] = self.chord_offset_m
        return out


@dataclass(frozen=True)
class Evaluation:
    """A design run in every state.

    Attributes
    ----------
    design : Design
    stage : str
        ``"grid"`` or ``"refine"``.
    states : list of dict
        Per state, in the order of the state set: ``state`` (its options), ``moment_nm``
        (the harmonic's amplitude, N m), ``stroke_peak_to_peak_m``, ``offset_mean_m`` (m),
        ``excursion_m`` (m, module docstring), ``moment_ratio`` (shake: against the blade
        without absorber; None for trim), ``absorber_on_stop_fraction`` (trim: of the last
        revolution on the absorber's end stops, -; None for shake) and ``error`` ("" if it
        ran).
    error : str
        "" when every state ran, else the first state's failure.
    """

    design: Design
    stage: str
    states: list[dict[str, Any]]
    error: str = ""

    @property
    def worst_moment_nm(self) -> float:
        """J: the largest amplitude over the states (N m); NaN if a state failed."""
        return math.nan if self.error else max(s["moment_nm"] for s in self.states)

    @property
    def worst_excursion_m(self) -> float:
        """The largest excursion from the cavity centre over the states (m); NaN if failed."""
        return math.nan if self.error else max(s["excursion_m"] for s in self.states)

    @property
    def worst_state(self) -> int | None:
        """Index of the state that sets J (None if failed)."""
        if self.error:
            return None
        return max(range(len(self.states)), key=lambda k: self.states[k]["moment_nm"])

    def feasible(self, max_stroke_m: float) -> bool:
        """Ran everywhere and fits the cavity (excursion <= limit, to 1e-12 relative)."""
        return not self.error and self.worst_excursion_m <= max_stroke_m * (1.0 + 1e-12)


@dataclass
class DesignResult:
    """The outcome of `run_design`: every evaluation, the optimum (None if nothing ran), whether
    it is feasible, how the refinement ended, the run count and the wall time (s)."""

    evaluations: list[Evaluation]
    optimum: Evaluation | None
    feasible: bool
    refinement: dict[str, Any]
    runs: int
    wall_time_s: float
    interrupted: bool = False
    notes: list[str] = field(default_factory=list)


# ------------------------------------------------------------------------------ option parsing
def parse_values(text: str | float | Sequence[float], option: str) -> tuple[float, ...]:
    """A list option: ``"0.1,0.15,0.2"``, ``"0.1:0.2:0.05"`` (as `solver.sweep.parse_vary`), a
    number or a sequence; every value a finite number, else `ParameterError` naming ``option``."""
    if isinstance(text, str):
        try:
            raw: Sequence[Any] = parse_vary(f"v={text}").values
        except ParameterError as error:
            raise ParameterError(f"{option}: {str(error).split(': ', 1)[-1]}") from None
    elif isinstance(text, int | float):
        raw = (text,)
    else:
        raw = tuple(text)
    values = []
    for v in raw:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ParameterError(f"{option}: {v!r} is not a finite number")
        values.append(float(v))
    if not values:
        raise ParameterError(f"{option}: no values")
    return tuple(values)


def parse_range(
    text: str | Sequence[float], option: str, *, minimum: float = -math.inf,
    maximum: float = math.inf,
) -> tuple[float, float]:  # fmt: skip
    """``"LO:HI"`` (or a pair) with ``minimum <= LO < HI <= maximum``."""
    if isinstance(text, str):
        parts = text.split(":")
        try:
            pair = tuple(float(p) for p in parts)
        except ValueError:
            raise ParameterError(f"{option}: expected LO:HI, got {text!r}") from None
    else:
        pair = tuple(float(v) for v in text)
    if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
        raise ParameterError(f"{option}: expected two finite numbers LO:HI, got {text!r}")
    lo, hi = pair
    if not minimum <= lo < hi <= maximum:
        raise ParameterError(
            f"{option}: need {minimum:g} <= LO < HI <= {maximum:g}, got {lo:g}:{hi:g}"
        )
    return lo, hi


def parse_flight(text: str | Mapping[str, Any], analysis: str) -> dict[str, float]:
    """One state of ``--flight``: ``"mu=0.1,ct=0.006"`` (short names `STATE_KEYS`, an option
    name of the analysis, or a preset path of `solver.sweep.ALIASES`) or a mapping."""
    if isinstance(text, Mapping):
        items = list(text.items())
    else:
        items = []
        for part in str(text).split(","):
            key, sep, value = part.partition("=")
            if not sep or not key.strip() or not value.strip():
                raise ParameterError(f"--flight {text!r}: expected KEY=VALUE,KEY=VALUE")
            items.append((key.strip(), value.strip()))
    names = option_names(analysis) - set(_DESIGN_OPTIONS) - {"absorber_mass"}
    state: dict[str, float] = {}
    for key, value in items:
        option = STATE_KEYS.get(key, ALIASES.get(key, key))
        if option not in names:
            raise ParameterError(
                f"--flight {text!r}: {key!r} is not a state of --analysis {analysis} "
                f"(short names: {', '.join(STATE_KEYS)})"
            )
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"--flight {text!r}: {key} = {value!r} is not a number") from None
        if not math.isfinite(number):
            raise ParameterError(f"--flight {text!r}: {key} must be finite")
        state[option] = number
    if not state:
        raise ParameterError(f"--flight {text!r}: empty")
    return state


def state_label(state: Mapping[str, float]) -> str:
    """``advance_ratio=0.15,thrust_coefficient=0.006``: a state's name in tables."""
    return ",".join(f"{k}={v:g}" for k, v in state.items())


# ------------------------------------------------------------------------------------ search
class _Budget(Exception):
    """The refinement's evaluation budget is spent."""


class _Evaluator:
    """Runs designs in every state through `solver.sweep.run_sweep` and keeps them."""

    def __init__(
        self, preset: Any, analysis: str, harmonic: int, states: Sequence[Mapping[str, float]],
        options: Mapping[str, Any], changes: Mapping[str, Any], cavity_centre_m: float,
        preset_offset_m: float, scheduler: str | None, workers: int | None,
        progress: Callable[[str], None] | None,
    ) -> None:  # fmt: skip
        self.preset, self.analysis, self.harmonic = preset, analysis, harmonic
        self.states = [dict(s) for s in states]
        self.options, self.changes = dict(options), dict(changes)
        self.centre, self.preset_offset = cavity_centre_m, preset_offset_m
        self.scheduler, self.workers = scheduler, workers
        self.progress = progress
        self.evaluations: list[Evaluation] = []
        self.runs = 0
        self.groups = _state_groups(self.states)

    def run(self, designs_varies: list[Vary], stage: str, what: str) -> list[Evaluation]:
        """Every design of the product ``designs_varies`` in every state: their evaluations."""
        rows: list[dict[str, Any]] = []
        total = math.prod(len(v.values) for v in designs_varies) * len(self.states)
        for group in self.groups:
            # the longest axis first: the sweep module warm-starts trims along the first field
            varies = sorted(designs_varies + group, key=lambda v: -len(v.values))

            def report(done: int, _total: int, offset: int = len(rows)) -> None:
                if self.progress is not None:
                    self.progress(f"{what}: run {offset + done} of {total}")

            try:
                rows.extend(
                    run_sweep(
                        self.preset, self.analysis, varies, options=self.options,
                        changes=self.changes, scheduler=self.scheduler, workers=self.workers,
                        progress=report,
                    )
                )  # fmt: skip
            except KeyboardInterrupt as interrupt:
                rows.extend(getattr(interrupt, "rows", []))
                self._collect(designs_varies, rows, stage)
                raise
        return self._collect(designs_varies, rows, stage)

    def _collect(self, designs_varies: list[Vary], rows: list[dict[str, Any]], stage: str):
        self.runs += sum(1 for r in rows if r.get("error") != "cancelled")
        names = [v.field for v in designs_varies]
        by_key: dict[tuple[Any, ...], dict[str, Any]] = {}
        for row in rows:
            by_key[tuple(row.get(n) for n in names) + _state_key(row, self.states)] = row
        out = []
        for combo in _product([v.values for v in designs_varies]):
            values = dict(zip(names, combo, strict=True))
            design = Design(
                values["absorber_frequency"], values["absorber_damping"],
                values.get("absorber_chord_offset"),
            )  # fmt: skip
            results = []
            for state in self.states:
                found = by_key.get(tuple(combo) + tuple(sorted(state.items())))
                results.append(self._state_result(state, found, design))
            error = next((r["error"] for r in results if r["error"]), "")
            out.append(Evaluation(design, stage, results, error))
        self.evaluations.extend(out)
        return out

    def _state_result(
        self, state: dict[str, float], row: Mapping[str, Any] | None, design: Design
    ) -> dict[str, Any]:
        result: dict[str, Any] = {
            "state": dict(state), "moment_nm": None, "stroke_peak_to_peak_m": None,
            "offset_mean_m": None, "excursion_m": None, "moment_ratio": None,
            "absorber_on_stop_fraction": None, "error": "",
        }  # fmt: skip
        if row is None:
            result["error"] = "not run (interrupted)"
            return result
        if row.get("error"):
            result["error"] = str(row["error"])
            return result
        if self.analysis == "trim" and row.get("converged") is not True:
            result["error"] = f"not trimmed: {row.get('message', '')}"
            return result
        moment = row.get(_MOMENT[self.analysis].format(n=self.harmonic))
        stroke = row.get("absorber_stroke_peak_to_peak")
        if moment is None or stroke is None:
            result["error"] = "no moment or stroke in the output"
            return result
        if self.analysis == "trim":
            mean = row.get("absorber_offset_mean")
            if mean is None:
                result["error"] = "no absorber offset in the output"
                return result
            result["absorber_on_stop_fraction"] = row.get("absorber_on_stop_fraction")
        else:  # nonrotating: no centrifugal offset, the absorber moves about its initial place
            mean = self.preset_offset if design.chord_offset_m is None else design.chord_offset_m
            result["moment_ratio"] = row.get("moment_ratio")
        result.update(
            moment_nm=float(moment), stroke_peak_to_peak_m=float(stroke),
            offset_mean_m=float(mean),
            excursion_m=abs(float(mean) - self.centre) + 0.5 * float(stroke),
        )  # fmt: skip
        return result


def _product(values: Sequence[Sequence[Any]]) -> list[tuple[Any, ...]]:
    return list(itertools.product(*values))


def _state_key(row: Mapping[str, Any], states: Sequence[Mapping[str, float]]) -> tuple:
    keys = sorted({k for s in states for k in s})
    return tuple(sorted((k, row[k]) for k in keys if k in row))


def _state_groups(states: Sequence[Mapping[str, float]]) -> list[list[Vary]]:
    """The state set as products of `Vary`: one product when it is one (same keys, every
    combination once), else one single-valued product per state."""
    keys = list(states[0])
    if all(list(s) == keys for s in states):
        values = [tuple(dict.fromkeys(s[k] for s in states)) for k in keys]
        combos = {tuple(s[k] for k in keys) for s in states}
        if math.prod(len(v) for v in values) == len(states) == len(combos):
            return [[Vary(k, v) for k, v in zip(keys, values, strict=True)]]
    return [[Vary(k, (v,)) for k, v in s.items()] for s in states]


@dataclass(frozen=True)
class _Box:
    """The search box and its unit-cube coordinates: frequency and position linear, damping
    logarithmic (its effect scales with its size)."""

    frequency: tuple[float, float]
    damping: tuple[float, float]
    offset: tuple[float, float] | None

    @property
    def dims(self) -> int:
        return 2 if self.offset is None else 3

    def design(self, u: Sequence[float]) -> Design:
        u = [min(max(float(v), 0.0), 1.0) for v in u]
        f = self.frequency[0] + u[0] * (self.frequency[1] - self.frequency[0])
        lo, hi = (math.log(v) for v in self.damping)
        zeta = math.exp(lo + u[1] * (hi - lo))
        y = None
        if self.offset is not None:
            y = self.offset[0] + u[2] * (self.offset[1] - self.offset[0])
        return Design(_clean(f), _clean(zeta), None if y is None else _clean(y))

    def unit(self, d: Design) -> np.ndarray:
        lo, hi = (math.log(v) for v in self.damping)
        u = [
            (d.frequency_hz - self.frequency[0]) / (self.frequency[1] - self.frequency[0]),
            (math.log(d.damping_ratio) - lo) / (hi - lo),
        ]
        if self.offset is not None:
            assert d.chord_offset_m is not None
            u.append((d.chord_offset_m - self.offset[0]) / (self.offset[1] - self.offset[0]))
        return np.clip(np.array(u), 0.0, 1.0)


def _grid_varies(box: _Box, grid: Sequence[int]) -> list[Vary]:
    """The coarse grid as `Vary` of the command options: ``grid[i]`` points evenly spaced in
    the unit coordinate of axis i (one point: the middle)."""
    axes = [np.linspace(0.0, 1.0, n) if n > 1 else np.array([0.5]) for n in grid]
    f = tuple(box.design([u, 0.0, 0.0]).frequency_hz for u in axes[0])
    zeta = tuple(box.design([0.0, u, 0.0]).damping_ratio for u in axes[1])
    varies = [Vary("absorber_frequency", f), Vary("absorber_damping", zeta)]
    if box.offset is not None:
        y = tuple(box.design([0.0, 0.0, u]).chord_offset_m for u in axes[2])
        varies.append(Vary("absorber_chord_offset", y))
    return varies


def _clean(value: float) -> float:
    """12 significant digits: the tables show 6.6, not 6.6000000000000005."""
    return float(f"{value:.12g}")


def run_design(
    preset: str | Path | BladeModel,
    analysis: str,
    harmonic: int,
    max_stroke_m: float,
    states: Sequence[Mapping[str, float]],
    frequency_range_hz: tuple[float, float],
    damping_range: tuple[float, float],
    *,
    offset_range_m: tuple[float, float] | None = None,
    grid: Sequence[int] = (4, 4),
    max_evaluations: int = 30,
    options: Mapping[str, Any] | None = None,
    changes: Mapping[str, Any] | None = None,
    cavity_centre_m: float = 0.0,
    preset_offset_m: float = 0.0,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> DesignResult:
    """The search of the module docstring on validated inputs (`solver.commands.design_command`
    checks and defaults them).

    ``states`` are the analysis options of each state (``{"advance_ratio": 0.1}``, or
    ``{"force_frequency": 5.5}`` for shake); ``options`` the fixed ones (the absorber mass, the
    force amplitude); ``grid`` the points per axis (frequency, damping[, position]);
    ``preset_offset_m`` the absorber's initial position when it is not searched (m);
    ``progress(text)`` after every run and refinement step. Ctrl-C stops the search with the
    designs evaluated so far (``interrupted``).
    """
    from scipy.optimize import Bounds, NonlinearConstraint, minimize

    start = time.perf_counter()
    box = _Box(frequency_range_hz, damping_range, offset_range_m)
    own_cluster = None
    if workers != 0 and scheduler is None:
        own_cluster = local_cluster(2 if workers is None else workers)  # one for the search
        scheduler = own_cluster.scheduler_address
    evaluator = _Evaluator(
        preset, analysis, harmonic, states, options or {}, changes or {}, cavity_centre_m,
        preset_offset_m, scheduler, workers, progress,
    )  # fmt: skip
    refinement: dict[str, Any] = {"method": "COBYQA", "evaluations": 0, "message": "not run"}
    interrupted = False
    try:
        varies = _grid_varies(box, grid)
        evaluator.run(varies, "grid", "coarse grid")
        if max_evaluations > 0:
            refinement = _refine(evaluator, box, max_stroke_m, max_evaluations, grid,
                                 minimize, Bounds, NonlinearConstraint)  # fmt: skip
    except KeyboardInterrupt:
        interrupted = True
        refinement["message"] = "interrupted (Ctrl-C)"
    finally:
        if own_cluster is not None:
            own_cluster.close()
    evaluations = evaluator.evaluations
    ran = [e for e in evaluations if not e.error]
    feasible = [e for e in ran if e.feasible(max_stroke_m)]
    notes = []
    if feasible:
        optimum: Evaluation | None = min(feasible, key=lambda e: e.worst_moment_nm)
    elif ran:
        optimum = min(ran, key=lambda e: e.worst_excursion_m)
        notes.append(
            f"no evaluated design keeps the absorber within {max_stroke_m:g} m of the cavity "
            f"centre; the one closest to it (excursion {optimum.worst_excursion_m:.4g} m) is "
            "shown: more damping or mass, a wider --damping-range, or a larger --max-stroke"
        )
    else:
        optimum = None
        notes.append("no design ran in every state (see the table's errors)")
    failed = len(evaluations) - len(ran)
    if failed:
        notes.append(f"{failed} of {len(evaluations)} designs failed in some state")
    return DesignResult(
        evaluations=evaluations,
        optimum=optimum,
        feasible=bool(feasible),
        refinement=refinement,
        runs=evaluator.runs,
        wall_time_s=time.perf_counter() - start,
        interrupted=interrupted,
        notes=notes,
    )


def _refine(evaluator, box, max_stroke_m, max_evaluations, grid, minimize, Bounds, Constraint):
    """COBYQA from the best feasible grid design, the two forms in turn (module docstring)."""
    ran = [e for e in evaluator.evaluations if not e.error]
    if not ran:
        return {"method": "COBYQA", "evaluations": 0, "message": "no grid design ran"}
    feasible = [e for e in ran if e.feasible(max_stroke_m)]
    first = (
        min(feasible, key=lambda e: e.worst_moment_nm)
        if feasible
        else min(ran, key=lambda e: e.worst_excursion_m)
    )
    scale = first.worst_moment_nm
    d = box.dims
    known: dict[Design, Evaluation] = {e.design: e for e in ran}
    count = [0]
    budget = [max_evaluations]

    def measures(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Amplitudes / J_0 and excursions / E_max of the design at ``u``, in every state."""
        design = box.design(u)
        if design not in known:
            if count[0] >= budget[0]:
                raise _Budget
            count[0] += 1
            varies = [Vary(k, (v,)) for k, v in design.options().items()]
            (e,) = evaluator.run(varies, "refine", f"refining, design {count[0]}")
            known[design] = e
            if evaluator.progress is not None and not e.error:
                evaluator.progress(
                    f"refining, design {count[0]}: f {design.frequency_hz:.4g} Hz, zeta "
                    f"{design.damping_ratio:.4g}: worst {e.worst_moment_nm:.5g} N m, "
                    f"excursion {e.worst_excursion_m:.4g} m"
                )
        e = known[design]
        if e.error:
            big = np.full(len(e.states), FAILED)
            return big, big
        return (
            np.array([s["moment_nm"] for s in e.states]) / scale,
            np.array([s["excursion_m"] for s in e.states]) / max_stroke_m,
        )

    def best_feasible(default: Evaluation) -> Evaluation:
        found = [e for e in known.values() if e.feasible(max_stroke_m)]
        return min(found, key=lambda e: e.worst_moment_nm) if found else default

    cell = min(1.0 / max(n - 1, 1) for n in grid[:d])
    radius = min(max(0.5 * cell, 2.0 * FINAL_RADIUS), 0.25)
    options = {"final_tr_radius": FINAL_RADIUS, "maxfev": 50 * (max_evaluations + d + 2)}
    forms = ("epigraph", "direct")
    best, runs, stalled, message = first, 0, 0, ""
    try:
        while stalled < len(forms):
            form = forms[runs % len(forms)]
            start = box.unit(best.design)
            if form == "epigraph":  # min t, t >= A_k / J_0, E_k / E_max <= 1
                result = minimize(
                    lambda z: z[d], np.append(start, best.worst_moment_nm / scale),
                    method="COBYQA", bounds=Bounds(np.zeros(d + 1), np.append(np.ones(d), FAILED)),
                    constraints=[Constraint(lambda z: z[d] - measures(z[:d])[0], 0.0, np.inf),
                                 Constraint(lambda z: measures(z[:d])[1], -np.inf, 1.0)],
                    options={"initial_tr_radius": radius, **options},
                )  # fmt: skip
            else:  # min max_k A_k / J_0, E_k / E_max <= 1
                result = minimize(
                    lambda u: float(np.max(measures(u)[0])), start, method="COBYQA",
                    bounds=Bounds(np.zeros(d), np.ones(d)),
                    constraints=[Constraint(lambda u: measures(u)[1], -np.inf, 1.0)],
                    options={"initial_tr_radius": radius, **options},
                )  # fmt: skip
            message = str(result.message)
            runs += 1
            now = best_feasible(best)
            gained = best.worst_moment_nm - now.worst_moment_nm > RESTART_GAIN * scale
            stalled = 0 if gained else stalled + 1
            best = now
            radius = max(0.5 * radius, 2.0 * FINAL_RADIUS)
    except _Budget:
        message = f"stopped after the budget of {max_evaluations} designs (--max-evaluations)"
    restarts = max(runs - 1, 0)
    budget[0] = max_evaluations + BOUNDARY_EVALUATIONS
    try:
        found = _boundary_search(known, max_stroke_m, box, measures)
    except _Budget:
        found = 0
    if found:
        message += f"; {found} designs of the search along the cavity limit"
    return {"method": "COBYQA", "evaluations": count[0], "restarts": restarts, "message": message}


def _boundary_search(known, max_stroke_m, box, measures) -> int:
    """Bisection on the segment from the best feasible design to the infeasible design of
    lowest worst moment below it, for the point where the excursion reaches the limit (module
    docstring); the number of designs it ran."""
    before = len(known)
    ran = [e for e in known.values() if not e.error]
    feasible = [e for e in ran if e.feasible(max_stroke_m)]
    if not feasible:
        return 0
    best = min(feasible, key=lambda e: e.worst_moment_nm)
    better = [e for e in ran if e.worst_moment_nm < best.worst_moment_nm and e not in feasible]
    if not better:
        return 0
    target = min(better, key=lambda e: e.worst_moment_nm)
    inside, outside = box.unit(best.design), box.unit(target.design)
    for _ in range(BOUNDARY_EVALUATIONS):
        middle = 0.5 * (inside + outside)
        if float(np.max(np.abs(outside - inside))) < FINAL_RADIUS:
            break
        excursion = measures(middle)[1]
        if float(np.max(excursion)) <= 1.0:
            inside = middle
        else:
            outside = middle
    return len(known) - before


def pareto_front(evaluations: Sequence[Evaluation]) -> list[Evaluation]:
    """The designs no other beats in both worst-case excursion and worst-case moment, by
    increasing excursion: the lowest moment found for each allowed stroke."""
    ran = sorted(
        (e for e in evaluations if not e.error),
        key=lambda e: (e.worst_excursion_m, e.worst_moment_nm),
    )
    front: list[Evaluation] = []
    for e in ran:
        if not front or e.worst_moment_nm < front[-1].worst_moment_nm:
            front.append(e)
    return front


def design_rows(result: DesignResult, max_stroke_m: float) -> list[dict[str, Any]]:
    """One table row per evaluated design: the design, its worst case, feasibility, whether it
    is on the Pareto front, and every state's moment, excursion, stroke and mean position."""
    front = {id(e) for e in pareto_front(result.evaluations)}
    rows = []
    for e in result.evaluations:
        row: dict[str, Any] = {
            "stage": e.stage,
            "absorber_frequency_hz": e.design.frequency_hz,
            "absorber_damping": e.design.damping_ratio,
            "absorber_chord_offset_m": e.design.chord_offset_m,
            "worst_moment_nm": None if e.error else e.worst_moment_nm,
            "worst_excursion_m": None if e.error else e.worst_excursion_m,
            "feasible": e.feasible(max_stroke_m),
            "pareto": id(e) in front,
            "optimum": e is result.optimum,
        }
        for s in e.states:
            label = state_label(s["state"])
            row[f"moment_nm[{label}]"] = s["moment_nm"]
            row[f"excursion_m[{label}]"] = s["excursion_m"]
            row[f"stroke_peak_to_peak_m[{label}]"] = s["stroke_peak_to_peak_m"]
            row[f"offset_mean_m[{label}]"] = s["offset_mean_m"]
            row[f"absorber_on_stop_fraction[{label}]"] = s["absorber_on_stop_fraction"]
        row["error"] = e.error
        rows.append(row)
    return rows


def plot_tradeoff(
    result: DesignResult, max_stroke_m: float, path: str | Path, title: str = ""
) -> Path:
    """Worst-case moment against worst-case excursion (cm) of every evaluated design, the
    Pareto front, the stroke limit and the optimum, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ran = [e for e in result.evaluations if not e.error]
    front = pareto_front(result.evaluations)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for stage, marker in (("grid", "o"), ("refine", "^")):
        pts = [e for e in ran if e.stage == stage]
        if pts:
            ax.scatter(
                [100 * e.worst_excursion_m for e in pts], [e.worst_moment_nm for e in pts],
                marker=marker, s=18, color="0.6", label=f"{stage} designs",
            )  # fmt: skip
    if front:
        xs = [100 * e.worst_excursion_m for e in front]
        ax.step(xs, [e.worst_moment_nm for e in front], where="post", color="C0",
                label="trade-off (Pareto front)")  # fmt: skip
        ax.plot(xs, [e.worst_moment_nm for e in front], "o", color="C0", ms=4)
    ax.axvline(100 * max_stroke_m, color="C3", ls="--", label="cavity limit (--max-stroke)")
    best = result.optimum
    if best is not None and not best.error:
        ax.plot(
            100 * best.worst_excursion_m, best.worst_moment_nm, "*", ms=14, color="C1",
            label=(f"optimum: {best.design.frequency_hz:.3f} Hz, zeta "
                   f"{best.design.damping_ratio:.3f}"),
        )  # fmt: skip
    ax.set_xlabel("worst-case excursion from the cavity centre (cm)")
    ax.set_ylabel("worst-case root lag moment (N m)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
