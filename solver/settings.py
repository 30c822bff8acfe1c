"""The recommended integrator settings for stepping the blade, in one place.

Every time loop (`solver.simulation.RotorSimulation`, and through it the shake runs and the
bench) builds its Newmark parameters and norm weights here, from a :class:`StepSettings`.

- Scheme: generalized-alpha with ``rho_inf = BLADE_RHO_INF`` (second order). It damps the
  unresolved modes (axial, high lag slope: ``omega dt >> 1``) that the trapezoidal rule keeps
  and that the moderate-deflection couplings pump up in a long, lightly damped run until
  Newton fails (`solver.newmark`).
- Newton: the factorized tangent kept across steps (``newton="reuse"``), refreshed when a
  correction contracts slowly, or when the extra corrections it has cost since it was
  factorized add up to about what a refresh costs (`REUSE_BUDGET`). With the air loads, whose
  tangent changes with azimuth in forward flight, one kept tangent per azimuth sector
  (`TANGENTS_PER_REVOLUTION`), each refreshed in its sector and taken again there a revolution
  later.
- Residual test: ``max_i |r_i| / r_scale_i <= tol_residual`` with ``r_scale =
  BladeSystem.residual_scale(F)`` (F on force DOFs, F l_e on moment DOFs), F the blade weight
  by default: every residual below 0.06 N for the Table 1 blade.
- Stopping test ``"contraction"`` (Hairer & Wanner, Solving ODEs II, Sec. IV.8): accept an
  iterate without evaluating its residual when the estimated error ``eta_k |dq_k|`` is below
  ``contraction_kappa * tol_displacement`` on ``q_scale_i = r_scale_i / |S_ii|``
  (`blade_displacement_scale`): the residual test's bound in force-equivalent units.

The Newton error these settings leave is at most 1/200 of the Newmark truncation error at
dt = 1/360 rev (the change when dt is halved), on the pluck and under the Sec. III tip force:
measured by ``benchmarks/bench_tolerance.py``, table in ``benchmarks/README.md``, asserted in
``tests/solver/test_compiled_step.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from solver.modes import linearized_about_equilibrium
from solver.newmark import NewmarkParams

if TYPE_CHECKING:
    from solver.system import BladeSystem

BLADE_RHO_INF = 0.9
"""Generalized-alpha spectral radius at infinite frequency of the blade settings (-): the
unresolved modes lose 10 % per step, the low modes are undamped to 1e-6 per step at
omega dt = 0.01."""
TOL_RESIDUAL = 1e-4
"""Newton tolerance on ``max |r_i| / r_scale_i`` (-), r_scale of the blade weight."""
TOL_DISPLACEMENT = 1e-2
"""``tol_q`` of the contraction stopping test (-), q_scale of `blade_displacement_scale`."""
CONTRACTION_KAPPA = 0.1
"""Safety factor kappa of the contraction stopping test (-)."""
REUSE_BUDGET = 20
"""Extra corrections a kept tangent may cost before it is refreshed (-): a refresh (tangent
evaluation and LU with the inverse, ~0.25 ms at 91 DOF) costs about twenty residual
evaluations, so refreshing earlier costs more than the corrections it saves (the Sec. III
shake at 1e-6: 16 % less CPU time than refreshing after the first slow step)."""
TANGENTS_PER_REVOLUTION = 72
"""Azimuth sectors of kept tangents with the air loads (-): 5 deg each. In forward flight one
kept tangent contracts too slowly after about 10 deg of azimuth; a tangent kept per sector
from the revolution before does not (the trimmed 1/rev absorber rotor at mu 0.15, 1 deg: a
refresh every 10 steps with one, about one a revolution with 72 sectors, 4.8 MB of kept
inverses at 91 DOF; with 36 sectors one every 18 steps; `benchmarks/README.md`)."""
GRAVITY_M_S2 = 9.80665
"""Standard gravity (m/s^2), for the force scale ``W = m_blade g``."""


@dataclass(frozen=True)
class StepSettings:
    """How a time step is solved (module docstring); the defaults are the recommended ones.

    Attributes
    ----------
    rho_inf : float
        Generalized-alpha spectral radius at infinity (-), 0 <= rho_inf <= 1.
    tol_residual : float
        Residual tolerance (-) on the weights ``residual_scale(force_scale_n)``.
    force_scale_n : float or None
        Typical generalized force F (N) of the weights; None: the blade weight.
    stop_test : str
        ``"contraction"`` (default) or ``"residual"``.
    tol_displacement, contraction_kappa : float
        The contraction test's tolerance and safety factor (-).
    newton : str
        `solver.newmark.NewmarkParams.newton`: ``"reuse"`` (default), ``"modified"``, ``"full"``.
    max_iter : int
        Newton corrections per step before the step fails.
    reuse_budget : int
        Extra corrections a kept tangent may cost before it is refreshed
        (`NewmarkParams.reuse_budget`).
    tangents_per_revolution : int
        With the air loads and ``newton="reuse"``: azimuth sectors, each with a kept tangent
        (`solver.newmark`, "tangents kept by phase"); 0 keeps one tangent.
    """

    rho_inf: float = BLADE_RHO_INF
    tol_residual: float = TOL_RESIDUAL
    force_scale_n: float | None = None
    stop_test: str = "contraction"
    tol_displacement: float = TOL_DISPLACEMENT
    contraction_kappa: float = CONTRACTION_KAPPA
    newton: str = "reuse"
    max_iter: int = 20
    reuse_budget: int = REUSE_BUDGET
    tangents_per_revolution: int = TANGENTS_PER_REVOLUTION

    def __post_init__(self) -> None:
        n = self.tangents_per_revolution
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 3600:
            raise ValueError(f"tangents_per_revolution must be an int in [0, 3600], got {n!r}")
        if self.force_scale_n is not None and not (
            math.isfinite(self.force_scale_n) and self.force_scale_n > 0.0
        ):
            raise ValueError(f"force_scale_n must be finite and > 0 N, got {self.force_scale_n}")
        self.newmark_params()  # validates the rest

    def with_changes(self, **changes: Any) -> StepSettings:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)

    def newmark_params(self) -> NewmarkParams:
        """The `NewmarkParams` of these settings (the contraction test needs ``"reuse"``)."""
        contraction = self.stop_test == "contraction"
        extra: dict[str, Any] = {}
        if contraction:
            extra = dict(
                tol_displacement=self.tol_displacement, contraction_kappa=self.contraction_kappa
            )
        return NewmarkParams(
            tol_residual=self.tol_residual,
            max_iter=self.max_iter,
            newton=self.newton,
            reuse_budget=self.reuse_budget,
            stop_test=self.stop_test,
            rho_inf=self.rho_inf,
            **extra,
        )

    def force_scale(self, system: BladeSystem) -> float:
        """F (N): ``force_scale_n`` or the blade weight ``m_blade g``."""
        if self.force_scale_n is not None:
            return self.force_scale_n
        return system.model.blade_mass_kg * GRAVITY_M_S2

    def residual_weights(self, system: BladeSystem) -> np.ndarray:
        """``r_scale = system.residual_scale(F)`` (n_dof,): N on force DOFs, N m on moments."""
        return system.residual_scale(self.force_scale(system))

    def norm_weights(self, system: BladeSystem, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(r_scale, q_scale)`` (units of r, of q; each (n_dof,)) for time step ``dt`` (s);
        q_scale is 1 unless the contraction test uses it (`blade_displacement_scale`)."""
        r_scale = self.residual_weights(system)
        if self.stop_test != "contraction":
            return r_scale, np.ones(system.n_dof)
        return r_scale, blade_displacement_scale(system, dt, r_scale)


