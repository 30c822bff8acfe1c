"""Periodic steady states by shooting on the period map of the time stepping.

A march from rest reaches the periodic response of a forced (or trimmed) rotor only as fast as
its slowest free motion decays: with little damping, never. Shooting finds the periodic state
directly, as a fixed point of the discrete period map (Aprille & Trick 1972, Proc. IEEE 60;
Kelley, *Solving Nonlinear Equations with Newton's Method*, 2003, Ch. 3).

The period map
--------------
The state the integrator carries from step to step is ``z = (q, q_dot, q_ddot, a)`` (4 n
numbers; units of q, per s, per s^2, per s^2): ``a`` is the generalized-alpha auxiliary
acceleration (`solver.newmark`), which on a running march is not ``q_ddot`` (it lags it by
about ``(alpha_f - alpha_m) dt``, 0.5 % of ``q_ddot`` at 64 steps per period). ``P(z)`` is
the state after ``N`` steps of the simulation (one period, ``N dt``) from ``z`` at the start
time ``t_0``, with the inputs in force. A fixed point ``z* = P(z*)`` is a periodic response of
the discrete scheme itself: marching on from it repeats it every period (to the solve's
tolerance), which is what a march that has settled converges to.
``RotorSimulation.set_state`` is not used for this: it restarts ``a`` at ``q_ddot``, so the
fixed point of ``(q, q_dot, q_ddot) -> P`` would be the orbit of a march restarted every
period, kicked by ``q_ddot - a`` each time (which the lightly damped modes accumulate), not an
orbit of the march. The map is evaluated by restoring a `Snapshot` of the start with its state
replaced by ``z`` (`Snapshot.with_state_vector`), so every evaluation also starts from the
same kept Newton matrices.

Newton-Krylov
-------------
``F(y) = y - P(W y) / W = 0`` is solved for the scaled state ``y = z / W`` by Newton's method.
Each correction solves ``(I - dP) s = -F`` by GMRES (`scipy.sparse.linalg.gmres`) with the
matrix-free product ``dP v ~ (P(y + e v) - P(y)) / e``, one period map per product, ``e``
scaled so that ``max |e v| = fd_step``. The eigenvalues of ``dP`` are the Floquet multipliers
``exp(lambda_k T)`` of the free motions: the unresolved and the well damped modes have
``|exp(lambda T)| << 1`` and put most eigenvalues of ``I - dP`` in a cluster at 1 (the
scheme's ``rho_inf < 1`` damps the unresolved ones; with ``rho_inf = 1`` their ``lambda^N``
would turn about the unit circle and some would come near 1). The lightly damped modes put
theirs on the circle ``|mu - 1| = 1`` and are what GMRES resolves: 15 to 20 products for an
accurate correction on the 10-element blade, however many DOFs. The GMRES tolerance follows
Eisenstat & Walker (1996, choice 2: ``eta_k = 0.9 (|F_k| / |F_{k-1}|)^2``, ``eta_0 = 0.1``,
at most 0.1), never tighter than the criterion needs. A correction that makes a step fail or
does not reduce ``max |F|`` is halved, at most `MAX_HALVINGS` times.

Measured (uniform blade without structural damping, 6 kg absorber runs and the bare blade, 16
periods of march as the start, 64 steps per period): 45 to 55 period maps, 0.5-0.7 s, in 3 or
4 Newton iterations; `scipy.optimize.newton_krylov` on the same F needed 69 maps (0.9 s); one
finite-difference Jacobian costs 4 n + 1 = 365 maps (4.8 s) and, kept as a chord Jacobian,
still left 1e-5 after 5 corrections (the quadratic axial terms).

Weights and criterion
---------------------
``W``: for each of the four blocks (q, q_dot, q_ddot, and a with the q_ddot weights) and
each unit group (translations u, v, w, y_a in m; rotations and slopes in rad), the largest
``|x_i(t)|`` of that group over the first period map (floored at 1e-6 of the block's largest
and at 1e-12). The convergence criterion is the scaled period defect

    max_i |z_i - P(z)_i| / W_i <= tol           (default 1e-8):

over one period no coordinate moves by more than ``tol`` times the largest motion of its kind.

Accuracy of the map: each step stops Newton at its residual tolerance, so ``P`` is known only
to about that tolerance and a finite-difference product to that error over ``fd_step``. The
simulation that is shot should step with `shooting_settings` (residual test at
`SHOOTING_TOL_RESIDUAL` = 1e-10 of the force scale, against 1e-6 for the shake's march: the
residual's round-off floor is about 2e-13, where 1e-13 no longer converges); the period map is
then accurate to about 1e-11 of the motion, well below ``fd_step`` = 1e-6 and ``tol``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg
from numpy.typing import NDArray

from solver.newmark import State
from solver.settings import StepSettings
from solver.simulation import RotorSimulation, Snapshot, StepFailedError

FloatArray = NDArray[np.float64]

__all__ = [
    "MAX_HALVINGS",
    "SHOOTING_TOL_RESIDUAL",
    "PeriodicState",
    "ShootingIteration",
    "find_periodic_state",
    "shooting_settings",
]

SHOOTING_TOL_RESIDUAL = 1e-10
"""Newton residual tolerance (-, on the weights of the settings' force scale) of the steps
inside a shooting solve (module docstring)."""
MAX_HALVINGS = 4
"""Times a Newton correction is halved before the solve gives up."""
_TRANSLATIONS = ("u", "v", "w", "y_a")


def shooting_settings(settings: StepSettings) -> StepSettings:
    """``settings`` for the steps inside a shooting solve: the residual test at
    `SHOOTING_TOL_RESIDUAL`, at least 30 corrections a step (same scheme, Newton variant and
    force scale)."""
    return settings.with_changes(
        stop_test="residual",
        tol_residual=SHOOTING_TOL_RESIDUAL,
        max_iter=max(settings.max_iter, 30),
    )


@dataclass(frozen=True)
class ShootingIteration:
    """One Newton iteration of a shooting solve (what ``progress`` receives).

    Attributes
    ----------
    iteration : int
        0 for the start, then 1, 2, ...
    defect : float
        Scaled period defect ``max |z - P(z)| / W`` of the iterate (-).
    tol : float
        The criterion on it (-).
    krylov_products : int
        GMRES products (period maps) of the correction that led here; 0 for the start.
    krylov_rtol : float
        The GMRES tolerance of that correction (-); NaN for the start.
    halvings : int
        Times that correction was halved.
    period_maps : int
        Period maps evaluated so far.
    wall_time_s : float
        Since the solve began (s).
    """

    iteration: int
    defect: float
    tol: float
    krylov_products: int
    krylov_rtol: float
    halvings: int
    period_maps: int
    wall_time_s: float


@dataclass(frozen=True)
class PeriodicState:
    """The result of :func:`find_periodic_state`.

    Attributes
    ----------
    snapshot : Snapshot
        The periodic state at ``t_0`` (the best iterate if not converged):
        ``sim.restore(snapshot)`` and step to march on the periodic orbit.
    state : State
        Its t (s), q, q_dot, q_ddot (copies).
    converged : bool
        ``defect <= tol``.
    defect, tol : float
        Scaled period defect of ``snapshot`` and the criterion (-).
    iterations : tuple of ShootingIteration
        The convergence record, the start first.
    period_maps, steps : int
        Period maps evaluated and time steps taken.
    wall_time_s : float
        Wall-clock time of the solve (s).
    message : str
        How it ended, in words.
    """

    snapshot: Snapshot
    state: State
    converged: bool
    defect: float
    tol: float
    iterations: tuple[ShootingIteration, ...]
    period_maps: int
    steps: int
    wall_time_s: float
    message: str

    @property
    def newton_iterations(self) -> int:
        """Newton iterations of the solve (the start not counted)."""
        return len(self.iterations) - 1


class _ProductFailed(Exception):
    """A step failed inside a finite-difference product (ends the GMRES solve)."""


class _PeriodMap:
    """``y -> P(W y) / W`` (module docstring), counting its evaluations."""

    def __init__(self, sim: RotorSimulation, steps: int, base: Snapshot) -> None:
        self.sim, self.steps, self.base = sim, steps, base
        self.n = base.n_dof
        self.evaluations = 0
        self.weights = np.ones(4 * self.n)

    def state_of(self, snapshot: Snapshot) -> FloatArray:
        """z (4 n,) of a snapshot."""
        return snapshot.state_vector()

    def snapshot_of(self, z: FloatArray) -> Snapshot:
        """The start snapshot with its state set to ``z``."""
        return self.base.with_state_vector(z)

    def __call__(self, y: FloatArray, set_weights: bool = False) -> FloatArray:
        """``P(W y) / W``; with ``set_weights`` ``y`` is ``z`` and the weights are set from
        the trajectory first (the result is then scaled by them)."""
        sim = self.sim
        sim.restore(self.snapshot_of(y if set_weights else y * self.weights))
        self.evaluations += 1
        if not set_weights:
            for _ in range(self.steps):
                sim.step()
            return self.state_of(sim.snapshot()) / self.weights
        peak = np.zeros((3, self.n))
        for _ in range(self.steps):
            sim.step()
            st = sim.state
            np.maximum(peak[0], np.abs(st.q), out=peak[0])
            np.maximum(peak[1], np.abs(st.q_dot), out=peak[1])
            np.maximum(peak[2], np.abs(st.q_ddot), out=peak[2])
        self.weights = _weights(peak, sim.system.dofs.kinds)
        return self.state_of(sim.snapshot()) / self.weights


def _weights(peak: FloatArray, kinds: Sequence[str]) -> FloatArray:
    """W (4 n,) from the largest ``|q|, |q_dot|, |q_ddot|`` (3, n) over a period."""
    translation = np.array([k in _TRANSLATIONS for k in kinds])
    rows = []
    for block in peak:
        w = np.empty(block.shape)
        floor = max(1e-6 * float(np.max(block)), 1e-12)
        for mask in (translation, ~translation):
            if np.any(mask):
                w[mask] = max(float(np.max(block[mask])), floor)
        rows.append(w)
    rows.append(rows[2].copy())  # a: as q_ddot
    return np.concatenate(rows)


def _krylov_rtol(record: list[ShootingIteration], previous_rtol: float, dim: int) -> float:
    """Eisenstat-Walker choice 2 with its safeguard, in [tol floor, 0.1] (module docstring)."""
    last = record[-1]
    needed = 0.3 * last.tol / (last.defect * math.sqrt(dim))  # reaches tol in one correction
    if len(record) < 2:
        eta = 0.1
    else:
        eta = 0.9 * (last.defect / record[-2].defect) ** 2
        if 0.9 * previous_rtol**2 > 0.1:
            eta = max(eta, 0.9 * previous_rtol**2)
    return min(0.1, max(eta, needed, 1e-6))


def find_periodic_state(
    sim: RotorSimulation,
    steps_per_period: int,
    start: Snapshot | State | None = None,
    *,
    tol: float = 1e-8,
    max_iterations: int = 10,
    max_krylov: int = 100,
    fd_step: float = 1e-6,
    progress: Callable[[ShootingIteration], None] | None = None,
) -> PeriodicState:
    """The periodic state of ``sim`` over ``steps_per_period`` steps by Newton-Krylov
    shooting from ``start`` (module docstring).

    Parameters
    ----------
    sim : RotorSimulation
        Stepped with its own settings and the inputs in force (`shooting_settings` makes the
        period map accurate); left at the returned state.
    steps_per_period : int
        N, the steps of one period (of the forcing, or one revolution).
    start : Snapshot, State or None
        First guess at the start time ``t_0``: a snapshot of ``sim`` or of a twin of the same
        model and force scale (e.g. the march that did not settle), a State (``a`` starts at
        its ``q_ddot``), or None for the current state of ``sim``.
    tol : float
        Criterion on the scaled period defect (-), > 0.
    max_iterations : int
        Newton iterations before giving up.
    max_krylov : int
        GMRES products per Newton correction, at most.
    fd_step : float
        Largest scaled perturbation of a finite-difference product (-).
    progress : callable, optional
        ``progress(iteration)`` after the start and after each Newton iteration.

    Returns
    -------
    PeriodicState
        Converged or not (``converged``, ``message``): the caller decides what a failure means.

    Raises
    ------
    StepFailedError
        A step of the first period from the start failed.
    """
    if isinstance(steps_per_period, bool) or not isinstance(steps_per_period, int):
        raise TypeError(f"steps_per_period must be an int, got {steps_per_period!r}")
    if steps_per_period < 1:
        raise ValueError(f"steps_per_period must be >= 1, got {steps_per_period}")
    if not (math.isfinite(tol) and tol > 0.0):
        raise ValueError(f"tol must be finite and > 0, got {tol!r}")
    began = time.perf_counter()
    steps_before = sim.integrator.n_steps
    if isinstance(start, State):
        sim.set_state(start)
        base = sim.snapshot()
    else:
        base = sim.snapshot() if start is None else start
    P = _PeriodMap(sim, steps_per_period, base)
    image = P(P.state_of(base), set_weights=True)
    y = P.state_of(base) / P.weights
    F = y - image
    defect = float(np.max(np.abs(F)))
    record = [ShootingIteration(0, defect, tol, 0, math.nan, 0, 1, time.perf_counter() - began)]
    if progress is not None:
        progress(record[-1])
    dim = y.size
    rtol = 0.1
    message = ""
    while defect > tol:
        if len(record) > max_iterations:
            message = f"no convergence in {max_iterations} Newton iterations"
            break
        rtol = _krylov_rtol(record, rtol, dim)

        def product(v: FloatArray, y: FloatArray = y, image: FloatArray = image) -> FloatArray:
            vmax = float(np.max(np.abs(v)))
            if vmax == 0.0:
                return np.zeros_like(v)
            e = fd_step / vmax
            try:
                return v - (P(y + e * v) - image) / e
            except StepFailedError as error:
                raise _ProductFailed(str(error)) from error

        before = P.evaluations
        operator = scipy.sparse.linalg.LinearOperator((dim, dim), matvec=product, dtype=float)
        try:
            s, _ = scipy.sparse.linalg.gmres(
                operator, -F, rtol=rtol, atol=0.0, restart=max_krylov, maxiter=1
            )
        except _ProductFailed as error:
            message = f"a step failed in a finite-difference product ({error})"
            break
        products = P.evaluations - before
        halvings = 0
        while True:
            trial = y + s
            try:
                trial_image = P(trial)
                trial_F = trial - trial_image
                trial_defect = float(np.max(np.abs(trial_F)))
            except StepFailedError:
                trial_defect = math.inf
            if trial_defect < defect or halvings >= MAX_HALVINGS:
                break
            s = 0.5 * s
            halvings += 1
        if not trial_defect < defect:
            message = (
                f"a Newton correction did not reduce the period defect {defect:.3g}, "
                f"halved {halvings} times"
            )
            break
        y, image, F, defect = trial, trial_image, trial_F, trial_defect
        record.append(
            ShootingIteration(
                len(record),
                defect,
                tol,
                products,
                rtol,
                halvings,
                P.evaluations,
                time.perf_counter() - began,
            )
        )
        if progress is not None:
            progress(record[-1])
    converged = defect <= tol
    if converged:
        message = f"period defect {defect:.2g} <= {tol:.2g} after {len(record) - 1} iterations"
    else:
        message += f"; period defect {defect:.3g}, criterion {tol:.2g}"
    z = y * P.weights
    snapshot = P.snapshot_of(z)
    sim.restore(snapshot)
    n = P.n
    return PeriodicState(
        snapshot=snapshot,
        state=State.from_arrays(base.integrator.t, z[:n], z[n : 2 * n], z[2 * n : 3 * n]),
        converged=converged,
        defect=defect,
        tol=tol,
        iterations=tuple(record),
        period_maps=P.evaluations,
        steps=sim.integrator.n_steps - steps_before,
        wall_time_s=time.perf_counter() - began,
        message=message,
    )
