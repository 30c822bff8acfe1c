"""Pitt-Peters inflow coupled to the one simulated blade, and its tip-path plane (paper
Sec. II-C, II-F).

**N blades from one.** For a periodic response, blade k of N, at azimuth ``psi + 2 pi k / N``
now, carries what the simulated blade carried when it was there, ``(N - k) / N`` of a
revolution ago. So the rotor's forcing of the inflow (`solver.aero.inflow`: ``C_T``,
``C_1s``, ``C_1c``) is the sum of N samples of the blade's own air loads, the current one
and those lagged by whole ``1 / N`` revolutions, each at its azimuth ``psi_k``::

    C_T = sum_k T_k / (rho pi R^2 (Omega R)^2),  C_1s = sum_k M_k sin psi_k / (...),
    C_1c = sum_k M_k cos psi_k / (...),

with ``T`` the blade's thrust and ``M = int (r / R) dT`` its first moment (the slot DISK of
`solver.terms.aerodynamics`). The samples are kept per azimuth step over one revolution (a
ring buffer); a lag not yet flown (the first revolution) takes the current blade's loads
(an axisymmetric start). In a transient the lagged samples stand for the other blades with
the delay of their azimuth spacing; once periodic, the sum is exact.

**Coupling, staggered per step.** The step ``t_n -> t_{n+1}`` flies on the inflow states
``x_n``; after it, the forcing ``F_{n+1}`` of the accepted state advances them over the
azimuth step ``dpsi`` by the trapezoidal rule with ``L^-1`` taken at ``x_n``::

    (M / dpsi + L^-1 / 2) x_{n+1} = (M / dpsi - L^-1 / 2) x_n + (F_n + F_{n+1}) / 2,

which keeps the steady state ``L^-1 x = F`` exactly. ``L^-1 = diag(V_T, V, V) Ltilde^-1``
of `solver.aero.inflow` is finite without flow through the disk (it is then zero), so the
inflow starts from rest. The free stream enters in tip-path-plane axes (``mu`` the in-plane
part, ``lambda_free`` the part along the normal).

**Uniform inflow** (``[aerodynamics] inflow = "uniform"``, `solver.params.BladeModel`): no
harmonics, and the mean the momentum value of the disk (Glauert; hover momentum theory at
``mu = 0``) for the rotor's thrust over the last revolution flown, ``C_T = N sum T / (n rho pi
R^2 (Omega R)^2)`` over the ring buffer's ``n`` samples (constant once periodic)::

    lambda_0 = C_T / (2 sqrt(mu^2 + (lambda_0 + lambda_free)^2)),

solved after every step by Newton from the last value, safeguarded by a bracket
(`momentum_inflow`); the step after flies on it, as on the Pitt-Peters states.

**Tip-path plane of the hingeless blade.** The tip's flap angle is its height over the hub
plane in radii, ``beta(psi) = z_tip / R``, ``z_tip`` the up component, in the rotating hub
frame, of the pitch-axis point of the tip section (Eq. 5 with the tip node's u, v, w and the
hinge angles: `tip_height`). Over each revolution of ``n`` steps (the steps' end points)::

    beta_0 = sum beta / n,  beta_1c = 2 sum beta cos psi / n,  beta_1s = 2 sum beta sin psi / n,

and the rotor's thrust coefficient ``C_T = N mean(T / (rho pi R^2 (Omega R)^2))``. These are
what trim measures (Sec. II-F); the plane also orients the induced inflow of the next
revolution (``T_tps`` of Eq. 11, `solver.terms.aerodynamics`).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from solver._jit import JIT
from solver.aero.inflow import APPARENT_MASS
from solver.terms import aerodynamics as aero
from solver.terms._packing import STEP_AZIMUTH, STEP_OMEGA, STEP_PITCH

FloatArray = NDArray[np.float64]

# entries of the state array (a snapshot copies it whole)
X = 0  # 0-2: lambda_0, lambda_1s, lambda_1c (-)
F_PREVIOUS = 3  # 3-5: C_T, C_1s, C_1c of the last step (-)
F_VALID = 6  # 1.0 once F_PREVIOUS holds a step's forcing
TPP = 7  # 7-8: beta_1c, beta_1s in force (rad)
SUM_COUNT, SUM_BETA, SUM_BETA_COS, SUM_BETA_SIN, SUM_THRUST = 9, 10, 11, 12, 13
LAST_THRUST, LAST_BETA_0, LAST_BETA_1C, LAST_BETA_1S = 14, 15, 16, 17  # C_T (-), rad
REVOLUTIONS = 18  # revolutions completed since the start (or the last restart)
SAMPLES = 19  # samples in the ring buffer since the start (capped at n_bins)
HEADER = 20
# then T (N) per azimuth bin, then M (N) per azimuth bin

# entries of the parameter array
P_N_BLADES, P_N_BINS, P_DPSI, P_RADIUS, P_X_TIP = 0, 1, 2, 3, 4
P_D_FL, P_D_LP, P_PRECONE = 5, 6, 7
P_HINGE = 8  # 8-10: global index of beta, zeta, theta_h (-1 locked), as floats
P_INFLOW = 11  # the inflow model: `PITT_PETERS` or `UNIFORM`
N_PARAMS = 12
PITT_PETERS, UNIFORM = 0.0, 1.0
INFLOW_MODEL_CODES = {"pitt-peters": PITT_PETERS, "uniform": UNIFORM}
"""`solver.params.BladeModel.inflow_model` as the parameter `P_INFLOW`."""


@numba.njit(**JIT)
def tip_height(beta, zeta, theta, x_tip, u, v, w, d_fl, d_lp):  # pragma: no cover - numba
    """Up component (m) of the tip's pitch-axis point in the rotating hub frame (Eq. 5:
    ``d_fl A_fl e1 + d_lp A_lp e1 + A_beam (x + u, v, w)``, z row), for the total flap angle
    ``beta`` (hinge plus precone), lag ``zeta``, pitch ``theta`` (hinge plus control) (rad)."""
    sb, cb = math.sin(beta), math.cos(beta)
    sz, cz = math.sin(zeta), math.cos(zeta)
    st, ct = math.sin(theta), math.cos(theta)
    return (
        d_fl * sb
        + d_lp * sb * cz
        + sb * cz * (x_tip + u)
        + (sb * sz * ct + cb * st) * v
        + (cb * ct - sb * sz * st) * w
    )


@numba.njit(**JIT)
def inverse_gain(x, mu, lambda_free, Linv):  # pragma: no cover - numba
    """``L^-1`` (3, 3) of `solver.aero.inflow` at the states x (3,), in-plane advance ratio
    ``mu`` and free-stream inflow ``lambda_free`` (-); zero without flow through the disk."""
    lambda_0 = x[0]
    inflow = lambda_0 + lambda_free
    v_total = math.hypot(mu, inflow)
    for i in range(3):
        for j in range(3):
            Linv[i, j] = 0.0
    if v_total <= 1e-12:
        return
    v_mass = (mu * mu + inflow * (inflow + lambda_0)) / v_total
    chi = math.atan2(mu, abs(inflow))  # `solver.aero.inflow.wake_skew_angle`: finite upward
    t = 15.0 * math.pi / 64.0 * math.tan(0.5 * chi)
    c = math.cos(chi)
    b, d = 4.0 / (1.0 + c), 4.0 * c / (1.0 + c)
    det = 0.5 * d + t * t  # of Ltilde's (0, 2) block [[1/2, -t], [t, d]]
    Linv[0, 0], Linv[0, 2] = v_total * d / det, v_total * t / det
    Linv[1, 1] = v_mass / b
    Linv[2, 0], Linv[2, 2] = -v_mass * t / det, v_mass * 0.5 / det


@numba.njit(**JIT)
def momentum_inflow(c_t, mu, lambda_free, start):  # pragma: no cover - numba
    """The mean induced inflow ``lambda_0`` (-) of momentum theory, the root of
    ``g = lambda_0 - C_T / (2 sqrt(mu^2 + (lambda_0 + lambda_free)^2))`` (module docstring),
    by Newton from ``start`` inside the bracket ``[0, sqrt(|C_T| / 2) + |lambda_free|]``
    (g < 0 at 0, >= 0 at its end; a bisection where Newton leaves it), to round-off. A
    negative ``C_T`` gives the mirror image, ``-lambda_0(-C_T, -lambda_free)``."""
    if c_t == 0.0:
        return 0.0
    sign = 1.0 if c_t > 0.0 else -1.0
    ct, lf = abs(c_t), sign * lambda_free
    lo, hi = 0.0, math.sqrt(0.5 * ct) + abs(lf)
    x = min(max(sign * start, lo), hi)
    if x <= lo:
        x = 0.5 * (lo + hi)
    for _ in range(200):
        lam = x + lf
        v = math.sqrt(mu * mu + lam * lam)
        if v <= 0.0:
            g, slope = -math.inf, math.inf
        else:
            g = x - 0.5 * ct / v
            slope = 1.0 + 0.5 * ct * lam / (v * v * v)
        if g == 0.0:
            break
        if g < 0.0:
            lo = x
        else:
            hi = x
        step = g / slope if slope > 0.0 and math.isfinite(g) else math.inf
        nxt = x - step
        if not lo < nxt < hi:  # outside the bracket: bisect
            nxt = 0.5 * (lo + hi)
        if abs(nxt - x) <= 4e-16 * abs(nxt) or hi - lo <= 4e-16 * hi:
            x = nxt
            break
        x = nxt
    return sign * x


@numba.njit(**JIT)
def _solve3(A, b, out):  # pragma: no cover - numba
    """out = A^-1 b for a (3, 3) A (Cramer's rule)."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    x0 = (
        b[0] * c00
        + b[1] * (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2])
        + b[2] * (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1])
    )
    x1 = (
        b[0] * c01
        + b[1] * (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0])
        + b[2] * (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2])
    )
    x2 = (
        b[0] * c02
        + b[1] * (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1])
        + b[2] * (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0])
    )
    out[0], out[1], out[2] = x0 / det, x1 / det, x2 / det