def blade_newton_tolerance(
    system: BladeSystem, newton: str = "reuse", **params: Any
) -> tuple[NewmarkParams, np.ndarray]:
    """The residual-test settings: ``(params, r_scale)``; extra keyword arguments replace
    fields of the `NewmarkParams`."""
    settings = StepSettings(stop_test="residual", newton=newton)
    r_scale, _ = settings.norm_weights(system, math.inf)
    return replace(settings.newmark_params(), **params), r_scale


def effective_tangent_diagonals(system: BladeSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diagonals of M, C, K (n_dof,) of the system linearized at its static equilibrium."""
    _, M, C, K = linearized_about_equilibrium(system)
    return np.diag(M).copy(), np.diag(C).copy(), np.diag(K).copy()


def displacement_scale(
    r_scale: np.ndarray, diagonals: tuple[np.ndarray, np.ndarray, np.ndarray], dt: float
) -> np.ndarray:
    """``q_scale_i = r_scale_i / |S_ii|`` with ``S_ii = K_ii + (2 / dt) C_ii + (4 / dt^2)
    M_ii`` (the average-acceleration effective tangent at ``dt``, s): the displacement of
    DOF i under the force ``r_scale_i`` (N, N m) on it alone."""
    dM, dC, dK = diagonals
    return np.asarray(r_scale, dtype=float) / np.abs(dK + (2.0 / dt) * dC + (4.0 / dt**2) * dM)


def blade_displacement_scale(system: BladeSystem, dt: float, r_scale: np.ndarray) -> np.ndarray:
    """`displacement_scale` of the system at its static equilibrium, time step ``dt`` (s)."""
    return displacement_scale(r_scale, effective_tangent_diagonals(system), dt)


def blade_contraction_tolerance(
    system: BladeSystem, dt: float, **params: Any
) -> tuple[NewmarkParams, np.ndarray, np.ndarray]:
    """The recommended settings (contraction test): ``(params, r_scale, q_scale)`` at ``dt``
    (s); extra keyword arguments replace fields of the `NewmarkParams`."""
    settings = StepSettings()
    r_scale, q_scale = settings.norm_weights(system, dt)
    return replace(settings.newmark_params(), **params), r_scale, q_scale
