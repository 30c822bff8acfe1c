"""Modes of the blade linearized about its equilibrium at a given rotor speed (Tables 2 and 4).

The static equilibrium ``r(q_0, 0, 0) = 0`` (centrifugal stretching, and the steady flap and
lag under it) is found by Newton's method on the tangent K; the modes are the eigenvalues of
the linearized equations ``M dq'' + C dq' + K dq = 0`` about it, with C holding the Coriolis
(gyroscopic) coupling and any damping. The quadratic eigenproblem is solved in first-order
form ``A x = lambda B x`` with ``A = [[0, I], [-K, -C]]``, ``B = [[I, 0], [0, M]]``.

Each mode is labelled by the motion group that holds most of its kinetic energy
``Re(conj(x_i) (M x)_i)``: F flap (w, w', beta), L lag (v, v', zeta), T torsion (phi, theta),
U axial (u), A absorber (y_a); counted in frequency order within the group (1F, 2F, 1L, ...;
the absorber mode is plain ``A``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from solver.damping import modal_damping_matrix, normal_modes
from solver.dofs import DofMap, build_dof_map
from solver.newmark import System
from solver.params import BladeModel, ParameterError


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
        -Re(lambda) / |lambda| (-).
    energy_fractions : dict
        Kinetic-energy fraction of each motion group (-), summing to 1.
    shape : ndarray (n_dof,)
        Displacement part of the eigenvector, scaled to unit largest entry.
    """

    label: str
    frequency_hz: float
    per_rev: float | None
    damping_ratio: float
    energy_fractions: dict[str, float]
    shape: np.ndarray

    @property
    def growth_rate_1_s(self) -> float:
        """Re(lambda) = -zeta |lambda| (1/s): positive for a mode that grows (unstable)."""
        return -self.damping_ratio * 2.0 * math.pi * self.frequency_hz

    @property
    def stable(self) -> bool:
        """No growth: ``damping_ratio >= 0`` (undamped modes have zeta = 0 exactly)."""
        return self.damping_ratio >= 0.0


class EquilibriumError(RuntimeError):
    """The static equilibrium could not be found."""


def static_equilibrium(
    system: System, t: float = 0.0, *, tol: float = 1e-9, max_iter: int = 50
) -> np.ndarray:
    """Solve ``r(q, 0, 0, t) = 0`` by Newton's method; returns q (n_dof,).

    ``tol`` is relative to the largest generalized force at the first iterate (or 1 N).
    """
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
            return q
        q -= scipy.linalg.solve(K, r, assume_a="gen")
    raise EquilibriumError(
        f"static equilibrium not found in {max_iter} Newton iterations "
        f"(residual {norm:.3e}, tolerance {tol * scale:.3e})"
    )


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


def _fractions(x: np.ndarray, Mx: np.ndarray, groups: np.ndarray) -> dict[str, float]:
    """Kinetic-energy fraction of each motion group of mode ``x``, given ``Mx = M @ x``."""
    energy = np.real(np.conj(x) * Mx)
    total = float(np.sum(energy))
    out = {}
    for g in ("F", "L", "T", "U", "A"):
        mask = groups == g
        if np.any(mask):
            out[g] = float(np.sum(energy[mask]) / total) if total != 0.0 else 0.0
    return out


def label_modes(fractions: list[dict[str, float]]) -> list[str]:
    """Labels ``1F, 2F, 1L, ...`` for modes already in ascending frequency order."""
    counts: dict[str, int] = {}
    labels = []
    for frac in fractions:
        group = max(frac, key=lambda g: frac[g])
        counts[group] = counts.get(group, 0) + 1
        if group == "A":
            labels.append("A" if counts[group] == 1 else f"{counts[group]}A")
        else:
            labels.append(f"{counts[group]}{group}")
    return labels


