"""Global degree-of-freedom map of the blade-absorber model.

Layout of the global vector ``q`` (``docs/solver-conventions.md``)::

    [hinge angles that are free or sprung, in the order flap beta, lag zeta, pitch theta_h]
    [beam nodes 1..N, 6 each: u, v, v', w, w', phi]          node 0 (the root) is clamped
    [element internal DOFs, 3 each: u at xi = 1/3, u at xi = 2/3, phi at xi = 1/2]
    [absorber stroke y_a]                                       if there is an absorber

Units: m for u, v, w, y_a; rad for slopes, twist and hinge angles. The absorber DOF is last
so that the blade without absorber has the same numbering for everything else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solver.params import BladeModel

NODE_DOFS = ("u", "v", "v'", "w", "w'", "phi")
"""Names of the 6 DOFs of a beam node, in their order."""
HINGES = ("beta", "zeta", "theta")
"""Hinge angles in their order: flap, lag, pitch."""

# Element-local DOF -> (node offset 0/1, node DOF index) or ("internal", index).
_ELEMENT_LOCAL = (
    ("node", 0, 0),  # u_1
    ("internal", 0, 0),  # u_2
    ("internal", 1, 0),  # u_3
    ("node", 1, 0),  # u_4
    ("node", 0, 1),  # v_1
    ("node", 0, 2),  # v'_1
    ("node", 1, 1),  # v_2
    ("node", 1, 2),  # v'_2
    ("node", 0, 3),  # w_1
    ("node", 0, 4),  # w'_1
    ("node", 1, 3),  # w_2
    ("node", 1, 4),  # w'_2
    ("node", 0, 5),  # phi_1
    ("internal", 2, 0),  # phi_2
    ("node", 1, 5),  # phi_3
)

#: Motion group of each DOF kind, for mode labels: axial, lag, flap, torsion, absorber.
GROUP_OF_KIND = {
    "u": "U",
    "v": "L",
    "v'": "L",
    "zeta": "L",
    "w": "F",
    "w'": "F",
    "beta": "F",
    "phi": "T",
    "theta": "T",
    "y_a": "A",
}


@dataclass(frozen=True)
class DofMap:
    """Where each generalized coordinate lives in ``q``.

    Attributes
    ----------
    n_dof : int
    n_elements : int
    hinge_index : ndarray (3,) of int
        Global index of beta, zeta, theta_h, or -1 when the hinge is locked.
    element_dofs : ndarray (n_elements, 15) of int
        Global index of each element-local DOF, -1 when clamped (root node).
    absorber_index : int
        Global index of y_a, or -1.
    kinds : tuple of str
        DOF kind of each global DOF (``u``, ``v``, ``v'``, ``w``, ``w'``, ``phi``, ``beta``,
        ``zeta``, ``theta``, ``y_a``).
    stations_m : ndarray (n_dof,)
        Undeformed span station of each DOF (m from the pitch hinge; 0 for hinges).
    """

    n_dof: int
    n_elements: int
    hinge_index: np.ndarray
    element_dofs: np.ndarray
    absorber_index: int
    kinds: tuple[str, ...]
    stations_m: np.ndarray

    def node_dof(self, node: int, kind: str) -> int:
        """Global index of DOF ``kind`` (one of `NODE_DOFS`) at beam node ``node`` (1..N)."""
        if not 1 <= node <= self.n_elements:
            raise ValueError(f"node must be in 1..{self.n_elements} (node 0 is clamped)")
        hinges = int(np.count_nonzero(self.hinge_index >= 0))
        return hinges + 6 * (node - 1) + NODE_DOFS.index(kind)

    def indices(self, *kinds: str) -> np.ndarray:
        """Global indices of every DOF of the given kinds."""
        return np.array([i for i, k in enumerate(self.kinds) if k in kinds], dtype=np.int64)

    def groups(self) -> np.ndarray:
        """Motion group letter of each DOF (see `GROUP_OF_KIND`)."""
        return np.array([GROUP_OF_KIND[k] for k in self.kinds])


def build_dof_map(model: BladeModel, with_absorber: bool = True) -> DofMap:
    """Number the DOFs of ``model`` (uniform mesh of ``model.n_elements`` elements)."""
    n_el = model.n_elements
    length = model.length_m / n_el
    hinge_flags = (model.hinges.flap.is_dof, model.hinges.lag.is_dof, model.hinges.pitch.is_dof)
    kinds: list[str] = []
    stations: list[float] = []
    hinge_index = np.full(3, -1, dtype=np.int64)
    for h, flag in enumerate(hinge_flags):
        if flag:
            hinge_index[h] = len(kinds)
            kinds.append(HINGES[h])
            stations.append(0.0)
    first_node = len(kinds)
    for node in range(1, n_el + 1):
        kinds.extend(NODE_DOFS)
        stations.extend([node * length] * 6)
    first_internal = len(kinds)
    for e in range(n_el):
        kinds.extend(("u", "u", "phi"))
        stations.extend([(e + 1 / 3) * length, (e + 2 / 3) * length, (e + 0.5) * length])
    element_dofs = np.full((n_el, 15), -1, dtype=np.int64)
    for e in range(n_el):
        for a, (where, i, j) in enumerate(_ELEMENT_LOCAL):
            if where == "internal":
                element_dofs[e, a] = first_internal + 3 * e + i
            else:
                node = e + i
                if node > 0:
                    element_dofs[e, a] = first_node + 6 * (node - 1) + j
    absorber_index = -1
    if with_absorber and model.absorber is not None:
        absorber_index = len(kinds)
        kinds.append("y_a")
        stations.append(model.absorber.station_m)
    return DofMap(
        n_dof=len(kinds),
        n_elements=n_el,
        hinge_index=hinge_index,
        element_dofs=element_dofs,
        absorber_index=absorber_index,
        kinds=tuple(kinds),
        stations_m=np.array(stations),
    )


def energy_fractions(X: np.ndarray, MX: np.ndarray, groups: np.ndarray) -> list[dict[str, float]]:
    """Kinetic-energy fraction of each motion group in each mode, the columns of ``X`` (n, k),
    given ``MX = M @ X``.

    The energy of DOF i is ``Re(conj(x_i) (M x)_i)``; the fractions of the groups present in
    ``groups`` (the letters of `DofMap.groups`) sum to 1 (all 0 for a zero vector).
    """
    energy = np.real(np.conj(X) * MX)
    total = np.sum(energy, axis=0)
    scale = np.divide(1.0, total, out=np.zeros_like(total), where=total != 0.0)
    sums = {g: np.sum(energy[groups == g], axis=0) * scale for g in ("F", "L", "T", "U", "A")}
    present = [g for g in sums if np.any(groups == g)]
    return [{g: float(sums[g][i]) for g in present} for i in range(X.shape[1])]


def label_modes(fractions: list[dict[str, float]]) -> list[str]:
    """Labels ``1F, 2F, 1L, ...`` for modes already in ascending frequency order.

    Each mode takes the group holding most of its kinetic energy (`energy_fractions`) and is
    counted within that group; the first absorber mode is plain ``A`` (then ``2A``...). The
    label of a mode depends only on the modes below it, so the lowest modes can be labelled
    without computing the others.
    """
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
