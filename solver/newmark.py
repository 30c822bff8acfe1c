"""Implicit Newmark time integration with Newton iterations (paper Sec. II-E).

The equations of motion (paper Eq. 15) are one residual that must vanish at every time level,

    r(q, q_dot, q_ddot, t) = 0,                  r, q : shape (n,)

with the sign convention of ``docs/solver-conventions.md`` (``r = f_I + f_E + f_a - Q_A -
Q_applied``) and the tangents ``M = dr/dq_ddot``, ``C = dr/dq_dot``, ``K = dr/dq``, shape (n, n).

Newmark scheme (Newmark 1959; Hughes, *The Finite Element Method*, Sec. 9.1)
--------------------------------------------------------------------------
From the state at ``t_n`` to ``t_{n+1} = t_n + dt``::

    q_{n+1}      = q_n + dt q_dot_n + dt^2 [(1/2 - beta) q_ddot_n + beta q_ddot_{n+1}]
    q_dot_{n+1}  = q_dot_n + dt [(1 - gamma) q_ddot_n + gamma q_ddot_{n+1}]
    r(q_{n+1}, q_dot_{n+1}, q_ddot_{n+1}, t_{n+1}) = 0

The unknown is ``q_{n+1}``; velocity and acceleration follow from it, so a Newton correction
``dq`` of ``q_{n+1}`` changes them by ``a1 dq`` and ``a0 dq`` with ``a0 = 1 / (beta dt^2)`` and
``a1 = gamma / (beta dt)``. The Newton matrix is the effective tangent

    S = K + a1 C + a0 M,            S dq = -r.

Predictor: constant acceleration, ``q_ddot_{n+1}^(0) = q_ddot_n`` (exact for a uniformly
accelerated motion). Default ``beta = 1/4, gamma = 1/2`` (average acceleration / trapezoidal
rule): unconditionally stable, second order, no numerical damping, conserves the energy of a
linear undamped (also gyroscopic) system exactly; its discrete frequency is
``(2 / dt) arctan(omega dt / 2)``. Other parameters are accepted with ``0 < beta <= 1/2`` and
``1/2 <= gamma <= 1``; the scheme is unconditionally stable when ``2 beta >= gamma`` and first
order when ``gamma > 1/2``. (``beta = 0``, explicit central difference, is not supported by this
displacement-form iteration.)

Generalized-alpha (``NewmarkParams.rho_inf < 1``; Chung & Hulbert 1993, in the form of Arnold &
Bruels 2007, Multibody Syst. Dyn. 18, Eqs. 7-8). The trapezoidal rule keeps the energy of the
unresolved modes (``omega dt >> 1``: here the axial and high lag-slope modes); in a long,
undamped nonlinear run the moderate-deflection couplings pump energy into them until Newton
fails (seen: the Sec. III blade with an undamped 4 Hz absorber, |q_ddot| from 30 to 1e5 m/s^2
in 40 s). Generalized-alpha damps them (spectral radius ``rho_inf`` at ``omega dt -> inf``) and
stays second order. The equations of motion still hold at ``t_{n+1}`` (outputs are at the time
level); the Newmark formulas are written in an auxiliary acceleration ``a``::

    (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q_ddot_{n+1} + alpha_f q_ddot_n
    q_{n+1}, q_dot_{n+1}: the Newmark formulas above with a in place of q_ddot
    alpha_m = (2 rho_inf - 1) / (rho_inf + 1),  alpha_f = rho_inf / (rho_inf + 1),
    gamma = 1/2 - alpha_m + alpha_f,  beta = (gamma + 1/2)^2 / 4,

so ``a0 = (1 - alpha_m) / ((1 - alpha_f) beta dt^2)``, ``a1 = gamma / (beta dt)`` and ``a``
moves by ``dq / (beta dt^2)``; the predictor keeps ``a_{n+1}^(0) = a_n``. The integrator carries
``a`` (set to ``q_ddot`` at the start and whenever the state arrays are rebound).
``rho_inf = 1`` is the plain Newmark scheme of the parameters above (for the average
acceleration, generalized-alpha with rho_inf = 1 is the same scheme).

Convergence (both tests must pass; either can be switched off with ``inf``)
--------------------------------------------------------------------------
- residual: ``max_i |r_i| / r_scale_i <= tol_residual``. ``r_scale`` has the units of ``r``
  (N for a force DOF, N m for a moment/rotation DOF), so with the default ``r_scale = 1`` the
  tolerance is an absolute one in N (N m). The blade assembly should pass a typical generalized
  force magnitude per DOF.
- increment: ``max_i |dq_i| / q_scale_i <= tol_increment`` on the last Newton correction.
  ``q_scale`` has the units of ``q`` (m, rad, or - for slopes); default 1, off by default
  (``tol_increment = inf``). The predictor (no correction yet) is accepted on the residual test
  alone; with ``tol_residual = inf`` at least one correction is always made.

Optional stopping test ``stop_test="contraction"`` (``newton="reuse"`` only; the default
``"residual"`` is the above alone): the simplified-Newton test of Hairer & Wanner (*Solving
ODEs II*, Sec. IV.8, Eqs. 8.10-8.12). After correction k, with scaled increments ``inc_k =
max_i |dq_k,i| / q_scale_i`` and ``theta_k = inc_k / inc_{k-1}`` (two corrections with one
factorization), the error of the iterate is about ``eta_k inc_k``, ``eta_k = theta_k / (1 -
theta_k)``; on the first correction of a step ``eta_1 = max(eta_old, eps)^0.8`` with
``eta_old`` the eta of the last correction of the previous step (initially 1; kept in
``Scratch.contraction``). The iterate is accepted *before* its residual is evaluated when
``eta_k inc_k <= contraction_kappa * tol_displacement``; otherwise (also for ``theta_k >= 1``
and for the first correction after a mid-step refactorization, where eta is inf) the residual
is evaluated and the tests above, the refactorization rule and the errors below apply
unchanged. When the residual test then accepts an iterate k >= 1, one more correction is
made from that residual (with the stored factors, no evaluation) and accepted: a better iterate,
and a measured ``theta`` for the eta carried to the next step (without it, a step accepted
on its residual after one correction would pass on ``eta_old^0.8``, and eta would creep
towards 1 step after step until no first correction is accepted any more; the extra
correction is not counted in the refactorization rule). This saves the residual evaluation
that only confirms convergence;
``solver.bench`` has the blade setting and its accuracy.

A step that does not converge within ``max_iter`` corrections raises
:class:`NewmarkConvergenceError` and leaves the state at ``t_n`` untouched, so the caller may
retry with a smaller ``dt``.

Fast paths
----------
- ``newton="modified"``: tangents are evaluated and ``S`` factorized once per step, at the
  predictor; later iterations reuse them (linear convergence, cheaper iterations).
- ``newton="reuse"``: the factorized ``S`` is kept across steps and iterations evaluate only
  residuals (``evaluate`` with ``None`` tangents). The tangent is re-evaluated at the current
  iterate and refactorized at once when a correction reduces the scaled residual norm by less
  than a factor ``1 / reuse_ratio`` (``r_k > reuse_ratio r_{k-1}``: slow convergence or
  divergence), and at the predictor of the next step when the steps since the factorization
  have needed more than ``reuse_budget`` corrections beyond ``max(reuse_max_iter,
  n_fresh)`` each, ``n_fresh`` being the corrections of the last step that began with a
  fresh tangent (a stale tangent may cost what a fresh one costs, plus a budget of extra
  corrections about as expensive as a refresh; ``reuse_budget = 0``: refresh after the
  first step slower than a fresh one); also on the first step, after ``dt`` changes, after a
  failed step and after :meth:`NewmarkIntegrator.invalidate_tangent`.
  The accuracy is that of full Newton: it is set by the convergence tests, not by the
  tangent (a stale tangent changes the path, not the tolerance the solution meets). Defaults
  for the blade: ``reuse_ratio = 0.1``, ``reuse_max_iter = 2`` (a fresh tangent converges in
  two corrections, and a tangent evaluation with its LU costs about twenty residual
  evaluations). With ``"reuse"`` (and on the linear path) each factorization also forms the
  explicit inverse ``S^-1`` (LAPACK getri, paid once per factorization) and a correction is
  the product ``dq = -S^-1 r``, a third of the time of two triangular solves at n = 91. The
  inverse is less accurate than the triangular solves only at round-off, ``cond(S) eps``
  relative to dq, which changes the Newton path and not the converged tolerance.
  (Measurements: ``benchmarks/README.md``.)
- tangents kept by phase (``newton="reuse"``, :attr:`NewmarkIntegrator.tangent_slots` > 0):
  for a system whose tangent repeats with a phase (the rotor's azimuth in forward flight), the
  caller names the slot of each step's phase (:attr:`NewmarkIntegrator.tangent_slot`). Each
  factorization's inverse is kept under the slot of its step; a step in another slot than the
  inverse in use starts from that slot's kept inverse when there is one (one revolution old in
  periodic flight, where a single kept tangent goes stale within a few steps). The tests decide
  convergence as before; the first correction with a kept inverse is always tested on its
  residual (the contraction estimate of the step before is another matrix's). A kept inverse
  that fails the ratio test in the step it is tried (one from a revolution before, while the
  response is still changing) is dropped and the step starts again from its predictor with
  what it replaced: the step then is the step of a single kept tangent, bit for bit, for the
  cost of the residual evaluations lost. After a kept inverse is dropped the next 1, then 3,
  7, ... (2^f - 1 after f dropped in a row, at most all slots) kept ones are passed over, so a
  response that changes from one revolution to the next costs few tries.
  The kept inverses are forgotten when ``dt`` changes, by
  :meth:`NewmarkIntegrator.invalidate_tangent`, by :meth:`NewmarkIntegrator.reset` and after
  a failed step; they are part of :meth:`NewmarkIntegrator.save`. A factorization makes a new
  inverse array, so kept ones are never written again (a snapshot holds them by reference).
- compiled reuse iterations: for ``newton="reuse"`` a system may provide compiled residual
  iterations (`solver.system.BladeSystem` does): an attribute ``compiled_newton``, the
  iterations of `_newton_reuse` compiled for its residual by :func:`compiled_newton`, and
  ``compiled_arguments(t1) -> (floats, ints, out_floats, out_ints, out)``, its packed arrays
  with the inputs at ``t1`` written into them. One call runs the residual-only iterations
  (predictor, residual, tests, correction with the stored inverse ``scratch.S_inv``) and
  returns ``STEP_CONVERGED``, ``STEP_MAX_ITER``, ``STEP_NON_FINITE`` or ``STEP_NEED_TANGENT``
  (ratio test failed: the integrator evaluates the tangent at the iterate, refactorizes and
  calls again). On ``STEP_CONVERGED`` the system's ``accept`` has evaluated its outputs at
  the converged iterate and the iterate has been copied into ``state.q, state.q_dot,
  state.q_ddot`` (the integrator then only advances ``state.t``); otherwise the state is
  untouched. Same tests, decisions and errors as the Python loop;
  ``NewmarkIntegrator(..., compiled=False)`` forces the latter.
- ``system.is_linear`` true: ``M, C, K`` are constant and ``r`` is affine, so ``S`` is
  factorized once (at construction or when ``dt`` changes) and each step is one residual
  evaluation at the predictor plus one product with the inverse; no convergence test.

Protocol
--------
A system is any object with ``n_dof: int``, ``is_linear: bool`` and ::

    evaluate(t, q, q_dot, q_ddot, r_out, M_out, C_out, K_out) -> None

writing ``r`` into ``r_out`` (shape (n,)) and the tangents into ``M_out, C_out, K_out``
(shape (n, n)); each tangent argument may be ``None``, meaning "not needed now" (the system
may skip computing it). Inputs must not be modified.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import math
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.linalg import get_lapack_funcs

from solver._jit import JIT

FloatArray = NDArray[np.float64]

__all__ = [
    "IntegratorSnapshot",
    "LinearSystem",
    "NewmarkConvergenceError",
    "NewmarkIntegrator",
    "NewmarkParams",
    "Scratch",
    "State",
    "System",
    "consistent_initial_acceleration",
    "contraction_eta",
]


class System(Protocol):
    """Residual and tangents of the equations of motion (see module docstring)."""

    n_dof: int
    is_linear: bool

    def evaluate(
        self,
        t: float,
        q: FloatArray,
        q_dot: FloatArray,
        q_ddot: FloatArray,
        r_out: FloatArray,
        M_out: FloatArray | None,
        C_out: FloatArray | None,
        K_out: FloatArray | None,
    ) -> None: ...


class NewmarkConvergenceError(RuntimeError):
    """Newton iterations of a Newmark step failed to converge.

    Attributes
    ----------
    t : float
        Time level the step tried to reach, s.
    iterations : int
        Newton corrections performed.
    residual_norm : float
        Last scaled residual norm ``max_i |r_i| / r_scale_i`` (dimensionless).
    """

    def __init__(self, t: float, iterations: int, residual_norm: float, detail: str = ""):
        self.t = t
        self.iterations = iterations
        self.residual_norm = residual_norm
        msg = (
            f"Newmark step to t = {t:.9g} s did not converge after {iterations} Newton "
            f"iterations: scaled residual norm {residual_norm:.3e}"
        )
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)


@dataclass(frozen=True)
class NewmarkParams:
    """Integrator parameters.

    Attributes
    ----------
    beta, gamma : float
        Newmark parameters (-); default average acceleration 1/4, 1/2.
    tol_residual : float
        Tolerance on ``max_i |r_i| / r_scale_i`` (-).
    tol_increment : float
        Tolerance on ``max_i |dq_i| / q_scale_i`` (-); ``inf`` disables the test.
    max_iter : int
        Maximum Newton corrections per step.
    newton : str
        ``"full"`` (tangent at every iterate), ``"modified"`` (tangent of the predictor) or
        ``"reuse"`` (factorized tangent kept across steps; see the module docstring).
    reuse_ratio : float
        ``"reuse"`` only: refactorize when a correction leaves ``r_k > reuse_ratio r_{k-1}``
        (scaled residual norms), 0 < reuse_ratio < 1.
    reuse_max_iter : int
        ``"reuse"`` only: a step that needs more corrections than this (and than the last
        step begun with a fresh tangent) with one factorization makes the next step start
        with a fresh tangent (>= 1), once the extra corrections since the factorization
        exceed ``reuse_budget``.
    reuse_budget : int
        ``"reuse"`` only: extra corrections (beyond ``reuse_max_iter`` and a fresh tangent's
        count, summed over the steps since the factorization) tolerated before the tangent
        is refreshed (>= 0).
    stop_test : str
        ``"residual"`` (default: the tests above, each after a residual evaluation) or
        ``"contraction"`` (``"reuse"`` only): also accept the iterate after correction k,
        without evaluating the residual there, when the Hairer-Wanner estimate of its error
        ``eta_k max_i |dq_k,i| / q_scale_i <= contraction_kappa * tol_displacement`` (see
        the module docstring).
    tol_displacement : float
        ``"contraction"`` only: tolerance on the scaled displacement error (-), finite.
    contraction_kappa : float
        ``"contraction"`` only: safety factor kappa of the estimate (-), 0 < kappa <= 1.
    rho_inf : float
        Spectral radius at infinite frequency (-), 0 <= rho_inf <= 1: 1 (default) is the
        Newmark scheme of ``beta, gamma``; below 1, generalized-alpha, which sets beta and
        gamma itself (leave them at their defaults; see the module docstring).
    """

    beta: float = 0.25
    gamma: float = 0.5
    tol_residual: float = 1e-8
    tol_increment: float = math.inf
    max_iter: int = 20
    newton: str = "full"
    reuse_ratio: float = 0.1
    reuse_max_iter: int = 2
    reuse_budget: int = 0
    stop_test: str = "residual"
    tol_displacement: float = math.inf
    contraction_kappa: float = 0.1
    rho_inf: float = 1.0

    def scheme(self) -> tuple[float, float, float, float]:
        """``(alpha_m, alpha_f, beta, gamma)`` (-): generalized-alpha from ``rho_inf`` (module
        docstring), or ``(0, 0, beta, gamma)`` at ``rho_inf = 1``."""
        rho = self.rho_inf
        if rho == 1.0:
            return 0.0, 0.0, self.beta, self.gamma
        alpha_m, alpha_f = (2.0 * rho - 1.0) / (rho + 1.0), rho / (rho + 1.0)
        gamma = 0.5 - alpha_m + alpha_f
        return alpha_m, alpha_f, 0.25 * (gamma + 0.5) ** 2, gamma

    def __post_init__(self) -> None:
        if not (0.0 <= self.rho_inf <= 1.0):
            raise ValueError(f"rho_inf must satisfy 0 <= rho_inf <= 1, got {self.rho_inf}")
        if self.rho_inf < 1.0 and (self.beta, self.gamma) != (0.25, 0.5):
            raise ValueError("rho_inf < 1 sets beta and gamma; leave them at their defaults")
        if not (0.0 < self.beta <= 0.5):
            raise ValueError(f"beta must satisfy 0 < beta <= 1/2, got {self.beta}")
        if not (0.5 <= self.gamma <= 1.0):
            raise ValueError(f"gamma must satisfy 1/2 <= gamma <= 1, got {self.gamma}")
        if not (self.tol_residual > 0.0 and self.tol_increment > 0.0):
            raise ValueError("tolerances must be positive (use inf to disable one)")
        if self.stop_test not in ("residual", "contraction"):
            raise ValueError(
                f"stop_test must be 'residual' or 'contraction', got {self.stop_test!r}"
            )
        if self.stop_test == "contraction":
            if self.newton != "reuse":
                raise ValueError("stop_test='contraction' needs newton='reuse'")
            if not (self.tol_displacement > 0.0 and math.isfinite(self.tol_displacement)):
                raise ValueError("stop_test='contraction' needs a finite tol_displacement > 0")
            if not (0.0 < self.contraction_kappa <= 1.0):
                raise ValueError(
                    f"contraction_kappa must satisfy 0 < kappa <= 1, got {self.contraction_kappa}"
                )
        elif math.isinf(self.tol_residual) and math.isinf(self.tol_increment):
            raise ValueError("at least one of tol_residual, tol_increment must be finite")
        if self.max_iter < 1:
            raise ValueError(f"max_iter must be >= 1, got {self.max_iter}")
        if self.newton not in ("full", "modified", "reuse"):
            raise ValueError(f"newton must be 'full', 'modified' or 'reuse', got {self.newton!r}")
        if not (0.0 < self.reuse_ratio < 1.0):
            raise ValueError(
                f"reuse_ratio must satisfy 0 < reuse_ratio < 1, got {self.reuse_ratio}"
            )
        if self.reuse_max_iter < 1:
            raise ValueError(f"reuse_max_iter must be >= 1, got {self.reuse_max_iter}")
        if self.reuse_budget < 0:
            raise ValueError(f"reuse_budget must be >= 0, got {self.reuse_budget}")


@dataclass
class State:
    """Kinematic state at one time level.

    Attributes
    ----------
    t : float
        Time, s.
    q, q_dot, q_ddot : ndarray, shape (n,)
        Generalized coordinates, rates and accelerations (units of each DOF, per s, per s^2).
    """

    t: float
    q: FloatArray
    q_dot: FloatArray
    q_ddot: FloatArray

    @classmethod
    def from_arrays(cls, t: float, q, q_dot, q_ddot) -> State:
        """Copy the inputs into fresh contiguous float64 arrays (all of one shape (n,))."""
        arrs = [np.array(a, dtype=np.float64, copy=True).reshape(-1) for a in (q, q_dot, q_ddot)]
        if not (arrs[0].shape == arrs[1].shape == arrs[2].shape):
            raise ValueError("q, q_dot, q_ddot must have the same shape (n,)")
        return cls(float(t), *arrs)


# The control array of the compiled iterations (`Scratch.control`, float64): the settings,
# written when dt or the parameters change; the counters of a call (in and out); then the
# arrays the Python iterations share with it, as views: `Scratch.contraction` (the scaled
# increment before the last one, the eta of the previous step), `Scratch.alpha` (the
# generalized-alpha coefficients) and `Scratch.residual_history` (max_iter + 1).
_CONTROL_DT, _CONTROL_A0, _CONTROL_A1 = 0, 1, 2
_CONTROL_TOL_RESIDUAL, _CONTROL_TOL_INCREMENT, _CONTROL_REUSE_RATIO = 3, 4, 5
_CONTROL_MAX_ITER = 6
_CONTROL_TOL_CONTRACTION = 7  # < 0: the contraction stopping test is off
_CONTROL_PREDICT, _CONTROL_ITERATE, _CONTROL_PREV_RESIDUAL, _CONTROL_INCREMENT = 8, 9, 10, 11
_CONTROL_SINCE_FACTORIZATION, _CONTROL_RESIDUAL = 12, 13
_CONTROL_CONTRACTION, _CONTROL_ALPHA, _CONTROL_HISTORY = 14, 16, 20


@dataclass
class Scratch:
    """Work arrays, allocated once (n = number of DOF). Values at ``t_{n+1}`` unless stated.

    Attributes
    ----------
    q, q_dot, q_ddot : (n,)  Newton iterate.
    r : (n,)                 residual at the iterate.
    M, C, K : (n, n)         tangents (C order, written by the system).
    S : (n, n)               effective tangent / its LU factors (Fortran order, overwritten).
    S_inv : (n, n)           ``S^-1`` (Fortran order) for ``newton="reuse"`` and the linear
                             path (see the module docstring).
    rhs : (n,)               right-hand side ``-r`` / correction ``dq``.
    r_scale, q_scale : (n,)  norm weights (units of r, of q).
    residual_history : (max_iter + 1,)  scaled residual norms of the last step, per iterate
                             (NaN where not evaluated).
    contraction : (2,)       ``stop_test="contraction"``: the scaled increment before the last
                             one, then the eta of the last correction (in) / of the previous
                             step (out; see `contraction_eta`).
    vectors : (12, n)        one buffer whose rows are the integrator's state ``q, q_dot,
                             q_ddot`` at t_n (rows 0-2) and ``q, q_dot, q_ddot, r, rhs,
                             r_scale, q_scale`` above (rows 3-9, which those fields view), and
                             the generalized-alpha acceleration ``a`` at t_n and of the iterate
                             (rows 10-11), so that a compiled step takes one argument for all.
    alpha : (4,)             ``[on, alpha_m, alpha_f, 1 / (beta dt^2)]`` of generalized-alpha
                             (``on`` = 0: plain Newmark; set by the integrator).
    control : (20 + max_iter + 1,)  the control array of the compiled iterations (settings,
                             counters; layout at `_newton_reuse`), of which ``contraction``,
                             ``alpha`` and ``residual_history`` are views.
    """

    q: FloatArray
    q_dot: FloatArray
    q_ddot: FloatArray
    r: FloatArray
    M: FloatArray
    C: FloatArray
    K: FloatArray
    S: FloatArray
    S_inv: FloatArray
    rhs: FloatArray
    r_scale: FloatArray
    q_scale: FloatArray
    residual_history: FloatArray
    piv: NDArray[np.int32] | None = field(default=None)
    contraction: FloatArray = field(default_factory=lambda: np.array([0.0, 1.0]))
    vectors: FloatArray = field(default_factory=lambda: np.zeros((12, 0)))
    alpha: FloatArray = field(default_factory=lambda: np.zeros(4))
    control: FloatArray = field(default_factory=lambda: np.zeros(_CONTROL_HISTORY))

    @classmethod
    def allocate(cls, n: int, max_iter: int, r_scale, q_scale) -> Scratch:
        def weights(w, name: str) -> FloatArray:
            out = np.empty(n)
            out[:] = w
            if not np.all(np.isfinite(out) & (out > 0.0)):
                raise ValueError(f"{name} must be finite and positive")
            return out

        vectors = np.zeros((12, n))
        vectors[8] = weights(r_scale, "r_scale")
        vectors[9] = weights(q_scale, "q_scale")
        control = np.zeros(_CONTROL_HISTORY + max_iter + 1)
        contraction = control[_CONTROL_CONTRACTION : _CONTROL_CONTRACTION + 2]
        contraction[:] = (0.0, 1.0)
        history = control[_CONTROL_HISTORY:]
        history[:] = np.nan
        return cls(
            q=vectors[3],
            q_dot=vectors[4],
            q_ddot=vectors[5],
            r=vectors[6],
            M=np.zeros((n, n)),
            C=np.zeros((n, n)),
            K=np.zeros((n, n)),
            S=np.zeros((n, n), order="F"),
            S_inv=np.zeros((n, n), order="F"),
            rhs=vectors[7],
            r_scale=vectors[8],
            q_scale=vectors[9],
            residual_history=history,
            contraction=contraction,
            vectors=vectors,
            alpha=control[_CONTROL_ALPHA : _CONTROL_ALPHA + 4],
            control=control,
        )


STATE_ROWS = (0, 1, 2, 10)
"""Rows of `Scratch.vectors` holding the state at t_n: q, q_dot, q_ddot, the generalized-alpha
acceleration a."""


@dataclass(frozen=True)
class IntegratorSnapshot:
    """Everything a `NewmarkIntegrator` step depends on, copied (`NewmarkIntegrator.save`).

    The state (``t``, s; the rows of `Scratch.vectors`: q, q_dot, q_ddot and the
    generalized-alpha acceleration, and the norm weights), the time step ``dt`` (s) and the
    kept Newton matrices (``S`` and its LU pivots, ``S_inv``, the contraction estimate, which
    factorization is valid): with them the Newton path, and so the result, of the next step
    is reproduced exactly. About ``2 n^2`` floats (130 kB at n = 91), and the inverses kept by
    slot (``slot_tangents``, None where none is kept; held by reference, never written again),
    the slot of the inverse in use (``active_slot``, -1: none) and the back-off of the tries
    (``slot_tries``: kept inverses dropped in a row, kept ones still to pass over).
    """

    t: float
    dt: float
    vectors: FloatArray
    S: FloatArray
    S_inv: FloatArray
    piv: NDArray[np.int32] | None
    contraction: FloatArray
    flags: tuple[bool, bool, bool]
    fresh_iterations: int
    extra_corrections: int
    slot_tangents: tuple[FloatArray | None, ...] = ()
    active_slot: int = -1
    slot_tries: tuple[int, int] = (0, 0)

    def state_vector(self) -> FloatArray:
        """``z = (q, q_dot, q_ddot, a)`` (4 n,), a copy: what one step maps to the next (the
        generalized-alpha acceleration ``a`` included)."""
        return self.vectors[list(STATE_ROWS)].reshape(-1).copy()

    def with_state_vector(self, z: FloatArray) -> IntegratorSnapshot:
        """This snapshot with its state replaced by ``z`` (4 n,), see `state_vector`."""
        vectors = self.vectors.copy()
        vectors[list(STATE_ROWS)] = np.asarray(z, dtype=np.float64).reshape(4, -1)
        return dataclasses.replace(self, vectors=vectors)


#: Outcomes of a system's compiled reuse iterations (`compiled_newton`, module docstring).
STEP_CONVERGED, STEP_NEED_TANGENT, STEP_MAX_ITER, STEP_NON_FINITE = 0, 1, 2, 3


# --------------------------------------------------------------------------------------------
# Kernels (no allocation; all outputs caller-provided)
# --------------------------------------------------------------------------------------------


@numba.njit(**JIT)
def _predict(q_n, qd_n, qdd_n, dt, q, qd, qdd):  # pragma: no cover - jit
    """Constant-acceleration predictor: q_ddot_{n+1} = q_ddot_n in the Newmark formulas.

    beta and gamma drop out ((1/2 - beta) a_n + beta a_n = a_n / 2, and likewise for gamma).
    All arrays shape (n,); dt in s; writes q, qd, qdd.
    """
    for i in range(q_n.shape[0]):
        qdd[i] = qdd_n[i]
        qd[i] = qd_n[i] + dt * qdd_n[i]
        q[i] = q_n[i] + dt * qd_n[i] + 0.5 * dt * dt * qdd_n[i]


@numba.njit(**JIT)
def _effective_tangent(M, C, K, a0, a1, S):  # pragma: no cover - jit
    """S = K + a1 C + a0 M; M, C, K, S shape (n, n); a0 in 1/s^2, a1 in 1/s."""
    n = M.shape[0]
    for j in range(n):
        for i in range(n):
            S[i, j] = K[i, j] + a1 * C[i, j] + a0 * M[i, j]


@numba.njit(**JIT)
def _correct(dq, a0, a1, q, qd, qdd):  # pragma: no cover - jit
    """Apply a Newton correction dq of q_{n+1}: q += dq, qd += a1 dq, qdd += a0 dq."""
    for i in range(dq.shape[0]):
        q[i] += dq[i]
        qd[i] += a1 * dq[i]
        qdd[i] += a0 * dq[i]


@numba.njit(**JIT)
def _start_step(vectors, dt, alpha):  # pragma: no cover - jit
    """The predictor into the iterate rows 3-5 of `Scratch.vectors` from the state rows 0-2:
    `_predict`, or with generalized-alpha (``alpha[0] != 0``) ``a_{n+1} = a_n`` (rows 10, 11)
    in the Newmark formulas and ``q_ddot`` from the alpha relation (module docstring)."""
    if alpha[0] == 0.0:
        _predict(vectors[0], vectors[1], vectors[2], dt, vectors[3], vectors[4], vectors[5])
        return
    am, af = alpha[1], alpha[2]
    q_n, qd_n, qdd_n, a_n = vectors[0], vectors[1], vectors[2], vectors[10]
    q, qd, qdd, a = vectors[3], vectors[4], vectors[5], vectors[11]
    for i in range(q_n.shape[0]):
        a[i] = a_n[i]
        qd[i] = qd_n[i] + dt * a_n[i]
        q[i] = q_n[i] + dt * qd_n[i] + 0.5 * dt * dt * a_n[i]
        qdd[i] = ((1.0 - am) * a_n[i] + am * a_n[i] - af * qdd_n[i]) / (1.0 - af)


@numba.njit(**JIT)
def _correct_iterate(dq, a0, a1, vectors, alpha):  # pragma: no cover - jit
    """`_correct` of the iterate rows 3-5, and the generalized-alpha ``a`` (row 11)."""
    _correct(dq, a0, a1, vectors[3], vectors[4], vectors[5])
    if alpha[0] != 0.0:
        a, c = vectors[11], alpha[3]
        for i in range(dq.shape[0]):
            a[i] += c * dq[i]


@numba.njit(**JIT)
def _commit_iterate(vectors):  # pragma: no cover - jit
    """The state rows 0-2 and 10 take the converged iterate (rows 3-5 and 11)."""
    for i in range(vectors.shape[1]):
        vectors[0, i] = vectors[3, i]
        vectors[1, i] = vectors[4, i]
        vectors[2, i] = vectors[5, i]
        vectors[10, i] = vectors[11, i]


@numba.njit(**JIT)
def _neg_matvec(A, x, out):  # pragma: no cover - jit
    """out = -A x, A (n, n) in Fortran order (column by column: unit stride, vectorized)."""
    n = x.shape[0]
    for i in range(n):
        out[i] = 0.0
    for j in range(n):
        xj = x[j]
        if xj != 0.0:
            for i in range(n):
                out[i] -= A[i, j] * xj


@numba.njit(**JIT)
def _negate_into(x, out):  # pragma: no cover - jit
    for i in range(x.shape[0]):
        out[i] = -x[i]


@numba.njit(**JIT)
def _scaled_inf_norm(x, scale):  # pragma: no cover - jit
    """max_i |x_i| / scale_i (NaN if any x_i is NaN)."""
    m = 0.0
    for i in range(x.shape[0]):
        v = abs(x[i]) / scale[i]
        if not v <= m:  # also catches NaN
            m = v
    return m


@numba.njit(**JIT)
def contraction_eta(k, since, inc, inc_prev, eta_old):  # pragma: no cover - jit
    """Hairer-Wanner factor eta_k (-) of the error estimate ``eta_k |dq_k|`` of iterate k.

    ``inc, inc_prev`` the scaled increments of corrections k and k - 1, ``since`` the
    corrections with the current factorization, ``eta_old`` the factor of the previous step.
    With two increments of one factorization (``since >= 2``) ``theta = inc / inc_prev`` and
    ``eta = theta / (1 - theta)`` (inf if theta >= 1: no contraction); on the first correction
    of a step ``max(eta_old, eps)^0.8`` (Hairer & Wanner, Solving ODEs II, Sec. IV.8); on the
    first correction after a mid-step refactorization inf (no estimate).
    """
    if since >= 2:
        if inc_prev <= 0.0:
            return 0.0 if inc == 0.0 else math.inf
        theta = inc / inc_prev
        if not theta < 1.0:
            return math.inf
        return theta / (1.0 - theta)
    if k == 1:
        return max(eta_old, 2.220446049250313e-16) ** 0.8
    return math.inf


# --------------------------------------------------------------------------------------------
# Compiled reuse iterations, generic over the system's residual
# --------------------------------------------------------------------------------------------


def system_residual(floats, ints, q, q_dot, q_ddot, r):  # pragma: no cover - bound per system
    """The system's compiled residual r(q, q_dot, q_ddot) (n,) into ``r``, from its packed
    arrays (inputs at t_{n+1} included): a stand-in that `compiled_newton` binds."""
    raise NotImplementedError("bound by compiled_newton")


def system_accept(floats, ints, q, out_floats, out_ints, out):  # pragma: no cover - bound
    """The system's outputs at the converged iterate ``q`` (before it is committed), e.g.
    loads into ``out_floats``, ``out``; returns False if they are not finite (the step then
    fails): a stand-in that `compiled_newton` binds."""
    raise NotImplementedError("bound by compiled_newton")


def _newton_reuse(
    floats, ints, out_floats, out_ints, out, control, vectors, S_inv
):  # pragma: no cover - compiled per system by compiled_newton
    """Residual-only Newton iterations of a ``newton="reuse"`` step (module docstring).

    From iterate ``control[_CONTROL_ITERATE]`` (the predictor, made here from the state rows
    with the counters reset, when ``control[_CONTROL_PREDICT]``) with the inverse effective
    tangent ``S_inv``: evaluate r (`system_residual`), test, correct, as
    `NewmarkIntegrator.step`, until convergence (STEP_CONVERGED), ``max_iter`` corrections
    (STEP_MAX_ITER), a non-finite residual (STEP_NON_FINITE) or a correction that reduced the
    scaled residual by less than ``1 / reuse_ratio`` (STEP_NEED_TANGENT: the caller
    refactorizes at the iterate). The counters k, prev, inc, since and the last scaled
    residual go back into ``control``. With ``control[_CONTROL_TOL_CONTRACTION] >= 0``
    (``stop_test="contraction"``) an iterate k > 0 is also accepted, before its residual is
    evaluated, when ``contraction_eta * inc <= control[_CONTROL_TOL_CONTRACTION]``; the eta
    of the previous step is replaced by that of the last correction on convergence (after
    the free correction that follows an acceptance on the residual, as in the Python path).
    On convergence `system_accept` evaluates the system's outputs at the iterate, then the
    iterate is copied into the state rows (the step is committed); outputs that are not
    finite make the step STEP_NON_FINITE and leave the state as it was.
    """
    # rows of `Scratch.vectors`: state at t_n (0-2), iterate (3-5), r, rhs, weights (6-9),
    # generalized-alpha a (10-11)
    q, qd, qdd = vectors[3], vectors[4], vectors[5]
    r, rhs, r_scale, q_scale = vectors[6], vectors[7], vectors[8], vectors[9]
    c = control
    dt, a0, a1 = c[_CONTROL_DT], c[_CONTROL_A0], c[_CONTROL_A1]
    tol_r, tol_i = c[_CONTROL_TOL_RESIDUAL], c[_CONTROL_TOL_INCREMENT]
    ratio, max_iter = c[_CONTROL_REUSE_RATIO], int(c[_CONTROL_MAX_ITER])
    tol_c = c[_CONTROL_TOL_CONTRACTION]
    contraction = c[_CONTROL_CONTRACTION : _CONTROL_CONTRACTION + 2]
    alpha = c[_CONTROL_ALPHA : _CONTROL_ALPHA + 4]
    history = c[_CONTROL_HISTORY:]
    if c[_CONTROL_PREDICT] != 0.0:
        _start_step(vectors, dt, alpha)
        for i in range(history.shape[0]):
            history[i] = np.nan
        k, prev, inc, since = 0, math.nan, 0.0, 0
    else:
        k, prev = int(c[_CONTROL_ITERATE]), c[_CONTROL_PREV_RESIDUAL]
        inc, since = c[_CONTROL_INCREMENT], int(c[_CONTROL_SINCE_FACTORIZATION])
    inc_prev, eta_old = contraction[0], contraction[1]
    eta = np.inf
    res = prev  # the last evaluated residual (reported if the first test accepts)
    status = STEP_MAX_ITER
    while True:
        if tol_c >= 0.0 and k > 0:
            eta = contraction_eta(k, since, inc, inc_prev, eta_old)
            if eta * inc <= tol_c:  # accepted without evaluating r here
                status = STEP_CONVERGED
                contraction[1] = eta
                break
        system_residual(floats, ints, q, qd, qdd, r)
        res = _scaled_inf_norm(r, r_scale)
        history[k] = res
        if not math.isfinite(res):
            status = STEP_NON_FINITE
            break
        inc_ok = inc <= tol_i if k > 0 else math.isfinite(tol_r)
        if res <= tol_r and inc_ok:
            status = STEP_CONVERGED
            if tol_c >= 0.0 and k > 0:  # one free correction, as the Python path
                _neg_matvec(S_inv, r, rhs)
                inc_prev = inc
                inc = _scaled_inf_norm(rhs, q_scale)
                _correct_iterate(rhs, a0, a1, vectors, alpha)
                eta = contraction_eta(k + 1, since + 1, inc, inc_prev, eta_old)
                contraction[1] = eta if math.isfinite(eta) else 1.0
                k += 1
            break
        if k == max_iter:
            status = STEP_MAX_ITER
            break
        if k > 0 and res > ratio * prev:
            status = STEP_NEED_TANGENT
            break
        _neg_matvec(S_inv, r, rhs)
        since += 1
        prev = res
        inc_prev = inc
        inc = _scaled_inf_norm(rhs, q_scale)
        _correct_iterate(rhs, a0, a1, vectors, alpha)
        k += 1
    if status == STEP_CONVERGED and not system_accept(floats, ints, q, out_floats, out_ints, out):
        status = STEP_NON_FINITE
        res = math.nan
    if status == STEP_CONVERGED:  # commit: the state moves to the converged iterate
        _commit_iterate(vectors)
    c[_CONTROL_ITERATE] = k
    contraction[0] = inc_prev
    c[_CONTROL_PREV_RESIDUAL] = prev
    c[_CONTROL_INCREMENT] = inc
    c[_CONTROL_SINCE_FACTORIZATION] = since
    c[_CONTROL_RESIDUAL] = res
    return status


_COMPILED_NEWTON: dict[str, tuple[object, object, object]] = {}


def _fingerprint(*functions: Any) -> str:
    """A short hash of the functions' qualified names and source files."""
    digest = hashlib.sha1(usedforsecurity=False)
    for fn in functions:
        py = getattr(fn, "py_func", fn)
        digest.update(f"{py.__module__}.{py.__qualname__}".encode())
        source = inspect.getsourcefile(py)
        if source is not None:
            digest.update(Path(source).read_bytes())
    return digest.hexdigest()[:12]