@numba.njit(**JIT)
def free_stream_in_plane(mu, shaft_angle, beta_1c, beta_1s):  # pragma: no cover - numba
    """(mu_tpp, lambda_free_tpp) (-): the free stream ``(-mu, 0, -mu tan alpha_s)`` (shaft
    frame) in the axes of the tip-path plane ``T_tps(beta_1c, beta_1s)``: its in-plane
    magnitude and its component along the downward normal."""
    fx, fz = -mu, -mu * math.tan(shaft_angle)
    s1c, c1c = math.sin(beta_1c), math.cos(beta_1c)
    s1s, c1s = math.sin(beta_1s), math.cos(beta_1s)
    vx = c1c * fx + s1c * c1s * fz
    vy = -s1s * fz
    vz = -s1c * fx + c1c * c1s * fz
    return math.hypot(vx, vy), vz


def work_array() -> FloatArray:
    """The work array of `advance` (10, 3): the apparent mass M (rows 0-2), then room for
    L^-1 (3-5), the trapezoidal matrix (6-8) and its right-hand side (9)."""
    work = np.zeros((10, 3))
    work[0:3] = APPARENT_MASS
    return work


@numba.njit(**JIT)
def write_plane_normal(inputs, beta_1c, beta_1s):  # pragma: no cover - numba
    """The tip-path plane's downward normal ``T_tps^T e_3`` (its third row) into the
    aerodynamic ``inputs`` (`solver.terms.aerodynamics.INPUT_TPP_NORMAL`)."""
    normal = aero.INPUT_TPP_NORMAL
    inputs[normal] = -math.sin(beta_1c)
    inputs[normal + 1] = math.cos(beta_1c) * math.sin(beta_1s)
    inputs[normal + 2] = math.cos(beta_1c) * math.cos(beta_1s)


