"""The runs behind the reproduced figures: sweeps of `solver.commands` points on one Dask
cluster, each distinct point run once, and the time histories the sweeps do not keep.

Every number comes from the public command functions (`solver.commands.shake_command`,
`solver.commands.trim_command` through `solver.sweep.run_sweep`) or from stepping a
`solver.simulation.RotorSimulation` as those commands set it up (`shake_history`,
`trimmed_revolution`): no physics here.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from solver.params import Absorber, ParameterError

Progress = Callable[[str, int, int], None]
"""``progress(label, done, total)``: points of the current sweep done so far."""


def _key(analysis: str, preset: str, point: Mapping[str, Any]) -> tuple[Any, ...]:
    return (analysis, preset, tuple(sorted(point.items())))


class Runs:
    """A Dask LocalCluster of ``workers`` single-threaded processes (``workers = 0``: every
    point in this process, `solver.sweep` serial) and the rows of every point run so far.

    Use as a context manager: the cluster is started on entry and closed on exit."""

    def __init__(
        self, workers: int = 2, scheduler: str | None = None, progress: Progress | None = None
    ) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
            raise ParameterError(f"--workers: must be an integer >= 0, got {workers!r}")
        self.workers = workers
        self.scheduler = scheduler
        self.progress = progress
        self._rows: dict[tuple[Any, ...], dict[str, Any]] = {}
        self._cluster: Any = None
        self.points_run = 0
        self.memo: dict[Any, Any] = {}
        """Results shared between figures (time histories, a trimmed revolution) by key."""

    def once(self, key: Any, make: Callable[[], Any]) -> Any:
        """``make()`` the first time ``key`` is asked for, the same object after."""
        if key not in self.memo:
            self.memo[key] = make()
        return self.memo[key]

    def __enter__(self) -> Runs:
        if self.workers > 0 and self.scheduler is None:
            from solver.sweep import local_cluster

            # the sweeps' cluster: its HTTP server on a free port, not 8787 (which another
            # cluster on the machine may hold: distributed then warns, and a test fails)
            self._cluster = local_cluster(self.workers)
            self.scheduler = self._cluster.scheduler_address
        return self

    def __exit__(self, *exc: object) -> None:
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def sweep(
        self,
        analysis: str,
        preset: str,
        field: str,
        values: Sequence[Any],
        options: Mapping[str, Any],
        label: str = "",
    ) -> list[dict[str, Any]]:
        """The rows of ``analysis`` (``"shake"`` or ``"trim"``) on ``preset`` with ``field``
        at each of ``values`` and ``options`` fixed (`solver.sweep.run_sweep`), in the order
        of ``values``; points already run (same preset and inputs) are not run again. A
        failed point's row has its ``error``; a trim that did not converge ``converged``
        false."""
        from solver.sweep import Vary, run_sweep

        points = [{**options, field: v} for v in values]
        missing = [
            v
            for v, p in zip(values, points, strict=True)
            if _key(analysis, preset, p) not in self._rows
        ]
        missing = list(dict.fromkeys(missing))
        if missing:

            def report(done: int, total: int) -> None:
                if self.progress is not None:
                    self.progress(label, done, total)

            rows = run_sweep(
                preset,
                analysis,
                [Vary(field, tuple(missing))],
                options={k: v for k, v in options.items() if k != field},
                scheduler=self.scheduler,
                workers=0 if self.workers == 0 else None,
                progress=report,
            )
            for value, row in zip(missing, rows, strict=True):
                self._rows[_key(analysis, preset, {**options, field: value})] = row
            self.points_run += len(missing)
        return [self._rows[_key(analysis, preset, p)] for p in points]

    def trim(self, preset: str, options: Mapping[str, Any], label: str = "") -> dict[str, Any]:
        """One trim's row (a one-point sweep over ``advance_ratio``, which must be given)."""
        rest = {k: v for k, v in options.items() if k != "advance_ratio"}
        return self.sweep("trim", preset, "advance_ratio", [options["advance_ratio"]], rest, label)[
            0
        ]