def compiled_newton(name: str, residual, accept):
    """`_newton_reuse` compiled for one system: ``residual`` and ``accept`` (numba functions
    with the signatures of `system_residual`, `system_accept`) in place of the stand-ins.

    The template's code object is copied into a function whose globals name the system's
    kernels, and that function is compiled with `solver._jit.JIT` under a name of its own,
    ``_newton_reuse__<name>_<fingerprint>``: so it is cached across processes like any
    kernel of this module (its signature holds arrays only), each system apart, and the
    residual is called directly (not through a function pointer). What was measured against
    numba's first-class functions and ``overload``: ``benchmarks/README.md``. numba keys a
    cached function on its own source file; the fingerprint (of the two functions' names and
    source files) makes a new cache entry when they change. A change in a kernel they call
    from another file is not seen by numba (as for any caller); `solver._jit` drops the
    caches when any solver source changed.
    ``name`` must be an identifier, bound once per process.
    """
    if not name.isidentifier():
        raise ValueError(f"name must be an identifier, got {name!r}")
    known = _COMPILED_NEWTON.get(name)
    if known is not None:
        if known[0] is not residual or known[1] is not accept:
            raise ValueError(f"compiled_newton({name!r}) is already bound to other functions")
        return known[2]
    namespace = dict(_newton_reuse.__globals__)
    namespace["system_residual"] = residual
    namespace["system_accept"] = accept
    code = _newton_reuse.__code__
    function = types.FunctionType(
        code, namespace, f"_newton_reuse__{name}_{_fingerprint(residual, accept)}"
    )
    function.__qualname__ = function.__name__
    function.__module__ = __name__
    function.__doc__ = _newton_reuse.__doc__
    dispatcher = numba.njit(**JIT)(function)
    _COMPILED_NEWTON[name] = (residual, accept, dispatcher)
    return dispatcher


