"""Numba JIT options shared by every kernel in `solver/` (use as ``@numba.njit(**JIT)``)."""

from typing import Any

# Annotated as dict[str, Any] so that mypy accepts ``numba.njit(**JIT)``.
JIT: dict[str, Any] = dict(cache=True, nogil=True, fastmath=False)