def shake_history(
    preset: str,
    absorber: Absorber | None,
    force_amplitude_n: float,
    force_frequency_hz: float,
    duration_s: float,
    steps_per_period: int | None = None,
) -> dict[str, list[float] | None]:
    """The Sec. III run from rest (`solver.shake`'s set-up: `shake_settings`, `tip_force`, a
    step of ``1 / (f N)``, N `solver.shake.STEPS_PER_PERIOD` by default): time (s), root lag
    moment (N m, blade frame) and absorber stroke (m, None without absorber) at every step end
    up to ``duration_s``, from 0 at rest."""
    from solver.commands import resolve_model
    from solver.shake import STEPS_PER_PERIOD, shake_settings, tip_force
    from solver.simulation import RotorSimulation

    if steps_per_period is None:
        steps_per_period = STEPS_PER_PERIOD

    model = resolve_model(preset).with_changes(absorber=absorber)
    sim = RotorSimulation(
        model,
        time_step_s=1.0 / (force_frequency_hz * steps_per_period),
        settings=shake_settings(force_amplitude_n),
        applied_force=tip_force(model, force_amplitude_n, force_frequency_hz),
    )
    n = round(duration_s * force_frequency_hz * steps_per_period)
    t, moment, stroke = [0.0], [0.0], [0.0]
    out = None
    for _ in range(n):
        out = sim.step(out=out)
        t.append(out.time_s)
        moment.append(out.root_lag_moment_blade_nm)
        stroke.append(out.stroke_m)
    return {"time_s": t, "root_lag_moment_nm": moment, "stroke_m": stroke if absorber else None}


def trimmed_revolution(
    preset: str, options: Mapping[str, Any], revolutions: int = 2
) -> dict[str, Any]:
    """The last of ``revolutions`` flown on from a trim (`solver.commands.trim_command` with
    ``options``, its state saved and loaded back, `solver.snapshots`), the controls held: per
    step the azimuth (deg, 0..360), absorber stroke and chordwise position (m), tip and root
    lag moments (N m); the trim's own JSON (without its history) under ``"trim"``, and
    ``mean_position_by_revolution`` (m), the mean chordwise position of each revolution flown
    (the trim's last revolution is not exactly periodic: it ends on a mixed state)."""
    from solver.commands import trim_command
    from solver.snapshots import load_simulation

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "trimmed.npz"
        data = trim_command(preset, save_state=path, **options)
        if not data["converged"]:
            raise RuntimeError(f"{preset} {dict(options)} did not trim: {data['message']}")
        sim = load_simulation(path)
    steps = round(sim.steps_per_revolution)
    names = (
        "azimuth_deg",
        "stroke_m",
        "chordwise_position_m",
        "tip_lag_moment_nm",
        "root_lag_moment_hub_nm",
    )
    means: list[float] = []
    out = None
    for _ in range(revolutions):
        rows: dict[str, list[float]] = {k: [] for k in names}
        for _ in range(steps):
            out = sim.step(out=out)
            rows["azimuth_deg"].append(math.degrees(out.azimuth_rad) % 360.0)
            rows["stroke_m"].append(out.stroke_m)
            rows["chordwise_position_m"].append(out.chordwise_position_m)
            rows["tip_lag_moment_nm"].append(out.tip_lag_moment_nm)
            rows["root_lag_moment_hub_nm"].append(out.root_lag_moment_hub_nm)
        means.append(sum(rows["chordwise_position_m"]) / steps)
    order = sorted(range(steps), key=rows["azimuth_deg"].__getitem__)
    revolution: dict[str, Any] = {k: [v[i] for i in order] for k, v in rows.items()}
    revolution["trim"] = {k: v for k, v in data.items() if k != "history"}
    revolution["mean_position_by_revolution"] = means
    return revolution