@numba.njit(**JIT)
def advance(state, params, inputs, disk, step, q, deflections, work):  # pragma: no cover - numba
    """After an accepted step: store the blade's loads (``disk``), advance the inflow states
    (module docstring) into ``state`` and the aerodynamic ``inputs``, add the tip's flap
    angle to the revolution's sums. Returns True when the step completes a revolution (then
    the revolution's C_T and tip-path plane are in ``state`` and the plane in ``inputs``).
    ``step`` is the packed step block at the step's end, ``deflections`` (4, n_nodes) the
    nodal deflections of the accepted state, ``work`` the array of `work_array` (nothing is
    allocated here: it runs after every step)."""
    n_blades, n_bins = int(params[P_N_BLADES]), int(params[P_N_BINS])
    dpsi, radius = params[P_DPSI], params[P_RADIUS]
    psi, omega = step[STEP_AZIMUTH], step[STEP_OMEGA]
    rho = inputs[aero.INPUT_DENSITY]
    norm = rho * math.pi * radius * radius * (omega * radius) ** 2
    thrusts = state[HEADER : HEADER + n_bins]
    moments = state[HEADER + n_bins : HEADER + 2 * n_bins]
    two_pi = 2.0 * math.pi
    k_now = round((psi % two_pi) / dpsi) % n_bins
    thrusts[k_now], moments[k_now] = disk[0], disk[1]
    samples = min(int(state[SAMPLES]) + 1, n_bins)
    state[SAMPLES] = samples
    # the rotor forcing: blade k ahead by 2 pi k / N was here (N - k) / N rev ago
    f0 = f1 = f2 = 0.0
    for k in range(n_blades):
        psi_k = psi + two_pi * k / n_blades
        lag = round((n_blades - k) * n_bins / n_blades) % n_bins
        if k == 0 or lag >= samples:
            t_k, m_k = disk[0], disk[1]
        else:
            j = (k_now - lag) % n_bins
            t_k, m_k = thrusts[j], moments[j]
        f0 += t_k
        f1 += m_k * math.sin(psi_k)
        f2 += m_k * math.cos(psi_k)
    f0, f1, f2 = f0 / norm, f1 / norm, f2 / norm
    if state[F_VALID] == 0.0:
        state[F_PREVIOUS], state[F_PREVIOUS + 1], state[F_PREVIOUS + 2] = f0, f1, f2
        state[F_VALID] = 1.0
    mu_tpp, lambda_free = free_stream_in_plane(
        inputs[aero.INPUT_ADVANCE_RATIO], inputs[aero.INPUT_SHAFT_ANGLE], state[TPP], state[TPP + 1]
    )
    x = state[X : X + 3]
    if params[P_INFLOW] == UNIFORM:  # momentum theory on the last revolution's C_T
        total = 0.0
        for i in range(samples):
            total += thrusts[(k_now - i) % n_bins]
        c_t = n_blades * total / (samples * norm)
        x[0] = momentum_inflow(c_t, mu_tpp, lambda_free, x[0])
        x[1], x[2] = 0.0, 0.0
    else:  # Pitt-Peters, trapezoidal with L^-1 at x_n
        mass, Linv, A, rhs = work[0:3], work[3:6], work[6:9], work[9]
        inverse_gain(x, mu_tpp, lambda_free, Linv)
        forcing = (f0, f1, f2)
        for i in range(3):
            s = 0.5 * (state[F_PREVIOUS + i] + forcing[i])
            for j in range(3):
                A[i, j] = mass[i, j] / dpsi + 0.5 * Linv[i, j]
                s += (mass[i, j] / dpsi - 0.5 * Linv[i, j]) * x[j]
            rhs[i] = s
        _solve3(A, rhs, x)
    state[F_PREVIOUS], state[F_PREVIOUS + 1], state[F_PREVIOUS + 2] = f0, f1, f2
    inputs[aero.INPUT_LAMBDA_0] = x[0]
    inputs[aero.INPUT_LAMBDA_1S] = x[1]
    inputs[aero.INPUT_LAMBDA_1C] = x[2]
    # the tip's flap angle
    i_beta, i_zeta, i_theta = (
        int(params[P_HINGE]),
        int(params[P_HINGE + 1]),
        int(params[P_HINGE + 2]),
    )
    beta_h = q[i_beta] if i_beta >= 0 else 0.0
    zeta_h = q[i_zeta] if i_zeta >= 0 else 0.0
    theta_h = q[i_theta] if i_theta >= 0 else 0.0
    n_nodes = deflections.shape[1]
    z_tip = tip_height(
        beta_h + params[P_PRECONE], zeta_h, theta_h + step[STEP_PITCH], params[P_X_TIP],
        deflections[0, n_nodes - 1], deflections[1, n_nodes - 1], deflections[2, n_nodes - 1],
        params[P_D_FL], params[P_D_LP],
    )  # fmt: skip
    beta = z_tip / radius
    state[SUM_COUNT] += 1.0
    state[SUM_BETA] += beta
    state[SUM_BETA_COS] += beta * math.cos(psi)
    state[SUM_BETA_SIN] += beta * math.sin(psi)
    state[SUM_THRUST] += n_blades * disk[0] / norm
    if state[SUM_COUNT] < n_bins:
        return False
    n = state[SUM_COUNT]
    state[LAST_THRUST] = state[SUM_THRUST] / n
    state[LAST_BETA_0] = state[SUM_BETA] / n
    state[LAST_BETA_1C] = 2.0 * state[SUM_BETA_COS] / n
    state[LAST_BETA_1S] = 2.0 * state[SUM_BETA_SIN] / n
    state[REVOLUTIONS] += 1.0
    for i in range(SUM_COUNT, SUM_THRUST + 1):
        state[i] = 0.0
    b1c, b1s = state[LAST_BETA_1C], state[LAST_BETA_1S]
    state[TPP], state[TPP + 1] = b1c, b1s
    write_plane_normal(inputs, b1c, b1s)
    return True