# --------------------------------------------------------------------------------------------
# Integrator
# --------------------------------------------------------------------------------------------

_getrf, _getrs, _getri, _getri_lwork = get_lapack_funcs(
    ("getrf", "getrs", "getri", "getri_lwork"), (np.zeros((1, 1)),)
)


class NewmarkIntegrator:
    """Implicit Newmark integrator holding State (at ``t_n``) and Scratch.

    Parameters
    ----------
    system : System
        Residual and tangents (see module docstring).
    state : State
        Initial state; copied. Its ``q_ddot`` should be consistent (see
        :func:`consistent_initial_acceleration`).
    dt : float
        Time step, s.
    params : NewmarkParams, optional
    r_scale : float or array_like (n,), optional
        Residual weights, units of r (N, N m). Default 1.
    q_scale : float or array_like (n,), optional
        Increment weights, units of q (m, rad, -). Default 1.
    compiled : bool, optional
        Use the system's compiled iterations (``compiled_newton``) for ``newton="reuse"`` when it
        has them (default); False forces the Python iteration (the reference path).

    Attributes
    ----------
    state : State
        Current state (time level ``t_n``; advanced in place by :meth:`step`).
    scratch : Scratch
    last_iterations : int
        Newton corrections of the last step (1 on the linear path).
    last_step_compiled : bool
        Whether the system's compiled iterations accepted the last step (its ``accept``,
        e.g. the loads, then ran at the converged iterate).
    n_steps, n_iterations, n_factorizations : int
        Counters since construction.
    """

    def __init__(
        self,
        system: System,
        state: State,
        dt: float,
        params: NewmarkParams | None = None,
        r_scale=1.0,
        q_scale=1.0,
        compiled: bool = True,
    ):
        self.system = system
        self._compiled = compiled
        self.params = params if params is not None else NewmarkParams()
        n = int(system.n_dof)
        if state.q.shape != (n,):
            raise ValueError(f"state has shape {state.q.shape}, system has n_dof = {n}")
        start = State.from_arrays(state.t, state.q, state.q_dot, state.q_ddot)
        self.scratch = Scratch.allocate(n, self.params.max_iter, r_scale, q_scale)
        vectors = self.scratch.vectors
        vectors[0], vectors[1], vectors[2] = start.q, start.q_dot, start.q_ddot
        vectors[10] = start.q_ddot  # generalized-alpha: a starts at q_ddot
        self._state_rows = (vectors[0], vectors[1], vectors[2])
        self.state = State(start.t, *self._state_rows)
        self.is_linear = bool(getattr(system, "is_linear", False))
        self._update_fast_path()
        self._use_inverse = False  # set by each factorization (see _factorize)
        self._getri_lwork = max(1, int(_getri_lwork(n)[0]))
        self._lu_valid = False
        self._tangent_valid = False  # S holds a factorized (possibly stale) effective tangent
        self._fresh_iterations = 0  # corrections of the last step begun with a fresh tangent
        self._extra_corrections = 0  # beyond the fresh count, since the factorization
        self._slot_tangents: list[FloatArray | None] = []  # kept inverses by slot
        self._slot = -1  # slot of the next step (tangent_slot)
        self._active_slot = -1  # slot whose inverse is in scratch.S_inv
        # what a kept inverse tried in this step replaced: (S_inv, extra corrections, eta)
        self._replaced: tuple[FloatArray, int, float] | None = None
        self._failed_tries = 0  # kept inverses dropped in a row
        self._skip_tries = 0  # kept inverses to pass over before trying one again
        self.n_tangents_taken = 0  # kept inverses tried (counter)
        self.n_tangents_dropped = 0  # of which dropped
        self.last_iterations = 0
        self.last_step_compiled = False
        self.n_steps = 0
        self.n_iterations = 0
        self.n_factorizations = 0
        self.dt = dt

    # --- time step --------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Time step, s. Setting it invalidates the linear-path factorization."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        value = float(value)
        if not (value > 0.0 and math.isfinite(value)):
            raise ValueError(f"dt must be positive and finite, got {value}")
        self._dt = value
        am, af, b, g = self.params.scheme()
        self._a0 = 1.0 / (b * value * value)  # d q_ddot / d q_{n+1}, 1/s^2
        if af != 0.0 or am != 0.0:  # generalized-alpha (module docstring)
            self._a0 *= (1.0 - am) / (1.0 - af)
        self._a1 = g / (b * value)  # d q_dot / d q_{n+1}, 1/s
        on = 1.0 if self.params.rho_inf < 1.0 else 0.0
        self.scratch.alpha[:] = (on, am, af, 1.0 / (b * value * value))
        self._write_control_settings()
        self._lu_valid = False
        self._tangent_valid = False
        self._forget_slot_tangents()

    @property
    def params(self) -> NewmarkParams:
        """Integrator parameters; setting ones with another scheme (beta, gamma, rho_inf)
        recomputes the coefficients of ``dt``."""
        return self._params

    @params.setter
    def params(self, value: NewmarkParams) -> None:
        old = getattr(self, "_params", None)
        self._params = value
        if old is not None and old.scheme() != value.scheme():
            self.dt = self._dt  # new coefficients (and a fresh factorization)
        if hasattr(self, "is_linear"):
            self._update_fast_path()
            self._write_control_settings()

    def _write_control_settings(self) -> None:
        """The settings of the compiled iterations into `Scratch.control` (module docstring)."""
        p, c = self._params, self.scratch.control
        c[_CONTROL_DT], c[_CONTROL_A0], c[_CONTROL_A1] = self._dt, self._a0, self._a1
        c[_CONTROL_TOL_RESIDUAL], c[_CONTROL_TOL_INCREMENT] = p.tol_residual, p.tol_increment
        c[_CONTROL_REUSE_RATIO], c[_CONTROL_MAX_ITER] = p.reuse_ratio, p.max_iter
        contraction = p.stop_test == "contraction"
        tol_c = p.contraction_kappa * p.tol_displacement if contraction else -1.0
        c[_CONTROL_TOL_CONTRACTION] = tol_c

    @property
    def compiled(self) -> bool:
        """Use the system's compiled iterations (``compiled_newton``) when it has them."""
        return self._compiled

    @compiled.setter
    def compiled(self, value: bool) -> None:
        self._compiled = bool(value)
        self._update_fast_path()

    @property
    def next_step_compiled(self) -> bool:
        """Whether the next step runs the system's compiled iterations from a kept tangent
        (commits only through them: they converged)."""
        return self._tangent_valid and self._compiled_reuse

    @property
    def tangent_slots(self) -> int:
        """Number of slots of kept inverses (module docstring, "tangents kept by phase");
        0 (default) keeps one inverse. Setting it forgets the kept ones."""
        return len(self._slot_tangents)

    @tangent_slots.setter
    def tangent_slots(self, n: int) -> None:
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
            raise ValueError(f"tangent_slots must be an int >= 0, got {n!r}")
        self._slot_tangents = [None] * int(n)
        self._slot = -1
        self._active_slot = -1

    @property
    def tangent_slot(self) -> int:
        """Slot of the next step's phase, 0 <= slot < `tangent_slots` (-1: none)."""
        return self._slot

    @tangent_slot.setter
    def tangent_slot(self, slot: int) -> None:
        if not -1 <= slot < len(self._slot_tangents):
            n = len(self._slot_tangents)
            raise ValueError(f"tangent_slot must be in [-1, {n}), got {slot}")
        self._slot = slot

    def _forget_slot_tangents(self) -> None:
        for i in range(len(self._slot_tangents)):
            self._slot_tangents[i] = None
        self._active_slot = -1
        self._replaced = None
        self._failed_tries = self._skip_tries = 0

    def _failed_step(self) -> None:
        """A step that failed: the next starts with a fresh tangent and no kept inverses."""
        self._tangent_valid = False
        self._forget_slot_tangents()

    def _take_slot_tangent(self) -> None:
        """A step in another slot than the inverse in use tries that slot's kept inverse, if
        any (module docstring). Its first correction has no contraction estimate (eta
        infinite), so the residual it leaves is evaluated and the ratio test judges it."""
        self._replaced = None
        slot = self._slot
        if slot == self._active_slot or slot < 0:
            return
        self._active_slot = slot
        kept = self._slot_tangents[slot]
        if kept is None or not (self._tangent_valid and self._use_inverse):
            return
        if self._skip_tries > 0:
            self._skip_tries -= 1
            return
        s = self.scratch
        self._replaced = (s.S_inv, self._extra_corrections, float(s.contraction[1]))
        s.S_inv = kept
        self._extra_corrections = 0
        s.contraction[1] = math.inf
        self.n_tangents_taken += 1

    def _drop_tried_tangent(self) -> bool:
        """The kept inverse tried in this step failed the ratio test: drop it and put back what
        it replaced (True; the step then starts again), unless none was tried (False)."""
        if self._replaced is None:
            return False
        s = self.scratch
        self._slot_tangents[self._active_slot] = None
        s.S_inv, self._extra_corrections, s.contraction[1] = self._replaced
        self._replaced = None
        self._failed_tries += 1  # back off: pass over the next 1, 3, 7, ... kept inverses
        self._skip_tries = min(2**self._failed_tries - 1, len(self._slot_tangents))
        self.n_tangents_dropped += 1
        return True

    def _tried_tangent_converged(self) -> None:
        if self._replaced is not None:
            self._replaced = None
            self._failed_tries = 0

    def _update_fast_path(self) -> None:
        self._compiled_newton: Any = getattr(self.system, "compiled_newton", None)
        self._compiled_reuse = (
            not self.is_linear
            and self._params.newton == "reuse"
            and self._compiled
            and self._compiled_newton is not None
        )

    def save(self) -> IntegratorSnapshot:
        """A copy of everything the next step depends on (see `IntegratorSnapshot`)."""
        self._sync_state_rows()
        s = self.scratch
        return IntegratorSnapshot(
            t=self.state.t,
            dt=self._dt,
            vectors=s.vectors.copy(),
            S=s.S.copy(order="F"),
            S_inv=s.S_inv.copy(order="F"),
            piv=None if s.piv is None else s.piv.copy(),
            contraction=s.contraction.copy(),
            flags=(self._tangent_valid, self._lu_valid, self._use_inverse),
            fresh_iterations=self._fresh_iterations,
            extra_corrections=self._extra_corrections,
            slot_tangents=tuple(self._slot_tangents),
            active_slot=self._active_slot,
            slot_tries=(self._failed_tries, self._skip_tries),
        )

    def load(self, snapshot: IntegratorSnapshot) -> None:
        """Return to a state saved by :meth:`save` (of an integrator of the same system and
        parameters): the next step is then bit for bit the step that followed the save."""
        s = self.scratch
        if snapshot.vectors.shape != s.vectors.shape:
            raise ValueError(
                f"snapshot of {snapshot.vectors.shape[1]} DOF, integrator has {s.q.shape[0]}"
            )
        self.dt = snapshot.dt
        self._sync_state_rows()
        s.vectors[...] = snapshot.vectors
        s.S[...] = snapshot.S
        s.S_inv = np.array(snapshot.S_inv, order="F")  # a kept inverse is never written
        s.piv = None if snapshot.piv is None else snapshot.piv.copy()
        s.contraction[...] = snapshot.contraction
        self._tangent_valid, self._lu_valid, self._use_inverse = snapshot.flags
        self._fresh_iterations = snapshot.fresh_iterations
        self._extra_corrections = snapshot.extra_corrections
        if len(snapshot.slot_tangents) == len(self._slot_tangents):
            self._slot_tangents = list(snapshot.slot_tangents)
            self._active_slot = snapshot.active_slot
            self._failed_tries, self._skip_tries = snapshot.slot_tries
        else:  # saved with another number of slots (or none): start them afresh
            self._forget_slot_tangents()
        self.state.t = snapshot.t

    def reset(self, state: State) -> None:
        """Continue from ``state`` (copied; its q_ddot should be consistent): the
        generalized-alpha acceleration restarts at q_ddot and the next step refactorizes."""
        s = self.scratch
        if state.q.shape != s.q.shape:
            raise ValueError(f"state has shape {state.q.shape}, integrator {s.q.shape}")
        self._sync_state_rows()
        s.vectors[0], s.vectors[1], s.vectors[2] = state.q, state.q_dot, state.q_ddot
        s.vectors[10] = state.q_ddot
        self.state.t = float(state.t)
        self._tangent_valid = False
        self._lu_valid = False
        self._forget_slot_tangents()

    def refresh_tangent(self) -> None:
        """Evaluate the tangents at the current state and factorize the effective tangent now
        (what a step that asks for a fresh tangent pays; the bench times it)."""
        self._sync_state_rows()
        st, s = self.state, self.scratch
        self.system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, s.r, s.M, s.C, s.K)
        self._factorize()

    def invalidate_tangent(self) -> None:
        """Make the next ``newton="reuse"`` step start with a fresh tangent.

        Never needed for accuracy (the residual test decides convergence); useful after a
        large change of the system (rotor speed, absorber tuning) to save the slow iterations
        that would detect the stale tangent.
        """
        self._tangent_valid = False
        self._forget_slot_tangents()

    # --- helpers ----------------------------------------------------------------------------
    def _factorize(self) -> None:
        s = self.scratch
        self._tangent_valid = False
        self._extra_corrections = 0
        _effective_tangent(s.M, s.C, s.K, self._a0, self._a1, s.S)
        lu, piv, info = _getrf(s.S, overwrite_a=1)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"effective tangent K + a1 C + a0 M is singular (getrf info = {info})"
            )
        if lu is not s.S:  # pragma: no cover - only if LAPACK had to copy
            s.S[...] = lu
        s.piv = piv
        # "reuse" and the linear path: many corrections per factorization (module docstring)
        self._use_inverse = self.is_linear or self.params.newton == "reuse"
        if self._use_inverse:  # a new array: a kept inverse is never written again
            inv, info = _getri(s.S.copy(order="F"), piv, lwork=self._getri_lwork, overwrite_lu=1)
            if info != 0:  # pragma: no cover - getrf already caught a singular S
                raise np.linalg.LinAlgError(f"getri info = {info}")
            s.S_inv = inv
            if self._slot >= 0:
                self._slot_tangents[self._slot] = inv
                self._active_slot = self._slot
        self._tangent_valid = True
        self.n_factorizations += 1

    def _solve_correction(self) -> FloatArray:
        """rhs <- S^{-1} (-r); returns the correction dq (a view of Scratch memory)."""
        s = self.scratch
        if self._use_inverse:
            _neg_matvec(s.S_inv, s.r, s.rhs)
            return s.rhs
        _negate_into(s.r, s.rhs)
        x, info = _getrs(s.S, s.piv, s.rhs, overwrite_b=1)
        if info != 0:  # pragma: no cover - getrs only fails on bad arguments
            raise np.linalg.LinAlgError(f"getrs info = {info}")
        return x

    def _commit(self, t1: float) -> None:
        _commit_iterate(self.scratch.vectors)  # the state arrays are its rows 0-2
        self.state.t = t1
        self.n_steps += 1

    def _sync_state_rows(self) -> None:
        """Keep ``state.q, q_dot, q_ddot`` the rows 0-2 of `Scratch.vectors`: arrays the
        caller rebound are taken into the rows (and restart the generalized-alpha ``a``)."""
        st, rows = self.state, self._state_rows
        if st.q is not rows[0] or st.q_dot is not rows[1] or st.q_ddot is not rows[2]:
            rows[0][:], rows[1][:], rows[2][:] = st.q, st.q_dot, st.q_ddot
            st.q, st.q_dot, st.q_ddot = rows
            self.scratch.vectors[10] = st.q_ddot

    # --- public -----------------------------------------------------------------------------
    def step(self) -> State:
        """Advance the state from ``t_n`` to ``t_n + dt``; returns :attr:`state`.

        Raises
        ------
        NewmarkConvergenceError
            No convergence within ``params.max_iter`` corrections (state left at ``t_n``).
        """
        self._sync_state_rows()
        st = self.state
        self.last_step_compiled = False
        if self._slot_tangents:
            self._take_slot_tangent()
        if self._tangent_valid and self._compiled_reuse:
            return self._step_compiled(st.t + self._dt)  # predictor, history in compiled code
        s, p = self.scratch, self.params
        sysm = self.system
        dt, a0, a1 = self._dt, self._a0, self._a1
        t1 = st.t + dt
        _start_step(s.vectors, dt, s.alpha)
        s.residual_history[:] = np.nan

        if self.is_linear:
            if not self._lu_valid:
                sysm.evaluate(t1, s.q, s.q_dot, s.q_ddot, s.r, s.M, s.C, s.K)
                self._factorize()
                self._lu_valid = True
            else:
                sysm.evaluate(t1, s.q, s.q_dot, s.q_ddot, s.r, None, None, None)
            s.residual_history[0] = _scaled_inf_norm(s.r, s.r_scale)
            dq = self._solve_correction()
            _correct_iterate(dq, a0, a1, s.vectors, s.alpha)
            if not math.isfinite(_scaled_inf_norm(s.q, s.q_scale)):
                raise NewmarkConvergenceError(t1, 1, math.nan, "non-finite solution")
            self.last_iterations = 1
            self.n_iterations += 1
            self._commit(t1)
            return st

        if self._compiled_reuse:
            return self._step_compiled(t1)
        full = p.newton == "full"
        reuse = p.newton == "reuse"
        inc = inc_prev = 0.0
        res = prev = math.nan
        since = 0  # corrections with the current factorization ("reuse")
        fresh_start = reuse and not self._tangent_valid
        contraction = p.stop_test == "contraction"
        tol_c = p.contraction_kappa * p.tol_displacement if contraction else -1.0
        eta = math.inf
        for k in range(p.max_iter + 1):
            if contraction and k > 0:
                eta = contraction_eta(k, since, inc, inc_prev, s.contraction[1])
                if eta * inc <= tol_c:  # accepted without evaluating r here
                    self._reuse_bookkeeping(fresh_start, k, since)
                    s.contraction[1] = eta
                    return self._accept(t1, k)
            if reuse:
                need_tangent = k == 0 and not self._tangent_valid
            else:
                need_tangent = full or k == 0
            if need_tangent:
                sysm.evaluate(t1, s.q, s.q_dot, s.q_ddot, s.r, s.M, s.C, s.K)
            else:
                sysm.evaluate(t1, s.q, s.q_dot, s.q_ddot, s.r, None, None, None)
            res = _scaled_inf_norm(s.r, s.r_scale)
            s.residual_history[k] = res
            if not math.isfinite(res):
                self._failed_step()
                raise NewmarkConvergenceError(t1, k, res, "non-finite residual")
            # The predictor (k = 0) has no increment: accept it on an active residual test only.
            inc_ok = inc <= p.tol_increment if k > 0 else math.isfinite(p.tol_residual)
            if res <= p.tol_residual and inc_ok:
                if contraction and k > 0:
                    # one more correction from the residual just evaluated (the stored
                    # factors, no evaluation): a better iterate, and the contraction eta of
                    # the next step's first correction (not counted in ``since``)
                    dq = self._solve_correction()
                    inc_prev, inc = inc, _scaled_inf_norm(dq, s.q_scale)
                    _correct_iterate(dq, a0, a1, s.vectors, s.alpha)
                    eta = contraction_eta(k + 1, since + 1, inc, inc_prev, s.contraction[1])
                    s.contraction[1] = eta if math.isfinite(eta) else 1.0
                    k += 1
                if reuse:
                    self._reuse_bookkeeping(fresh_start, k, since)
                return self._accept(t1, k)
            if k == p.max_iter:
                break
            if reuse and not need_tangent and k > 0:
                if res > p.reuse_ratio * prev:
                    if self._drop_tried_tangent():  # the step again with the replaced inverse
                        self.n_iterations += k
                        return self.step()
                    # convergence slowed: fresh tangent at this iterate (r is recomputed)
                    sysm.evaluate(t1, s.q, s.q_dot, s.q_ddot, s.r, s.M, s.C, s.K)
                    need_tangent = True
            if need_tangent:
                self._factorize()
                since = 0
            dq = self._solve_correction()
            since += 1
            prev = res
            inc_prev = inc
            inc = _scaled_inf_norm(dq, s.q_scale)
            _correct_iterate(dq, a0, a1, s.vectors, s.alpha)
        self._failed_step()
        raise NewmarkConvergenceError(
            t1,
            p.max_iter,
            res,
            f"tol_residual {p.tol_residual:.1e}, last scaled increment {inc:.3e}, "
            f"tol_increment {p.tol_increment:.1e}",
        )

    def _step_compiled(self, t1: float) -> State:
        """``newton="reuse"`` step through the system's ``compiled_newton`` (see the module
        docstring).

        The same iteration, tests and bookkeeping as the Python loop of :meth:`step`; only the
        (rare) fresh tangents are evaluated and factorized here in Python.
        """
        st, s, p = self.state, self.scratch, self._params
        sysm, c = self.system, s.control
        fresh_start = not self._tangent_valid
        if fresh_start:  # predictor made by step(); fresh tangent at it
            sysm.evaluate(t1, s.q, s.q_dot, s.q_ddot, s.r, s.M, s.C, s.K)
            res = _scaled_inf_norm(s.r, s.r_scale)
            s.residual_history[0] = res
            if not math.isfinite(res):
                raise NewmarkConvergenceError(t1, 0, res, "non-finite residual")
            if res <= p.tol_residual and math.isfinite(p.tol_residual):
                self._fresh_iterations = 0
                return self._accept(t1, 0)
            self._factorize()
            self._correct_once(res, 0)
        else:
            c[_CONTROL_PREDICT] = 1.0  # the compiled call predicts and resets the counters
        floats, ints, out_floats, out_ints, out = sysm.compiled_arguments(t1)  # type: ignore[attr-defined]
        newton = self._compiled_newton
        while True:
            status = newton(floats, ints, out_floats, out_ints, out, c, s.vectors, s.S_inv)
            k = int(c[_CONTROL_ITERATE])
            if status == STEP_CONVERGED:  # the compiled call has committed the iterate
                self._tried_tangent_converged()
                since = int(c[_CONTROL_SINCE_FACTORIZATION])
                if fresh_start or since > p.reuse_max_iter:
                    self._reuse_bookkeeping(fresh_start, k, since)
                st.t = t1
                self.n_steps += 1
                self.last_iterations = k
                self.n_iterations += k
                self.last_step_compiled = True
                return st
            res = c[_CONTROL_RESIDUAL]
            if status == STEP_NON_FINITE:
                self._failed_step()
                raise NewmarkConvergenceError(t1, k, res, "non-finite residual")
            if status == STEP_MAX_ITER:
                self._failed_step()
                raise NewmarkConvergenceError(
                    t1,
                    p.max_iter,
                    res,
                    f"tol_residual {p.tol_residual:.1e}, last scaled increment "
                    f"{c[_CONTROL_INCREMENT]:.3e}, tol_increment {p.tol_increment:.1e}",
                )
            # STEP_NEED_TANGENT: convergence slowed
            if self._drop_tried_tangent():  # the step again with the replaced inverse
                self.n_iterations += k
                c[_CONTROL_PREDICT] = 1.0
                continue
            sysm.evaluate(t1, s.q, s.q_dot, s.q_ddot, s.r, s.M, s.C, s.K)  # fresh tangent here
            self._factorize()
            self._correct_once(res, k)

    def _reuse_bookkeeping(self, fresh_start: bool, k: int, since: int) -> None:
        """``"reuse"``: record a fresh start's corrections, or refresh a slow stale tangent."""
        if fresh_start:
            self._fresh_iterations = k
            return
        extra = since - max(self._params.reuse_max_iter, self._fresh_iterations)
        if extra > 0:
            self._extra_corrections += extra
            if self._extra_corrections > self._params.reuse_budget:
                self._tangent_valid = False  # slower than with a fresh tangent: refresh

    def _correct_once(self, res: float, k: int) -> None:
        """One correction of iterate ``k`` with the current factors (its scaled residual
        ``res``); the counters of the compiled call that continues from it into
        `Scratch.control`."""
        s = self.scratch
        dq = self._solve_correction()
        inc = _scaled_inf_norm(dq, s.q_scale)
        _correct_iterate(dq, self._a0, self._a1, s.vectors, s.alpha)
        c = s.control
        c[_CONTROL_PREDICT], c[_CONTROL_ITERATE] = 0.0, k + 1
        c[_CONTROL_PREV_RESIDUAL], c[_CONTROL_INCREMENT] = res, inc
        c[_CONTROL_SINCE_FACTORIZATION] = 1

    def _accept(self, t1: float, k: int) -> State:
        self._tried_tangent_converged()
        self.last_iterations = k
        self.n_iterations += k
        self._commit(t1)
        return self.state

    def run(
        self,
        n_steps: int,
        t_out: FloatArray | None = None,
        q_out: FloatArray | None = None,
        q_dot_out: FloatArray | None = None,
        q_ddot_out: FloatArray | None = None,
        callback: Callable[[State], None] | None = None,
    ) -> State:
        """Take ``n_steps`` steps, recording into optional arrays.

        Parameters
        ----------
        n_steps : int
        t_out : ndarray, shape (n_steps + 1,), optional
            Times, s; row 0 is the initial state.
        q_out, q_dot_out, q_ddot_out : ndarray, shape (n_steps + 1, n), optional
        callback : callable, optional
            Called with the (read-only by contract) state after each step.
        """
        outs = (q_out, q_dot_out, q_ddot_out)
        st = self.state
        n = st.q.shape[0]
        for o in outs:
            if o is not None and o.shape != (n_steps + 1, n):
                raise ValueError(f"output arrays must have shape ({n_steps + 1}, {n})")
        if t_out is not None and t_out.shape != (n_steps + 1,):
            raise ValueError(f"t_out must have shape ({n_steps + 1},)")

        def record(i: int) -> None:
            if t_out is not None:
                t_out[i] = st.t
            for o, v in zip(outs, (st.q, st.q_dot, st.q_ddot), strict=True):
                if o is not None:
                    o[i] = v

        record(0)
        for i in range(1, n_steps + 1):
            self.step()
            record(i)
            if callback is not None:
                callback(st)
        return st


