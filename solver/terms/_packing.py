"""The packed model of the force terms: one float and one int array for all of them.

A compiled call costs about 0.15 us per array argument, so the terms' data travel as two
arrays (`pack_terms`), each term's in a segment of its own that its kernels receive as
``(f, i)`` views. What a term keeps is declared once, in its module: integer constants
naming its arrays (slots 0, 1, ...), which its ``pack(setup)`` returns as ``{slot: array}``
and its kernels read with `floats_1d` .. `ints_2d`.

Layout::

    floats: [step block (N_STEP) | float segment of term 0 | of term 1 | ...]
    ints:   [n_terms | float offsets (n_terms + 1) | int offsets (n_terms + 1)
             | active flags (n_terms) | int segment of term 0 | of term 1 | ...]

A term's int segment starts with its header, ``n_slots`` then ``(offset, d0, d1, d2)`` per
slot: the offset of the slot's array in the float segment (float64 arrays) or in the int
segment (int64 arrays), and its shape (unused dimensions 1). An inactive term (its ``pack``
returned None, or the system switched it off, e.g. no applied force) is not called.

The step block holds the inputs at the time of the evaluation that every term may read
(written by the system before each residual and each compiled step): time, azimuth,
swashplate pitch and its rates, rotor speed and its rate.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType

import numba
import numpy as np
from numpy.typing import NDArray

from solver._jit import JIT
from solver.dofs import DofMap
from solver.params import BladeModel

FloatArray = NDArray[np.float64]

STEP_TIME, STEP_AZIMUTH = 0, 1  # s, rad (psi, unwrapped)
STEP_PITCH, STEP_PITCH_RATE, STEP_PITCH_ACCEL = 2, 3, 4  # theta_p (rad), rad/s, rad/s^2
STEP_OMEGA, STEP_OMEGA_RATE = 5, 6  # Omega (rad/s), Omega_dot (rad/s^2)
N_STEP = 8
"""Length of the step block (the indices above, one spare)."""

_SLOT = 4  # ints per slot in a segment header: offset, d0, d1, d2


# ---------------------------------------------------------------------------------- kernels
@numba.njit(inline="always", **JIT)
def segment(floats, ints, term):  # pragma: no cover - numba
    """The float and int segments ``(f, i)`` of term number ``term``."""
    n = ints[0]
    return floats[ints[1 + term] : ints[2 + term]], ints[ints[2 + n + term] : ints[3 + n + term]]


@numba.njit(inline="always", **JIT)
def is_active(ints, term):  # pragma: no cover - numba
    """Whether term number ``term`` is called."""
    return ints[3 + 2 * ints[0] + term] != 0


@numba.njit(inline="always", **JIT)
def floats_1d(f, i, slot):  # pragma: no cover - numba
    """The float array of ``slot`` as (d0,)."""
    h = 1 + _SLOT * slot
    o = i[h]
    return f[o : o + i[h + 1]]


@numba.njit(inline="always", **JIT)
def floats_2d(f, i, slot):  # pragma: no cover - numba
    """The float array of ``slot`` as (d0, d1)."""
    h = 1 + _SLOT * slot
    o, d0, d1 = i[h], i[h + 1], i[h + 2]
    return f[o : o + d0 * d1].reshape((d0, d1))


@numba.njit(inline="always", **JIT)
def floats_3d(f, i, slot):  # pragma: no cover - numba
    """The float array of ``slot`` as (d0, d1, d2)."""
    h = 1 + _SLOT * slot
    o, d0, d1, d2 = i[h], i[h + 1], i[h + 2], i[h + 3]
    return f[o : o + d0 * d1 * d2].reshape((d0, d1, d2))


@numba.njit(inline="always", **JIT)
def ints_1d(i, slot):  # pragma: no cover - numba
    """The int array of ``slot`` as (d0,)."""
    h = 1 + _SLOT * slot
    o = i[h]
    return i[o : o + i[h + 1]]


@numba.njit(inline="always", **JIT)
def ints_2d(i, slot):  # pragma: no cover - numba
    """The int array of ``slot`` as (d0, d1)."""
    h = 1 + _SLOT * slot
    o, d0, d1 = i[h], i[h + 1], i[h + 2]
    return i[o : o + d0 * d1].reshape((d0, d1))


# ------------------------------------------------------------------------------------ Python
@dataclass(frozen=True)
class TermSetup:
    """What a term's ``pack`` may read: the model and what the system derived from it.

    Attributes
    ----------
    model : BladeModel
    dofs : DofMap
    structural_damping : ndarray (n_dof, n_dof)
        C_s (N s/m ...), zero for none.
    n_gauss_elastic, n_gauss_inertia : int
        Gauss points per element of the elastic and the inertial forces.
    """

    model: BladeModel
    dofs: DofMap
    structural_damping: FloatArray
    n_gauss_elastic: int = 6
    n_gauss_inertia: int = 4

    @property
    def n_dof(self) -> int:
        return self.dofs.n_dof

    @property
    def element_length_m(self) -> float:
        """Length of every element (m): the beam is divided evenly."""
        return self.model.length_m / self.model.n_elements

    @property
    def x_start(self) -> FloatArray:
        """Span station of each element's root (m), (n_elements,)."""
        return np.arange(self.model.n_elements, dtype=np.float64) * self.element_length_m

    def element_at(self, station_m: float) -> tuple[int, float]:
        """``(element, xi)`` of a span station (m): the element holding it (the last one at
        the tip) and the local coordinate in it."""
        length = self.element_length_m
        e = min(int(station_m / length), self.model.n_elements - 1)
        return e, (station_m - e * length) / length

    def section_rows(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Elastic props (n, 5) (`PROPS_COLUMNS`), inertial props (n, 6) (m, S_eta, S_zeta,
        I_eta_eta, I_zeta_zeta, I_eta_zeta) and pretwist (n,) at stations x (m)."""
        elastic = np.empty((x.size, 5))
        inertial = np.zeros((x.size, 6))
        twist = np.empty(x.size)
        for k, xk in enumerate(x.ravel()):
            s = self.model.segment_at(float(xk))
            elastic[k] = (s.ea_n, s.ei_flap_nm2, s.ei_lag_nm2, s.gj_nm2, s.ea_ka2_nm2)
            # I_eta_eta is the lagwise moment, I_zeta_zeta the flapwise one
            m = s.mass_kg_m
            inertial[k, :5] = (m, m * s.cg_offset_m, 0.0, s.i_lag_kg_m, s.i_flap_kg_m)
            twist[k] = s.pretwist_rad
        return elastic, inertial, twist


def term_module(name: str) -> ModuleType:
    """The module ``solver.terms.<name>`` of a registered term."""
    return importlib.import_module(f"solver.terms.{name}")


class PackedTerms:
    """The packed arrays of the terms ``names`` (module docstring), built from ``setup``.

    Attributes
    ----------
    floats, ints : ndarray
        The two arrays the compiled assembly takes.
    step : ndarray (N_STEP,)
        The step block (a view of ``floats``).
    """

    def __init__(self, names: Sequence[str], setup: TermSetup) -> None:
        self.names = tuple(names)
        n = len(self.names)
        packs: list[Mapping[int, np.ndarray] | None] = [term_module(t).pack(setup) for t in names]
        float_parts: list[np.ndarray] = [np.zeros(N_STEP)]
        int_parts: list[np.ndarray] = []
        float_offsets, int_offsets = [N_STEP], [3 + 3 * n]
        self._slots: list[dict[int, tuple[bool, int, tuple[int, ...]]]] = []
        for name, arrays in zip(self.names, packs, strict=True):
            arrays = {} if arrays is None else arrays
            if sorted(arrays) != list(range(len(arrays))):
                raise ValueError(f"term {name!r}: pack() must fill the slots 0 .. n - 1")
            head = [len(arrays)]
            f_pos, i_pos = 0, 1 + _SLOT * len(arrays)
            f_data, i_data = [], []
            slots = {}
            for slot in range(len(arrays)):
                a = np.asarray(arrays[slot])
                if a.ndim > 3 or a.dtype.kind not in "fiub":
                    raise ValueError(f"term {name!r}, slot {slot}: up to 3-D floats or ints")
                is_int = a.dtype.kind != "f"
                shape = a.shape + (1,) * (3 - a.ndim)
                if is_int:
                    head += [i_pos, *shape]
                    i_data.append(a.astype(np.int64).ravel())
                    slots[slot] = (True, i_pos, a.shape)
                    i_pos += a.size
                else:
                    head += [f_pos, *shape]
                    f_data.append(a.astype(np.float64).ravel())
                    slots[slot] = (False, f_pos, a.shape)
                    f_pos += a.size
            self._slots.append(slots)
            float_parts += f_data
            int_parts += [np.asarray(head, dtype=np.int64), *i_data]
            float_offsets.append(float_offsets[-1] + f_pos)
            int_offsets.append(int_offsets[-1] + i_pos)
        header = [n, *float_offsets, *int_offsets] + [int(p is not None) for p in packs]
        self.floats: FloatArray = np.concatenate(float_parts)
        self.ints: NDArray[np.int64] = np.concatenate(
            [np.asarray(header, dtype=np.int64), *int_parts]
        )
        self.step: FloatArray = self.floats[:N_STEP]

    def index(self, name: str) -> int:
        """The number of term ``name`` in the layout."""
        return self.names.index(name)

    def array(self, name: str, slot: int) -> np.ndarray:
        """The array of ``slot`` of term ``name``: a writable view into the packed arrays
        (to write a term's inputs between steps, or to read what it packed)."""
        t = self.index(name)
        is_int, offset, shape = self._slots[t][slot]
        n = len(self.names)
        size = math.prod(shape)
        if is_int:
            start = int(self.ints[2 + n + t]) + offset
            return self.ints[start : start + size].reshape(shape)
        start = int(self.ints[1 + t]) + offset
        return self.floats[start : start + size].reshape(shape)

    def segment(self, name: str) -> tuple[FloatArray, NDArray[np.int64]]:
        """The float and int segments ``(f, i)`` of term ``name`` (views): what its kernels
        take."""
        t, n = self.index(name), len(self.names)
        f = self.floats[int(self.ints[1 + t]) : int(self.ints[2 + t])]
        return f, self.ints[int(self.ints[2 + n + t]) : int(self.ints[3 + n + t])]

    def is_active(self, name: str) -> bool:
        return bool(self.ints[3 + 2 * len(self.names) + self.index(name)])

    def set_active(self, name: str, active: bool) -> None:
        """Switch term ``name`` on or off (it must have packed its data)."""
        if active and not self._slots[self.index(name)]:
            raise ValueError(f"term {name!r} has no data to act on")
        self.ints[3 + 2 * len(self.names) + self.index(name)] = int(active)