class InflowCoupling:
    """The inflow states (Pitt-Peters, or uniform: the model's ``inflow_model``) and the
    tip-path plane of a rotor stepped in azimuth (module
    docstring); `solver.simulation.RotorSimulation` owns one when the model has air loads.

    Parameters
    ----------
    system : BladeSystem
        With the aerodynamic term packed (``[aerodynamics] enabled``).
    steps_per_revolution : int
        Azimuth steps in one revolution (the ring buffer's bins).
    """

    def __init__(self, system, steps_per_revolution: int) -> None:
        if system.aerodynamic_inputs is None:
            raise ValueError(f"{system.model.name}: the inflow needs the air loads on")
        self._system = system
        model = system.model
        n = int(steps_per_revolution)
        if n < 4 * model.rotor.n_blades:
            raise ValueError(f"{n} steps per revolution are too few for the inflow")
        hinges = model.hinges
        self._bind()
        self.params = np.zeros(N_PARAMS)
        p = self.params
        p[P_N_BLADES], p[P_N_BINS], p[P_DPSI] = model.rotor.n_blades, n, 2.0 * math.pi / n
        p[P_RADIUS], p[P_X_TIP] = model.rotor.radius_m, model.length_m
        p[P_D_FL], p[P_D_LP], p[P_PRECONE] = hinges.d_fl_m, hinges.d_lp_m, hinges.precone_rad
        p[P_HINGE : P_HINGE + 3] = system.dofs.hinge_index
        p[P_INFLOW] = INFLOW_MODEL_CODES[model.inflow_model]
        self.state = np.zeros(HEADER + 2 * n)
        self._work = work_array()

    def _bind(self) -> None:
        """Views of the packed terms' arrays (again after a repack)."""
        system = self._system
        self._terms = system.terms
        inputs = system.aerodynamic_inputs
        assert inputs is not None
        self._inputs = inputs
        self._disk = system.term_array("aerodynamics", aero.DISK)
        self._step = system.terms.step

    def advance(self, q: FloatArray, deflections: FloatArray) -> bool:
        """After an accepted step (`advance`); True when it completed a revolution."""
        if self._system.terms is not self._terms:
            self._bind()
        s = self
        done = advance(s.state, s.params, s._inputs, s._disk, s._step, q, deflections, s._work)
        return bool(done)

    @property
    def inflow_states(self) -> FloatArray:
        """``(lambda_0, lambda_1s, lambda_1c)`` (-), a copy."""
        return self.state[X : X + 3].copy()

    def set_inflow_states(self, x) -> None:
        """Start from the states ``x`` (3,) (-), e.g. a steady inflow."""
        v = np.asarray(x, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(v)):
            raise ValueError(f"inflow states must be finite, got {v}")
        self.state[X : X + 3] = v
        self.write_inputs()

    @property
    def forcing(self) -> FloatArray:
        """``(C_T, C_1s, C_1c)`` (-) of the last step; NaN before the first."""
        if self.state[F_VALID] == 0.0:
            return np.full(3, math.nan)
        return self.state[F_PREVIOUS : F_PREVIOUS + 3].copy()

    def outputs(self) -> tuple[float, tuple[float, float, float]]:
        """``(C_T, (lambda_0, lambda_1s, lambda_1c))`` (-) after the last step (C_T NaN
        before the first)."""
        s = self.state
        c_t = float(s[F_PREVIOUS]) if s[F_VALID] != 0.0 else math.nan
        return c_t, (float(s[X]), float(s[X + 1]), float(s[X + 2]))

    @property
    def revolutions(self) -> int:
        """Revolutions completed since the start or :meth:`restart_revolution`."""
        return int(self.state[REVOLUTIONS])

    def last_revolution(self) -> tuple[float, float, float, float]:
        """``(C_T, beta_0, beta_1c, beta_1s)`` (-, rad) of the last completed revolution."""
        s = self.state
        return (
            float(s[LAST_THRUST]),
            float(s[LAST_BETA_0]),
            float(s[LAST_BETA_1C]),
            float(s[LAST_BETA_1S]),
        )

    def restart_revolution(self) -> None:
        """Start a revolution's sums at the next step (e.g. when the controls change)."""
        self.state[SUM_COUNT : SUM_THRUST + 1] = 0.0

    def write_inputs(self) -> None:
        """Put the states and the tip-path plane in force into the aerodynamic inputs."""
        if self._system.terms is not self._terms:
            self._bind()
        s, inputs = self.state, self._inputs
        inputs[aero.INPUT_LAMBDA_0 : aero.INPUT_LAMBDA_1C + 1] = s[X : X + 3]
        write_plane_normal(inputs, float(s[TPP]), float(s[TPP + 1]))
