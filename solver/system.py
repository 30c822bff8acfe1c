"""The blade-absorber equations of motion (paper Eq. 15): `BladeSystem`.

The residual of ``docs/solver-conventions.md``,

    r(q, q_dot, q_ddot, t) = f_I + f_E + f_a + f_h + C_s q_dot - Q_applied = 0,

is the sum of the force terms of `solver.terms`, one module each (their list, `TERMS`, is the
one registration of a term):

- ``inertia``: the inertial forces of the distributed blade mass (Eq. 6-10);
- ``elastic``: the elastic beam elements (Eq. 1-4);
- ``point_masses``: point (tip) masses fixed to sections (``model.point_masses``);
- ``absorber``: the absorber mass (Eq. 14) and its spring and damper ``k_a y_a + c_a
  y_a_dot`` (Sec. II-D);
- ``hinges``: hinge springs and dampers of sprung or free hinges;
- ``structural_damping``: ``C_s q_dot``, modal on chosen modes of the nonrotating blade;
- ``applied``: applied generalized forces (a tip shaker, for Sec. III), from a callback.

Aerodynamic forces (Eq. 11-13) are not among them yet.

`BladeSystem` packs the terms' data once (`solver.terms._packing`), writes the inputs of a
step into the packed arrays (swashplate pitch, rotor speed, absorber tuning, applied force)
and evaluates the generated sum: the residual alone or with its tangents
(`solver.terms._assembly_generated`). The compiled Newton iterations of the integrator call the
same residual (`solver.newmark.compiled_newton`), and evaluate the loads of the converged
iterate before it is committed (`attach_loads`).

The pitch angle of the pitch frame is ``theta_p(t) + theta_h`` with the swashplate input
``theta_p = theta_0 + theta_1c cos(psi) + theta_1s sin(psi)`` and ``psi = psi_0 + Omega t``.

Applied forces and the Newton iterate: ``applied_force(t, out)`` sees the time only; it is
evaluated once per step (and per evaluation on the Python path) and holds for every iterate,
so the compiled iterations keep it. A force that depends on the iterate (aerodynamics) is a
compiled term (its kernels get q, q_dot, q_ddot like every term, and inputs of its own in its
slots); to try one out in Python first, ``iterate_force(t, q, q_dot, q_ddot, out)`` is called
at every residual evaluation with the iterate, without tangent (the Newton matrix leaves its
derivatives out), and only on the Python iterations: a system with one has no compiled
iterations (``compiled_newton`` is None; a step then costs the Python loop: 36 us against 26
us on the bench blade with a callback that does nothing).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from solver._jit import JIT
from solver._loads_kernel import _packed_loads
from solver.damping import structural_damping_matrix
from solver.dofs import DofMap, build_dof_map
from solver.newmark import compiled_newton
from solver.params import BladeModel
from solver.structure.element import N_DOF, _element_elastic, element_work
from solver.terms import absorber, aerodynamics, applied, elastic, structural_damping
from solver.terms._assembly_generated import SEGMENTS
from solver.terms._assembly_generated import residual as _terms_residual
from solver.terms._assembly_generated import residual_tangent as _terms_residual_tangent
from solver.terms._packing import (
    STEP_AZIMUTH,
    STEP_OMEGA,
    STEP_PITCH,
    STEP_PITCH_ACCEL,
    STEP_PITCH_RATE,
    STEP_TIME,
    PackedTerms,
    TermSetup,
)

AppliedForce = Callable[[float, np.ndarray], None]
"""``force(t, out)``: add the applied generalized forces at time ``t`` (s) into ``out`` (n,)."""
IterateForce = Callable[[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]
"""``force(t, q, q_dot, q_ddot, out)``: add applied generalized forces that depend on the
Newton iterate into ``out`` (n,) (module docstring: the Python iterations only)."""


@dataclass
class Controls:
    """Inputs that may change between steps (SI units, angles in rad).

    Attributes
    ----------
    collective_rad, lateral_cyclic_rad, longitudinal_cyclic_rad : float
        theta_0, theta_1c, theta_1s of the swashplate.
    """

    collective_rad: float = 0.0
    lateral_cyclic_rad: float = 0.0
    longitudinal_cyclic_rad: float = 0.0


@numba.njit(**JIT)
def _blade_accept(floats, ints, q, loads_floats, loads_ints, deflections):  # pragma: no cover
    """The loads of `solver._loads_kernel` at the converged iterate q when attached
    (`BladeSystem.attach_loads`; ``loads_ints`` empty: none); False if not finite."""
    if loads_ints.shape[0] == 0:
        return True
    return _packed_loads(q, loads_floats, loads_ints, floats[STEP_PITCH], deflections)


_BLADE_NEWTON = compiled_newton("blade", _terms_residual, _blade_accept)
"""The compiled reuse-Newton iterations of the blade (`solver.newmark.compiled_newton`)."""


class BladeSystem:
    """The assembled blade-absorber structure: a `solver.newmark.System`.

    Parameters
    ----------
    model : BladeModel
    applied_force : callable, optional
        ``force(t, out)`` adding applied generalized forces (N, N m) into ``out`` (n_dof,);
        time only (module docstring). Changeable later through the attribute.
    iterate_force : callable, optional
        ``force(t, q, q_dot, q_ddot, out)`` adding forces that depend on the iterate, called
        at every evaluation; such a system has no compiled iterations (module docstring).
    structural_damping : ndarray (n_dof, n_dof), optional
        ``C_s``; by default built from ``model.damping`` on the nonrotating blade without
        absorber (see :func:`solver.damping.structural_damping_matrix`); an empty array means
        none.
    n_gauss_inertia : int
        Gauss points per element for the inertial forces (4 integrates the consistent mass
        matrix of the undeformed element exactly).
    n_gauss_elastic : int
        Gauss points per element for the elastic forces.

    Attributes
    ----------
    dofs : DofMap
    controls : Controls
        Swashplate pitch, changeable between steps.
    rotor_speed_rad_s : float
        Omega (rad/s), changeable between steps with :meth:`set_rotor_speed`.
    absorber_stiffness_n_m, absorber_damping_ns_m : float
        k_a, c_a, changeable between steps (retuning in flight).
    compiled_newton
        The compiled Newton iterations of `solver.newmark` for this system, or None (with
        an ``iterate_force``).
    """

    is_linear = False

    def __init__(
        self,
        model: BladeModel,
        *,
        applied_force: AppliedForce | None = None,
        iterate_force: IterateForce | None = None,
        structural_damping: np.ndarray | None = None,
        n_gauss_inertia: int = 4,
        n_gauss_elastic: int = 6,
    ) -> None:
        self.model = model
        self.dofs: DofMap = build_dof_map(model)
        self.n_dof = self.dofs.n_dof
        self.controls = Controls()
        self.rotor_speed_rad_s = model.rotor.rotor_speed_rad_s
        self._psi0 = 0.0
        self._t0 = 0.0
        self.element_length_m = model.length_m / model.n_elements
        self._n_gauss = (n_gauss_elastic, n_gauss_inertia)
        if structural_damping is None:
            structural_damping = structural_damping_matrix(model, self.dofs, BladeSystem)
        elif structural_damping.size == 0:  # explicitly none
            structural_damping = np.zeros((self.n_dof, self.n_dof))
        self._applied_force: AppliedForce | None = None
        absorber_tuning = (
            (model.absorber.stiffness_n_m, model.absorber.damping_ns_m)
            if model.absorber is not None
            else (0.0, 0.0)
        )
        self._absorber_tuning = absorber_tuning
        self._aero_inputs: np.ndarray | None = None
        self.structural_damping = structural_damping  # packs the terms
        self.applied_force = applied_force
        self._iterate_force = iterate_force
        self._iterate_buffer = np.zeros(self.n_dof)
        self._tangent_scratch: np.ndarray | None = None
        self._loads_packed = (np.zeros(0), np.zeros(0, dtype=np.int64))
        self.loads_deflections = np.zeros((0, 0))
        self.compiled_newton: Any = None if iterate_force is not None else _BLADE_NEWTON

    # --- the packed terms --------------------------------------------------------------------
    def _pack(self) -> None:
        """Pack the terms (the element loop's data, then `solver.terms.TERMS`) for this model
        and C_s; the inputs in force (absorber tuning, applied force) are kept."""
        gauss_elastic, gauss_inertia = self._n_gauss
        setup = TermSetup(
            self.model, self.dofs, self._structural_damping, gauss_elastic, gauss_inertia
        )
        self._terms = PackedTerms(SEGMENTS, setup)
        self._floats, self._ints = self._terms.floats, self._terms.ints
        self._step = self._terms.step
        self._applied = self._terms.array("applied", applied.FORCE)
        self._absorber_inputs = (
            self._terms.array("absorber", absorber.INPUTS)
            if self._terms.is_active("absorber")
            else np.zeros(2)
        )
        self._absorber_inputs[:] = self._absorber_tuning
        kept = self._aero_inputs
        if self._terms.is_active("aerodynamics"):
            self._aero_inputs = self._terms.array("aerodynamics", aerodynamics.INPUTS)
            if kept is not None:
                self._aero_inputs[:] = kept
        self._terms.set_active("applied", self._applied_force is not None)

    @property
    def aerodynamic_inputs(self) -> np.ndarray | None:
        """The aerodynamic term's inputs (`solver.terms.aerodynamics.INPUTS`, a writable view:
        air density, speed of sound, advance ratio, shaft angle, inflow states), written
        between steps and kept when the terms are packed again; None without aerodynamics."""
        return self._aero_inputs

    @property
    def terms(self) -> PackedTerms:
        """The packed force terms (read; the inputs are written by the system)."""
        return self._terms

    def term_array(self, name: str, slot: int) -> np.ndarray:
        """The array of ``slot`` of term ``name`` in the packed model (a writable view): e.g.
        a term's inputs, to be written between steps."""
        return self._terms.array(name, slot)

    @property
    def structural_damping(self) -> np.ndarray:
        """C_s (n_dof, n_dof) (N s/m ...); setting it packs the terms again."""
        return self._structural_damping

    @structural_damping.setter
    def structural_damping(self, value: np.ndarray) -> None:
        value = np.ascontiguousarray(value, dtype=np.float64)
        if value.shape != (self.n_dof, self.n_dof):
            raise ValueError(
                f"structural_damping must have shape {(self.n_dof, self.n_dof)}, got {value.shape}"
            )
        self._structural_damping = value
        self._pack()

    @property
    def has_structural_damping(self) -> bool:
        """Whether C_s is nonzero."""
        return self._terms.is_active("structural_damping")

    @property
    def structural_damping_rank(self) -> int:
        """Rank m of the factored C_s in the packed model (0: dense or none)."""
        if not self.has_structural_damping:
            return 0
        return int(self._terms.array("structural_damping", structural_damping.RANK)[0])

    @property
    def applied_force(self) -> AppliedForce | None:
        """``force(t, out)`` of the applied generalized forces, or None."""
        return self._applied_force

    @applied_force.setter
    def applied_force(self, force: AppliedForce | None) -> None:
        self._applied_force = force
        self._terms.set_active("applied", force is not None)

    @property
    def iterate_force(self) -> IterateForce | None:
        """``force(t, q, q_dot, q_ddot, out)`` of the forces that depend on the iterate."""
        return self._iterate_force

    @property
    def absorber_stiffness_n_m(self) -> float:
        """k_a (N/m), changeable between steps (0 without absorber)."""
        return float(self._absorber_inputs[0])

    @absorber_stiffness_n_m.setter
    def absorber_stiffness_n_m(self, value: float) -> None:
        self._absorber_inputs[0] = value
        self._absorber_tuning = (float(value), self._absorber_tuning[1])

    @property
    def absorber_damping_ns_m(self) -> float:
        """c_a (N s/m), changeable between steps (0 without absorber)."""
        return float(self._absorber_inputs[1])

    @absorber_damping_ns_m.setter
    def absorber_damping_ns_m(self, value: float) -> None:
        self._absorber_inputs[1] = value
        self._absorber_tuning = (self._absorber_tuning[0], float(value))

    def _step_inputs(self, t: float) -> None:
        """The step block with the inputs at time t (s), the applied force at t."""
        s = self._step
        s[STEP_TIME] = t
        s[STEP_AZIMUTH] = self._psi0 + self.rotor_speed_rad_s * (t - self._t0)
        s[STEP_PITCH], s[STEP_PITCH_RATE], s[STEP_PITCH_ACCEL] = self.pitch(t)
        s[STEP_OMEGA] = self.rotor_speed_rad_s
        force = self._applied_force
        if force is not None:
            self._applied.fill(0.0)
            force(t, self._applied)

    def compiled_arguments(
        self, t1: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arrays of :attr:`compiled_newton` with the inputs at ``t1`` (s): the packed
        terms with the step inputs, the packed loads and the deflections they fill
        (`solver.newmark`'s protocol of compiled iterations)."""
        self._step_inputs(t1)
        loads_floats, loads_ints = self._loads_packed
        return self._floats, self._ints, loads_floats, loads_ints, self.loads_deflections

    def attach_loads(self, packed: tuple[np.ndarray, np.ndarray]) -> None:
        """Evaluate the loads of a `solver.loads.CompiledLoads` (its ``packed()`` arrays; the
        loads land in its ``values``) at every iterate the compiled Newton iterations accept,
        before committing it, the deflections into :attr:`loads_deflections` (4, n_nodes)
        (a step they accepted has ``NewmarkIntegrator.last_step_compiled``; after a step
        solved by the Python iterations evaluate the loads yourself). Non-finite loads fail
        the step."""
        self._loads_packed = packed
        self.loads_deflections = np.zeros((4, int(packed[1][1])))

    def residual_scale(self, force_n: float) -> np.ndarray:
        """Residual weights ``r_scale`` (n_dof,) for a typical generalized force ``force_n`` (N).

        ``force_n`` (N) on the force DOFs (u, v, w, y_a) and ``force_n`` times the element
        length (N m) on the moment DOFs (slopes, twist, hinge angles): a nodal moment of
        ``F l_e`` deflects an element about as much as a force ``F``, so ``max |r_i| /
        r_scale_i <= tol`` bounds every DOF's residual by the same force ``tol * force_n``.
        """
        if not (math.isfinite(force_n) and force_n > 0.0):
            raise ValueError(f"force_n must be finite and positive, got {force_n}")
        moment = np.array([k not in ("u", "v", "w", "y_a") for k in self.dofs.kinds])
        return np.where(moment, force_n * self.element_length_m, force_n)

    # --- inputs ------------------------------------------------------------------------------
    def azimuth(self, t: float) -> float:
        """Blade azimuth psi (rad) at time t (s): psi_0 + Omega (t - t_0), unwrapped."""
        return self._psi0 + self.rotor_speed_rad_s * (t - self._t0)

    @property
    def azimuth_origin(self) -> tuple[float, float]:
        """``(psi_0, t_0)`` (rad, s) of :meth:`azimuth`."""
        return self._psi0, self._t0

    def set_azimuth_origin(self, psi0_rad: float, t0_s: float) -> None:
        """Set ``psi_0`` (rad) and ``t_0`` (s) of :meth:`azimuth` (restoring a saved state)."""
        self._psi0, self._t0 = float(psi0_rad), float(t0_s)

    def set_rotor_speed(self, omega_rad_s: float, t: float) -> None:
        """Change Omega (rad/s) from time ``t`` (s) on, keeping the azimuth continuous."""
        if not (math.isfinite(omega_rad_s) and omega_rad_s >= 0.0):
            raise ValueError(f"rotor speed must be finite and >= 0 rad/s, got {omega_rad_s}")
        self._psi0 = self.azimuth(t)
        self._t0 = t
        self.rotor_speed_rad_s = float(omega_rad_s)

    def pitch(self, t: float) -> tuple[float, float, float]:
        """Swashplate pitch theta_p and its first two time derivatives (rad, rad/s, rad/s^2)."""
        c, om = self.controls, self.rotor_speed_rad_s
        a, b = c.lateral_cyclic_rad, c.longitudinal_cyclic_rad
        if a == 0.0 and b == 0.0:  # collective only: no azimuth dependence (saves the trig)
            return c.collective_rad, 0.0, 0.0
        psi = self.azimuth(t)
        cs, sn = math.cos(psi), math.sin(psi)
        theta = c.collective_rad + a * cs + b * sn
        theta_d = om * (-a * sn + b * cs)
        theta_dd = -om * om * (a * cs + b * sn)
        return theta, theta_d, theta_dd

    # --- the System protocol -----------------------------------------------------------------
    def evaluate(
        self,
        t: float,
        q: np.ndarray,
        q_dot: np.ndarray,
        q_ddot: np.ndarray,
        r_out: np.ndarray,
        M_out: np.ndarray | None,
        C_out: np.ndarray | None,
        K_out: np.ndarray | None,
    ) -> None:
        """Residual r (N, N m) and, when the outputs are given, the tangents M, C, K.

        Without any tangent output only r is computed (residual-only kernels, much cheaper);
        if some but not all are given, the missing ones go to internal scratch.
        """
        self._step_inputs(t)
        if M_out is None and C_out is None and K_out is None:
            _terms_residual(self._floats, self._ints, q, q_dot, q_ddot, r_out)
        else:
            if M_out is None or C_out is None or K_out is None:
                if self._tangent_scratch is None:
                    self._tangent_scratch = np.zeros((3, self.n_dof, self.n_dof))
                M_out = self._tangent_scratch[0] if M_out is None else M_out
                C_out = self._tangent_scratch[1] if C_out is None else C_out
                K_out = self._tangent_scratch[2] if K_out is None else K_out
            _terms_residual_tangent(
                self._floats, self._ints, q, q_dot, q_ddot, r_out, M_out, C_out, K_out
            )
        if self._iterate_force is not None:
            buffer = self._iterate_buffer
            buffer.fill(0.0)
            self._iterate_force(t, q, q_dot, q_ddot, buffer)
            r_out -= buffer

    # --- outputs -----------------------------------------------------------------------------
    def elastic_quadrature(
        self, element: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The elastic Gauss points of ``element`` (read-only views): shape matrices (g, 10,
        15), weights times length (g,) (m), section properties (g, 5) (`PROPS_COLUMNS`: N,
        N m^2) and cos, sin of the pretwist (g, 2)."""
        views = (
            self._terms.array("elastic", elastic.SHAPE),
            self._terms.array("elastic", elastic.WEIGHT_LENGTH),
            self._terms.array("elastic", elastic.PROPS)[element],
            self._terms.array("elastic", elastic.TWIST_TRIG)[element],
        )
        out = []
        for a in views:
            v = a.view()
            v.flags.writeable = False
            out.append(v)
        return out[0], out[1], out[2], out[3]

    def element_elastic_force(self, q: np.ndarray, element: int) -> np.ndarray:
        """Elastic generalized force f_E (15,) of one element at state q (N, N m)."""
        q_e = np.zeros(N_DOF)
        idx = self.dofs.element_dofs[element]
        q_e[idx >= 0] = q[idx[idx >= 0]]
        fe = np.zeros(N_DOF)
        Ke = np.zeros((N_DOF, N_DOF))
        _element_elastic(
            q_e,
            self.element_length_m,
            np.ascontiguousarray(self._terms.array("elastic", elastic.GAUSS_XI)),
            np.ascontiguousarray(self._terms.array("elastic", elastic.GAUSS_W)),
            np.ascontiguousarray(self._terms.array("elastic", elastic.PROPS)[element]),
            np.ascontiguousarray(self._terms.array("elastic", elastic.TWIST)[element]),
            fe,
            Ke,
            element_work(),
        )
        return fe
