"""Numba JIT options shared by every kernel in `solver/` (use as ``@numba.njit(**JIT)``).

numba keys a cached kernel on its own source file only: a kernel that inlines or calls one
from another file (the generated sum of the force terms, the compiled Newton iterations)
would keep running the old callee after that file changed. So at first import the caches
under ``solver/`` are dropped whenever any ``solver/**/*.py`` that mentions numba (every
file with a kernel imports it) differs from the sources they were compiled from (a hash of
them in ``solver/__pycache__/numba-sources.sha1``): an edit of a kernel file costs one full
recompile, never a stale kernel; an edit of pure Python costs nothing.
"""

import hashlib
import os
from pathlib import Path
from typing import Any

# Annotated as dict[str, Any] so that mypy accepts ``numba.njit(**JIT)``.
JIT: dict[str, Any] = dict(cache=True, nogil=True, fastmath=False)
JIT_NO_REFCOUNT: dict[str, Any] = {**JIT, "_nrt": False}
"""`JIT` without numba's reference counting, for the residual kernels of the hot path: the
array views they take cost an atomic increment and decrement each (40 % of the aerodynamic
residual; benchmarks/README.md). Only for kernels that allocate nothing: one that does then
fails to compile rather than leak. (``_nrt`` is a private numba option; numba is pinned.)"""

_ROOT = Path(__file__).resolve().parent


def _sources_digest() -> str:
    digest = hashlib.sha1(usedforsecurity=False)
    for path in sorted(_ROOT.rglob("*.py")):
        source = path.read_bytes()
        if b"numba" in source:
            digest.update(str(path.relative_to(_ROOT)).encode())
            digest.update(source)
    return digest.hexdigest()


def _drop_stale_caches() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):  # caches kept elsewhere: the user's business
        return
    stamp = _ROOT / "__pycache__" / "numba-sources.sha1"
    digest = _sources_digest()
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    for pattern in ("*.nbi", "*.nbc"):
        for cached in _ROOT.rglob(pattern):
            try:
                cached.unlink()
            except OSError:
                pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only install: numba then cannot cache either
        pass


_drop_stale_caches()