_ROUND_OFF_FLOOR = 1e-6
"""`consistent_initial_acceleration` accepts a residual that Newton no longer reduces (by half)
when it is below this fraction of the reference (-): the round-off of internal forces that
balance (centrifugal tension ~1e5 N at 300 rpm leaves ~1e-11 N), far below any physical force."""


def consistent_initial_acceleration(
    system: System,
    t: float,
    q,
    q_dot,
    tol: float = 1e-12,
    max_iter: int = 10,
    q_ddot_guess=None,
) -> FloatArray:
    """Acceleration satisfying ``r(q, q_dot, q_ddot, t) = 0`` at given q, q_dot.

    Newton on ``q_ddot`` with tangent ``M``; for ``r`` linear in ``q_ddot`` (all mechanical
    systems) the first iteration ``M q_ddot = -r(q, q_dot, 0, t)`` is exact.

    Parameters
    ----------
    system : System
    t : float
        Time, s.
    q, q_dot : array_like, shape (n,)
    tol : float
        Relative tolerance on the residual, ``max|r| <= tol * max(1, max|r(q_ddot=0)|)`` (-);
        a residual that a correction no longer halves is accepted below ``1e-6`` of that
        reference (the round-off floor of large balanced forces, e.g. centrifugal tension).
    max_iter : int
    q_ddot_guess : array_like, shape (n,), optional
        Starting guess (default zero).

    Returns
    -------
    ndarray, shape (n,)
        q_ddot, units of q per s^2.
    """
    n = int(system.n_dof)
    q = np.asarray(q, dtype=np.float64).reshape(n)
    q_dot = np.asarray(q_dot, dtype=np.float64).reshape(n)
    a = np.zeros(n) if q_ddot_guess is None else np.array(q_ddot_guess, dtype=np.float64)
    r = np.empty(n)
    M = np.empty((n, n))
    ref = prev = None
    for _ in range(max_iter + 1):
        system.evaluate(t, q, q_dot, a, r, M, None, None)
        norm = float(np.max(np.abs(r))) if n else 0.0
        if ref is None:
            ref = max(1.0, norm)
        if norm <= tol * ref:
            return a
        if prev is not None and norm > 0.5 * prev and norm <= _ROUND_OFF_FLOOR * ref:
            return a  # no progress at the round-off floor of large balanced internal forces
        prev = norm
        a -= np.linalg.solve(M, r)
    raise NewmarkConvergenceError(float(t), max_iter, norm, "consistent initial acceleration")


