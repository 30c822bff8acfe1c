"""Modes of the blade linearized about its equilibrium at a given rotor speed (Tables 2 and 4).

The static equilibrium ``r(q_0, 0, 0) = 0`` (centrifugal stretching, and the steady flap and
lag under it) is found by Newton's method on the tangent K; the modes are the eigenvalues of
the linearized equations ``M dq'' + C dq' + K dq = 0`` about it, with C holding the Coriolis
(gyroscopic) coupling and any damping: the quadratic eigenproblem
``Q(lambda) x = (lambda^2 M + lambda C + K) x = 0``, in first-order form ``A z = lambda B z``
with ``A = [[0, I], [-K, -C]]``, ``B = [[I, 0], [0, M]]``, ``z = [x; lambda x]``.

Eigensolver
-----------
Only the lowest ``n_modes`` are wanted, so the default (``method="krylov"``) is shift-invert
Arnoldi about 0: ``op = A^-1 B``, ``op [u; v] = [-K^-1 (C u + M v); u]`` (one LU of K), whose
largest eigenvalues ``1 / lambda`` are the smallest ``|lambda|``. The Krylov basis grows without
restarts (full reorthogonalization) until the Ritz pairs of the wanted modes and of the next
one have residuals below ``4 eps |1 / lambda|``; only modes strictly below the last converged
``|lambda|`` are used, so no mode below is skipped. The velocity half is scaled by an estimate
of the lowest frequency (a balanced basis; same eigenvalues). ``method="dense"`` solves the
whole pencil with QZ (`scipy.linalg.eig`), the former path; it is also used for all modes
(``n_modes=None`` or nearly all), for a singular K (a free hinge at rest: a zero eigenvalue) and
when the Krylov space closes (becomes invariant) early, which is what a repeated eigenvalue does
(one Krylov vector sees one copy of it only: e.g. identical flap and lag sections at rest).
Shift-invert is also the more accurate of the two for the low modes: against Newton-refined
eigenpairs (residuals in long double, ``tests/reference/dense_modes.py``) the Arnoldi
frequencies are within 5e-12 (relative) and damping ratios 5e-14 on the presets, QZ on the
unscaled pencil (K ~ 1e10 N/m next to M ~ 1 kg) within 2e-7 and 1e-8 (the digits depend on the
BLAS kernels; each error stays within its bound, below).

Stability
---------
A mode is unstable (``Mode.stable`` False) when its growth rate ``Re(lambda)`` exceeds the
accuracy of the computed eigenvalue, ``Mode.growth_rate_tolerance_1_s``: ten times the
first-order error bound of an approximate eigenpair (Wilkinson's, as in Tisseur 2000 for the
quadratic problem: backward error times condition number),

    |lambda - lambda_exact| <= (|y^T r| + |y|^T e) / |y^T Q'(lambda) x|,

with ``r = Q(lambda) x`` the residual of the computed pair (which is exact for
``Q - r x^H / ||x||^2``), ``e = (3n + 2) u (|K| |x| + |lambda| |C| |x| + |lambda|^2 |M| |x|)``
the componentwise bound on the rounding errors of computing r (u the unit round-off: what the
residual cannot resolve), ``Q' = 2 lambda M + C`` and ``y`` the left eigenvector,
``y^T Q(lambda) = 0``. The bound holds whatever solver produced the pair, so each method gets
its own: on the presets (10 modes, 10 and 20 elements, 0 to 436 rpm) 3e-9 to 1e-5 1/s for
shift-invert Arnoldi and 5e-9 to 6e-5 1/s for QZ, whose actual errors the bound follows
(tests/solver/test_modes_reference.py). For M, K symmetric and C = G + D (G skew: Coriolis, D
damping) ``y = conj(x)`` exactly when D = 0 and approximately otherwise; ``conj(x)`` is used
when its own residual ``||Q(lambda)^T conj(x)||`` is within ten times that of x (an equally
accurate left vector), else, for a mode with ``Re(lambda) > 0``, y is solved for (one LU of
``Q(lambda)^T``; a mode of negative growth rate is stable whatever its tolerance, which then
uses conj(x)). Within its tolerance a growth rate is round-off: the mode is reported with
``damping_ratio`` 0 (``growth_rate_1_s`` 0). Physical instabilities are far above: a diverging
absorber grows at +12.5 1/s, and 1e-3 1/s of negative damping is flagged.

Each mode is labelled by the motion group that holds most of its kinetic energy
``Re(conj(x_i) (M x)_i)`` (`solver.dofs.label_modes`): F flap (w, w', beta), L lag (v, v', zeta),
T torsion (phi, theta), U axial (u), A absorber (y_a); counted in frequency order within the
group (1F, 2F, 1L, ...; the absorber mode is plain ``A``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
import scipy.linalg
from scipy.linalg.lapack import dgeev, dgesv, dgetrf, dgetrs

from solver import damping
from solver._jit import JIT
from solver.damping import bare_blade, near_singular, normal_modes
from solver.dofs import DofMap, build_dof_map, energy_fractions, label_modes
from solver.newmark import System
from solver.params import BladeModel
from solver.system import BladeSystem

__all__ = [
    "EigenMethod",
    "EquilibriumError",
    "Mode",
    "bare_blade_modes",
    "compute_modes",
    "label_modes",
    "linearized_about_equilibrium",
    "linearized_matrices",
    "modes_of",
    "static_equilibrium",
    "structural_damping_matrix",
    "undamped",
]

EigenMethod = Literal["krylov", "dense"]
_EPS = float(np.finfo(float).eps)
_UNIT_ROUNDOFF = _EPS / 2.0
_TOLERANCE_SAFETY = 10.0
"""Growth-rate tolerance = this times the first-order error bound of the eigenvalue."""


@dataclass(frozen=True)
class Mode:
    """One mode of the linearized blade.

    Attributes
    ----------
    label : str
        Dominant motion, e.g. ``1F``, ``2L``, ``1T``, ``A``.
    frequency_hz : float
        Natural frequency |lambda| / (2 pi) (Hz).
    per_rev : float or None
        frequency / rotor speed (-); None at 0 rpm.
    damping_ratio : float
        -Re(lambda) / |lambda| (-); 0 when |Re(lambda)| is within the tolerance below.
    energy_fractions : dict
        Kinetic-energy fraction of each motion group (-), summing to 1.
    shape : ndarray (n_dof,)
        Displacement part of the eigenvector, scaled to unit largest entry.
    growth_rate_tolerance_1_s : float
        Accuracy of lambda (1/s): ten times the first-order error bound of the computed
        eigenvalue (module docstring), so it bounds the errors of Re(lambda) and of
        2 pi frequency_hz alike; a growth rate at or below it is round-off.
    """

    label: str
    frequency_hz: float
    per_rev: float | None
    damping_ratio: float
    energy_fractions: dict[str, float]
    shape: np.ndarray
    growth_rate_tolerance_1_s: float = 0.0

    @property
    def growth_rate_1_s(self) -> float:
        """Re(lambda) = -zeta |lambda| (1/s): positive for a mode that grows (unstable)."""
        return -self.damping_ratio * 2.0 * math.pi * self.frequency_hz

    @property
    def stable(self) -> bool:
        """No growth beyond round-off: ``growth_rate_1_s <= growth_rate_tolerance_1_s``."""
        return self.growth_rate_1_s <= self.growth_rate_tolerance_1_s


class EquilibriumError(RuntimeError):
    """The static equilibrium could not be found."""


# -------------------------------------------------------------------------------- equilibrium
def linearized_about_equilibrium(
    system: System, t: float = 0.0, *, tol: float = 1e-9, max_iter: int = 50
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(q0, M, C, K)``: the static equilibrium (:func:`static_equilibrium`) and the tangents
    there, from the evaluation that accepted it (one tangent evaluation per Newton iterate).

    Newton's method as it is first; when that fails, again with each step halved until the
    residual's 2-norm falls (up to `BACKTRACKS` halvings): a soft absorber pressed onto its
    end stop (`solver.terms.end_stops`) has a negative stiffness in the cavity, and the full
    step from rest lands deep in the stop."""
    try:
        return _newton_equilibrium(system, t, tol, max_iter, backtrack=False)
    except EquilibriumError:
        return _newton_equilibrium(system, t, tol, max_iter, backtrack=True)