def modes_of(
    M: np.ndarray,
    C: np.ndarray,
    K: np.ndarray,
    dofs: DofMap,
    rotor_speed_rad_s: float,
    n_modes: int | None = None,
) -> list[Mode]:
    """Modes of ``M x'' + C x' + K x = 0``, ascending in frequency, labelled."""
    n = M.shape[0]
    eye = np.eye(n)
    A = np.block([[np.zeros((n, n)), eye], [-K, -C]])
    B = np.block([[eye, np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam, vec = scipy.linalg.eig(A, B)
    keep = np.isfinite(lam) & (lam.imag >= -1e-9 * np.maximum(np.abs(lam), 1.0))
    lam, vec = lam[keep], vec[:, keep]
    # overdamped / rigid pairs give two real roots: keep one per mode (the smaller |lambda|)
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    chosen: list[int] = []
    for i in range(lam.size):
        if abs(lam[i].imag) <= 1e-9 * max(abs(lam[i]), 1.0):
            # real root: pair it with the next real root of similar size if any
            if any(
                abs(lam[j].imag) <= 1e-9 * max(abs(lam[j]), 1.0)
                and abs(abs(lam[j]) - abs(lam[i])) <= 1e-6 * max(abs(lam[i]), 1e-12)
                for j in chosen
            ):
                continue
        chosen.append(i)
    groups = dofs.groups()
    MV = M @ vec[:n, chosen]
    modes_raw = []
    for col, i in enumerate(chosen):
        x = vec[:n, i]
        magnitude = float(abs(lam[i]))
        frequency = magnitude / (2.0 * math.pi)
        zeta = float(-lam[i].real / magnitude) if magnitude > 0.0 else 0.0
        zeta = 0.0 if abs(zeta) < 1e-10 else zeta  # round-off of an undamped mode
        k = int(np.argmax(np.abs(x)))
        shape = np.real(x / x[k]) if abs(x[k]) > 0 else np.real(x)
        modes_raw.append((frequency, zeta, _fractions(x, MV[:, col], groups), shape))
    modes_raw.sort(key=lambda m: m[0])
    labels = label_modes([m[2] for m in modes_raw])
    omega = rotor_speed_rad_s
    result = [
        Mode(
            label=label,
            frequency_hz=f,
            per_rev=(2.0 * math.pi * f / omega) if omega > 0.0 else None,
            damping_ratio=z,
            energy_fractions=fr,
            shape=s,
        )
        for label, (f, z, fr, s) in zip(labels, modes_raw, strict=True)
    ]
    return result[:n_modes] if n_modes is not None else result


def compute_modes(
    model: BladeModel,
    rotor_speed_rad_s: float | None = None,
    n_modes: int | None = 10,
    *,
    include_damping: bool = True,
) -> list[Mode]:
    """Modes of ``model`` about its equilibrium at ``rotor_speed_rad_s`` (default: the model's).

    Parameters
    ----------
    include_damping : bool
        Keep structural, absorber and hinge damping in C (the Coriolis terms always stay).
    """
    from solver.system import BladeSystem

    if rotor_speed_rad_s is not None:
        model = model.with_rotor_speed(rotor_speed_rad_s)
    system = BladeSystem(model)
    if not include_damping:
        system.structural_damping[:, :] = 0.0
        system._has_structural_damping = False
        system.absorber_damping_ns_m = 0.0
        system._hinge_c[:] = 0.0
    q0 = static_equilibrium(system)
    M, C, K = linearized_matrices(system, q0)
    return modes_of(M, C, K, system.dofs, model.rotor.rotor_speed_rad_s, n_modes)


def bare_blade_modes(
    model: BladeModel,
) -> tuple[np.ndarray, np.ndarray, list[str], np.ndarray, np.ndarray]:
    """Normal modes of the nonrotating blade without absorber and without damping.

    Returns
    -------
    omega : ndarray (m,)   natural frequencies (rad/s), ascending
    Phi : ndarray (m, m)   mass-normalized mode shapes (columns)
    labels : list of str
    M, K : ndarray (m, m)  mass and stiffness matrices at rest
    (m = number of DOFs of the blade without absorber, a prefix of the full numbering.)
    """
    from solver.system import BladeSystem

    bare = model.with_rotor_speed(0.0).with_changes(absorber=None)
    system = BladeSystem(bare, structural_damping=np.zeros((0, 0)))
    M, _, K = linearized_matrices(system, np.zeros(system.n_dof))
    omega, Phi = normal_modes(M, K)
    groups = system.dofs.groups()
    MPhi = M @ Phi
    labels = label_modes([_fractions(Phi[:, i], MPhi[:, i], groups) for i in range(omega.size)])
    return omega, Phi, labels, M, K


def structural_damping_matrix(model: BladeModel, dofs: DofMap | None = None) -> np.ndarray:
    """C_s (n_dof, n_dof): ``model.damping.ratio`` on the named modes of the bare blade.

    The modes are those of the nonrotating blade without absorber (the paper's "1 % critical
    structural damping for the first and second lagwise modes"); C_s acts on the blade DOFs
    only, not on the absorber stroke.
    """
    dofs = dofs if dofs is not None else build_dof_map(model)
    C_full = np.zeros((dofs.n_dof, dofs.n_dof))
    wanted = model.damping.modes
    if not wanted or model.damping.ratio == 0.0:
        return C_full
    _, _, labels, M, K = bare_blade_modes(model)
    missing = [w for w in wanted if w not in labels]
    if missing:
        raise ParameterError(
            f"damping.modes: no mode labelled {missing} in the nonrotating blade; "
            f"its modes are {labels[:12]}"
        )
    idx = [labels.index(w) for w in wanted]
    m = M.shape[0]
    C_full[:m, :m] = modal_damping_matrix(M, 0.5 * (K + K.T), idx, model.damping.ratio)
    return C_full