class LinearSystem:
    """``r = M q_ddot + C q_dot + K q - f(t)`` with constant matrices (``is_linear = True``).

    Parameters
    ----------
    M, C, K : array_like, shape (n, n)
        Mass (kg, kg m^2), damping (N s/m ...), stiffness (N/m ...) matrices.
    force : callable ``force(t, f_out) -> None``, optional
        Writes the applied generalized force at time t (s) into ``f_out``, shape (n,). Default
        zero.
    """

    is_linear = True

    def __init__(self, M, C, K, force: Callable[[float, FloatArray], None] | None = None):
        self.M = np.ascontiguousarray(M, dtype=np.float64)
        self.C = np.ascontiguousarray(C, dtype=np.float64)
        self.K = np.ascontiguousarray(K, dtype=np.float64)
        n = self.M.shape[0]
        for name, A in (("M", self.M), ("C", self.C), ("K", self.K)):
            if A.shape != (n, n):
                raise ValueError(f"{name} must have shape ({n}, {n}), got {A.shape}")
        self.n_dof = n
        self.force = force
        self._f = np.zeros(n)
        self._tmp = np.zeros(n)

    def evaluate(self, t, q, q_dot, q_ddot, r_out, M_out, C_out, K_out) -> None:
        np.dot(self.M, q_ddot, out=r_out)
        np.dot(self.C, q_dot, out=self._tmp)
        r_out += self._tmp
        np.dot(self.K, q, out=self._tmp)
        r_out += self._tmp
        if self.force is not None:
            self.force(t, self._f)
            r_out -= self._f
        if M_out is not None:
            M_out[...] = self.M
        if C_out is not None:
            C_out[...] = self.C
        if K_out is not None:
            K_out[...] = self.K