BACKTRACKS = 40
"""Halvings of a Newton step at most in the backtracking retry of the static equilibrium."""


def _newton_equilibrium(
    system: System, t: float, tol: float, max_iter: int, backtrack: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    n = system.n_dof
    q = np.zeros(n)
    zero = np.zeros(n)
    r = np.zeros(n)
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    scale = math.nan
    norm = math.nan
    for k in range(max_iter):
        system.evaluate(t, q, zero, zero, r, M, C, K)
        norm = float(np.max(np.abs(r)))
        if k == 0:
            scale = max(norm, 1.0)
        if norm <= tol * scale:
            return q, M, C, K
        _, _, step, info = dgesv(K, r)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular tangent at Newton iterate {k}")
        if backtrack:
            size = float(np.linalg.norm(r))
            for _ in range(BACKTRACKS):
                system.evaluate(t, q - step, zero, zero, r, None, None, None)
                if float(np.linalg.norm(r)) < size:
                    break
                step *= 0.5
        q -= step
    raise EquilibriumError(
        f"static equilibrium not found in {max_iter} Newton iterations "
        f"(residual {norm:.3e}, tolerance {tol * scale:.3e})"
    )


def static_equilibrium(
    system: System, t: float = 0.0, *, tol: float = 1e-9, max_iter: int = 50
) -> np.ndarray:
    """Solve ``r(q, 0, 0, t) = 0`` by Newton's method; returns q (n_dof,).

    ``tol`` is relative to the largest generalized force at the first iterate (or 1 N).
    """
    return linearized_about_equilibrium(system, t, tol=tol, max_iter=max_iter)[0]


def linearized_matrices(
    system: System, q0: np.ndarray, t: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, C, K (n, n) of the system about the state (q0, 0, 0) at time t."""
    n = system.n_dof
    zero = np.zeros(n)
    r = np.zeros(n)
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    system.evaluate(t, q0, zero, zero, r, M, C, K)
    return M, C, K


# ------------------------------------------------------------------------------ eigensolvers
def _dense_eigenpairs(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every eigenpair of the pencil by QZ: lambda (2n,), x (n, 2n) (the displacement halves)."""
    n = M.shape[0]
    eye = np.eye(n)
    A = np.block([[np.zeros((n, n)), eye], [-K, -C]])
    B = np.block([[eye, np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam, vec = scipy.linalg.eig(A, B)
    return lam, vec[:n]


@numba.njit(**JIT)
def _orthogonalize(V, H, j):  # pragma: no cover - numba
    """Gram-Schmidt of row ``j + 1`` of V against rows 0..j, twice (classical, reorthogonalized);
    its coefficients into column j of H (with the norm left below them). Returns that norm
    and the norm of the coefficients; the row is normalized unless the norm is 0."""
    basis = V[: j + 1]
    w = V[j + 1]
    h = basis @ w
    w -= h @ basis
    h2 = basis @ w
    w -= h2 @ basis
    h += h2
    beta = math.sqrt(w @ w)
    H[: j + 1, j] = h
    H[j + 1, j] = beta
    if beta > 0.0:
        w /= beta
    return beta, math.sqrt(h @ h)


def _arnoldi(
    apply: Callable[[np.ndarray, np.ndarray], None],
    size: int,
    enough: Callable[[np.ndarray], bool],
    first: int,
) -> tuple[np.ndarray, np.ndarray, bool] | None:
    """Largest-|theta| eigenpairs of the operator ``apply(z, out)`` (size x size) by Arnoldi.

    The basis grows from ``first`` vectors (full reorthogonalization, no restarts) until the
    converged prefix of the Ritz values (residual ``<= 4 eps |theta|``, by decreasing
    |theta|) satisfies ``enough``. Returns ``(theta, Y, complete)`` with the converged Ritz
    values, their vectors (size, m) and whether they are the whole spectrum; None when the
    Krylov space becomes invariant before (a repeated eigenvalue).
    """
    capacity = min(size, first)
    V = np.empty((capacity + 1, size))
    H = np.zeros((capacity + 1, capacity))
    v = np.random.default_rng(0).standard_normal(size)
    V[0] = v / np.linalg.norm(v)
    scale, p, j = 0.0, capacity, 0
    while True:
        if p > capacity:  # grow the arrays (first-touch page faults made them costly up front)
            capacity = p
            V = np.concatenate([V, np.empty((capacity + 1 - V.shape[0], size))])
            H = np.pad(H, ((0, capacity + 1 - H.shape[0]), (0, capacity - H.shape[1])))
        while j < p:
            apply(V[j], V[j + 1])
            beta, h_norm = _orthogonalize(V, H, j)
            scale = max(scale, h_norm + beta)
            j += 1
            if j < size and beta <= size * _EPS * scale:
                return None
        theta, S = _eig(H[:j, :j])
        order = np.argsort(-np.abs(theta), kind="stable")
        theta, S = theta[order], S[:, order]
        if j == size:
            return theta, V[:j].T @ S, True
        converged = np.abs(H[j, j - 1] * S[j - 1]) <= 4.0 * _EPS * np.abs(theta)
        m = int(np.argmin(converged)) if not converged.all() else j
        if m and enough(theta[:m]):
            return theta[:m], V[:j].T @ S[:, :m], False
        p = min(size, j + max(16, first // 4))


def _eig(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and unit right eigenvectors of a real matrix (LAPACK dgeev, directly)."""
    wr, wi, _, vr, info = dgeev(np.asfortranarray(A), compute_vl=0, compute_vr=1)
    if info != 0:  # pragma: no cover - QR failure
        raise np.linalg.LinAlgError(f"dgeev failed ({info})")
    theta = wr + 1j * wi
    S = vr.astype(complex)
    pairs = np.flatnonzero(wi > 0.0)  # columns j, j + 1 hold Re, Im of the pair's vectors
    S[:, pairs] = vr[:, pairs] + 1j * vr[:, pairs + 1]
    S[:, pairs + 1] = vr[:, pairs] - 1j * vr[:, pairs + 1]
    return theta, S


def _krylov_eigenpairs(
    M: np.ndarray, C: np.ndarray, K: np.ndarray, n_modes: int
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The lowest eigenpairs by shift-invert Arnoldi: ``(lambda, x, radius)``, every
    eigenvalue with ``|lambda| < radius`` among them; None when the dense path is needed."""
    n = M.shape[0]
    lu, piv, info = dgetrf(-K)
    if info != 0 or near_singular(K, lu):
        return None  # singular K: a zero eigenvalue (rigid-body mode)
    # balance the two halves of z = [x; lambda x / gamma]: gamma ~ the lowest |lambda|
    g = dgetrs(lu, piv, M @ np.ones(n))[0]
    gamma = math.sqrt(abs(float(g @ (M @ np.ones(n))) / float(g @ (M @ g))))
    gamma = gamma if math.isfinite(gamma) and gamma > 0.0 else 1.0
    G = np.ascontiguousarray(np.hstack([C, gamma * M]))
    inv_gamma = 1.0 / gamma

    def apply(z: np.ndarray, out: np.ndarray) -> None:
        out[:n] = dgetrs(lu, piv, G @ z)[0]
        np.multiply(z[:n], inv_gamma, out=out[n:])

    def enough(theta: np.ndarray) -> bool:
        lam = 1.0 / theta
        return len(_select(lam, _radius(lam))) >= n_modes

    found = _arnoldi(apply, 2 * n, enough, 4 * n_modes + 24)
    if found is None:
        return None
    theta, Y, complete = found
    lam = 1.0 / theta
    return lam, Y[:n], math.inf if complete else _radius(lam)


def _radius(lam: np.ndarray) -> float:
    """Below this |lambda| a converged Ritz prefix holds every eigenvalue (with a margin)."""
    return float(np.max(np.abs(lam))) * (1.0 - 1e-6)


def _is_real(lam: complex) -> bool:
    return abs(lam.imag) <= 1e-9 * max(abs(lam), 1.0)


def _select(lam: np.ndarray, radius: float = math.inf) -> list[int]:
    """Indices of one eigenvalue per mode, by increasing |lambda| below ``radius``.

    Of a conjugate pair the one with ``Im >= 0``; overdamped and rigid pairs give two real
    roots: of two of about the same size (1e-6) one, the one with the larger real part (the
    growing one of a divergence ``+-a``).
    """
    mag = np.abs(lam)
    keep = np.isfinite(lam) & (lam.imag >= -1e-9 * np.maximum(mag, 1.0)) & (mag < radius)
    chosen: list[int] = []
    for i in np.flatnonzero(keep)[np.argsort(mag[keep], kind="stable")]:
        if _is_real(lam[i]):
            twin = next(
                (
                    c
                    for c, j in enumerate(chosen)
                    if _is_real(lam[j]) and abs(mag[j] - mag[i]) <= 1e-6 * max(mag[i], 1e-12)
                ),
                None,
            )
            if twin is not None:
                if lam[i].real > lam[chosen[twin]].real:
                    chosen[twin] = int(i)
                continue
        chosen.append(int(i))
    return chosen


# --------------------------------------------------------------------------------- accuracy
def _both(A: np.ndarray, XX: np.ndarray) -> np.ndarray:
    """``A @ X`` for real A (n, n) and complex X given as ``XX = [Re X, Im X]`` (n, 2k): real
    products, half the flops of a complex one."""
    k = XX.shape[1] // 2
    P = A @ XX
    return P[:, :k] + 1j * P[:, k:]


def _growth_tolerances(
    M: np.ndarray,
    C: np.ndarray,
    K: np.ndarray,
    lam: np.ndarray,
    X: np.ndarray,
    MX: np.ndarray,
) -> np.ndarray:
    """Ten times the first-order error bound of each eigenvalue (module docstring), 1/s;
    ``MX = M @ X``."""
    n = M.shape[0]
    XX = np.hstack([X.real, X.imag])
    CX, KX = _both(C, XX), _both(K, XX)
    R = KX + CX * lam + MX * lam**2
    absX = np.abs(X)
    mag = np.abs(lam)
    E = (np.abs(K) @ absX + (np.abs(C) @ absX) * mag + (np.abs(M) @ absX) * mag**2) * (
        (3 * n + 2) * _UNIT_ROUNDOFF
    )
    Y = np.conj(X)
    growing = np.flatnonzero(lam.real > 0.0)
    if growing.size:  # is conj(x) a left eigenvector, as accurate as x is a right one?
        XXg = np.hstack([X.real[:, growing], X.imag[:, growing]])
        lg = np.conj(lam[growing])
        # Q(lambda)^T conj(x) = conj((K^T + conj(lambda) C^T + conj(lambda)^2 M^T) x)
        left = _both(K.T, XXg) + _both(C.T, XXg) * lg + _both(M.T, XXg) * lg**2
        right = np.linalg.norm(R[:, growing], axis=0) + np.linalg.norm(E[:, growing], axis=0)
        for i in growing[np.linalg.norm(left, axis=0) > 10.0 * right]:  # no: solve for it
            Q = K + lam[i] * C + lam[i] ** 2 * M
            y = Y[:, i] / Y[int(np.argmax(np.abs(Y[:, i]))), i]
            if _is_real(lam[i]):
                Q, y = Q.real, y.real
            Y[:, i] = _inverse_iteration(Q.T, y)
    dQx = 2.0 * lam * MX + CX
    denominator = np.abs(np.sum(Y * dQx, axis=0))
    numerator = np.abs(np.sum(Y * R, axis=0)) + np.sum(np.abs(Y) * E, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(denominator > 0.0, _TOLERANCE_SAFETY * numerator / denominator, np.inf)


def _inverse_iteration(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """One step of inverse iteration ``A^-1 v`` for a nearly singular A: its null vector."""
    (gesv,) = scipy.linalg.get_lapack_funcs(("gesv",), (A, v))
    _, _, out, info = gesv(A, v)
    if info > 0:  # exactly singular: move the pole by eps |A|
        A = A + np.diag(np.full(A.shape[0], _EPS * float(np.max(np.abs(A)))))
        _, _, out, info = gesv(A, v)
    return out / np.linalg.norm(out)


# ------------------------------------------------------------------------------------ modes
def eigenpairs(
    M: np.ndarray,
    C: np.ndarray,
    K: np.ndarray,
    n_modes: int | None = None,
    *,
    method: EigenMethod = "krylov",
) -> tuple[np.ndarray, np.ndarray]:
    """The eigenpairs :func:`modes_of` reports: ``lam`` (k,) complex (1/s), one of each
    conjugate pair, ascending in ``|lam|``, and the eigenvectors ``X`` (n, k) of
    ``(lam^2 M + lam C + K) x = 0``."""
    if method not in ("krylov", "dense"):
        raise ValueError(f"method must be 'krylov' or 'dense', got {method!r}")
    n = M.shape[0]
    found = None
    if method == "krylov" and n_modes is not None and 4 * n_modes + 24 < n:
        found = _krylov_eigenpairs(M, C, K, n_modes)
    if found is None:
        lam, X = _dense_eigenpairs(M, C, K)
        radius = math.inf
    else:
        lam, X, radius = found
    chosen = _select(lam, radius)[:n_modes]
    return lam[chosen], X[:, chosen]


def modes_of(
    M: np.ndarray,
    C: np.ndarray,
    K: np.ndarray,
    dofs: DofMap,
    rotor_speed_rad_s: float,
    n_modes: int | None = None,
    *,
    method: EigenMethod = "krylov",
) -> list[Mode]:
    """Modes of ``M x'' + C x' + K x = 0``, ascending in frequency, labelled.

    ``n_modes`` lowest (all when None); ``method`` as in the module docstring ("krylov"
    falls back to "dense" where it cannot answer).
    """
    lam, X = eigenpairs(M, C, K, n_modes, method=method)
    MX = _both(M, np.hstack([X.real, X.imag]))
    tolerance = _growth_tolerances(M, C, K, lam, X, MX)
    fractions = energy_fractions(X, MX, dofs.groups())
    labels = label_modes(fractions)
    omega = rotor_speed_rad_s
    frequency = np.abs(lam) / (2.0 * math.pi)
    raw = []
    for i in range(lam.size):
        magnitude = float(abs(lam[i]))
        zeta = float(-lam[i].real / magnitude) if magnitude > 0.0 else 0.0
        if abs(lam[i].real) <= tolerance[i]:
            zeta = 0.0  # round-off of an undamped mode
        x = X[:, i]
        k = int(np.argmax(np.abs(x)))
        shape = np.real(x / x[k]) if abs(x[k]) > 0 else np.real(x)
        raw.append((float(frequency[i]), zeta, fractions[i], shape))
    return [
        Mode(
            label=label,
            frequency_hz=f,
            per_rev=(2.0 * math.pi * f / omega) if omega > 0.0 else None,
            damping_ratio=z,
            energy_fractions=fr,
            shape=s,
            growth_rate_tolerance_1_s=float(tol),
        )
        for label, (f, z, fr, s), tol in zip(labels, raw, tolerance, strict=True)
    ]


def undamped(model: BladeModel) -> BladeModel:
    """``model`` without structural, absorber and hinge damping (springs, masses unchanged)."""
    h = model.hinges
    hinges = dataclasses.replace(
        h,
        flap=dataclasses.replace(h.flap, damping_nms_rad=0.0),
        lag=dataclasses.replace(h.lag, damping_nms_rad=0.0),
        pitch=dataclasses.replace(h.pitch, damping_nms_rad=0.0),
    )
    absorber = model.absorber
    if absorber is not None:
        absorber = dataclasses.replace(absorber, damping_ratio=0.0)
    return model.with_changes(
        hinges=hinges, absorber=absorber, damping=dataclasses.replace(model.damping, ratio=0.0)
    )


def compute_modes(
    model: BladeModel,
    rotor_speed_rad_s: float | None = None,
    n_modes: int | None = 10,
    *,
    include_damping: bool = True,
    method: EigenMethod = "krylov",
) -> list[Mode]:
    """Modes of ``model`` about its equilibrium at ``rotor_speed_rad_s`` (default: the model's).

    Parameters
    ----------
    include_damping : bool
        Keep structural, absorber and hinge damping in C (the Coriolis terms always stay);
        False computes the modes of :func:`undamped` ``(model)``.
    method : "krylov" or "dense"
        Eigensolver (module docstring); the results agree to the eigensolver's round-off.
    """
    if rotor_speed_rad_s is not None:
        model = model.with_rotor_speed(rotor_speed_rad_s)
    if not include_damping:
        model = undamped(model)
    # C_s enters only C (q_dot = 0 at the equilibrium): built here and added to it, rather
    # than packed into the system. Without an absorber the bare blade C_s is defined on is
    # this blade at rest: one set-up serves both (the rotor speed is an input of the system).
    none = np.zeros((0, 0))
    if model.absorber is None:
        system = BladeSystem(bare_blade(model), structural_damping=none)
        C_s = damping.structural_damping_matrix(model, system.dofs, lambda *_, **__: system)
        system.set_rotor_speed(model.rotor.rotor_speed_rad_s, 0.0)
    else:
        system = BladeSystem(model, structural_damping=none)
        C_s = damping.structural_damping_matrix(model, system.dofs, BladeSystem)
    _, M, C, K = linearized_about_equilibrium(system)
    C += C_s
    return modes_of(M, C, K, system.dofs, model.rotor.rotor_speed_rad_s, n_modes, method=method)


def bare_blade_modes(
    model: BladeModel,
) -> tuple[np.ndarray, np.ndarray, list[str], np.ndarray, np.ndarray]:
    """Normal modes of the nonrotating blade without absorber and without damping, all of them.

    Returns
    -------
    omega : ndarray (m,)   natural frequencies (rad/s), ascending
    Phi : ndarray (m, m)   mass-normalized mode shapes (columns)
    labels : list of str
    M, K : ndarray (m, m)  mass and stiffness matrices at rest
    (m = number of DOFs of the blade without absorber, a prefix of the full numbering.)
    """
    system = BladeSystem(bare_blade(model), structural_damping=np.zeros((0, 0)))
    M, _, K = linearized_matrices(system, np.zeros(system.n_dof))
    omega, Phi = normal_modes(M, 0.5 * (K + K.T))
    groups = system.dofs.groups()
    labels = label_modes(energy_fractions(Phi, M @ Phi, groups))
    return omega, Phi, labels, M, K


def structural_damping_matrix(model: BladeModel, dofs: DofMap | None = None) -> np.ndarray:
    """C_s (n_dof, n_dof) of ``model.damping``, as ``BladeSystem(model)`` builds it
    (`solver.damping.structural_damping_matrix`)."""
    dofs = dofs if dofs is not None else build_dof_map(model)
    return damping.structural_damping_matrix(model, dofs, BladeSystem)
