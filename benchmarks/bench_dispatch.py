"""How a compiled Newton loop can call "the system's residual": the options, timed (not a test).

A toy loop (three residual evaluations of a 91-vector and a correction each) is written to a
temporary package and called from Python in two fresh processes (the first compiles and
fills numba's cache, the second shows whether it is loaded from it). Printed per option: the
time per call from Python (us, best of 5 x 20000 calls) and whether the second process found
it in the cache. The options:

- ``direct``: the loop calls one residual by name (what a hand-written loop per system does);
- ``dispatcher_arg``: the residual's dispatcher passed from Python as an argument;
- ``function_type``: a first-class function argument with an explicit ``FunctionType``
  signature (numba's "first-class functions"), the residual's dispatcher passed from Python;
- ``entry_passes_dispatcher``: a cached entry point that passes the residual's dispatcher to
  the generic loop inside numba;
- ``overload_stub``: the loop calls a stub that ``numba.extending.overload`` implements
  (selected by the argument types only: one implementation per signature);
- ``template_copy``: `solver.newmark.compiled_newton`'s mechanism, the loop's code object
  copied with globals that name the residual and compiled under a name of its own;
- ``unrolled_sum``: the loop over a residual that sums three term kernels with
  ``literal_unroll`` over a tuple of dispatchers, against ``handwritten_sum`` (the three
  calls written out, what a generated dispatcher holds).

Usage: ``.venv/bin/python benchmarks/bench_dispatch.py``.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

TOY = """
import types as pytypes
import numba
from numba import literal_unroll, types
from numba.extending import overload

JIT = dict(cache=True, nogil=True)
ARR, IARR = types.float64[::1], types.int64[::1]
RES_SIG = types.void(ARR, IARR, ARR, ARR)


@numba.njit(RES_SIG, **JIT)
def residual(f, i, q, r):
    for k in range(r.shape[0]):
        r[k] = f[k] * q[k] - 1.0


@numba.njit(**JIT)
def term_a(f, i, q, r):
    for k in range(r.shape[0]):
        r[k] += f[k] * q[k]


@numba.njit(**JIT)
def term_b(f, i, q, r):
    for k in range(r.shape[0]):
        r[k] -= 0.5


@numba.njit(**JIT)
def term_c(f, i, q, r):
    r[0] -= 0.5


TERMS = (term_a, term_b, term_c)


@numba.njit(**JIT)
def unrolled_residual(f, i, q, r):
    for k in range(r.shape[0]):
        r[k] = 0.0
    for kernel in literal_unroll(TERMS):
        kernel(f, i, q, r)


@numba.njit(**JIT)
def handwritten_residual(f, i, q, r):
    for k in range(r.shape[0]):
        r[k] = 0.0
    term_a(f, i, q, r)
    term_b(f, i, q, r)
    term_c(f, i, q, r)


def stub(f, i, q, r):
    raise NotImplementedError


@overload(stub, jit_options=JIT)
def _stub_impl(f, i, q, r):
    def impl(f, i, q, r):
        residual(f, i, q, r)
    return impl


@numba.njit(**JIT)
def direct(f, i, q, r):
    s = 0.0
    for it in range(3):
        residual(f, i, q, r)
        for k in range(r.shape[0]):
            q[k] -= 0.1 * r[k]
            s += r[k]
    return s


@numba.njit(**JIT)
def dispatcher_arg(residual_fn, f, i, q, r):
    s = 0.0
    for it in range(3):
        residual_fn(f, i, q, r)
        for k in range(r.shape[0]):
            q[k] -= 0.1 * r[k]
            s += r[k]
    return s


@numba.njit(types.float64(types.FunctionType(RES_SIG), ARR, IARR, ARR, ARR), **JIT)
def function_type(residual_fn, f, i, q, r):
    s = 0.0
    for it in range(3):
        residual_fn(f, i, q, r)
        for k in range(r.shape[0]):
            q[k] -= 0.1 * r[k]
            s += r[k]
    return s


@numba.njit(**JIT)
def entry_passes_dispatcher(f, i, q, r):
    return dispatcher_arg(residual, f, i, q, r)


@numba.njit(**JIT)
def overload_stub(f, i, q, r):
    s = 0.0
    for it in range(3):
        stub(f, i, q, r)
        for k in range(r.shape[0]):
            q[k] -= 0.1 * r[k]
            s += r[k]
    return s


def system_residual(f, i, q, r):
    raise NotImplementedError


def _template(f, i, q, r):
    s = 0.0
    for it in range(3):
        system_residual(f, i, q, r)
        for k in range(r.shape[0]):
            q[k] -= 0.1 * r[k]
            s += r[k]
    return s


def _copy(name, bound):
    namespace = dict(globals(), system_residual=bound)
    fn = pytypes.FunctionType(_template.__code__, namespace, name)
    fn.__qualname__ = name
    return numba.njit(**JIT)(fn)


template_copy = _copy("template_copy", residual)
unrolled_sum = _copy("unrolled_sum", unrolled_residual)
handwritten_sum = _copy("handwritten_sum", handwritten_residual)
"""

RUN = """
import sys, time, warnings
import numpy as np
warnings.simplefilter("ignore")
sys.path.insert(0, {root!r})
import toy
n = 91
f, i, q, r = np.ones(n), np.zeros(3, dtype=np.int64), np.zeros(n), np.zeros(n)
cases = {{
    "direct": (toy.direct, (f, i, q, r)),
    "dispatcher_arg": (toy.dispatcher_arg, (toy.residual, f, i, q, r)),
    "function_type": (toy.function_type, (toy.residual, f, i, q, r)),
    "entry_passes_dispatcher": (toy.entry_passes_dispatcher, (f, i, q, r)),
    "overload_stub": (toy.overload_stub, (f, i, q, r)),
    "template_copy": (toy.template_copy, (f, i, q, r)),
    "unrolled_sum": (toy.unrolled_sum, (f, i, q, r)),
    "handwritten_sum": (toy.handwritten_sum, (f, i, q, r)),
}}
for name, (fn, args) in cases.items():
    fn(*args)
    best = 1e9
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(20000):
            fn(*args)
        best = min(best, (time.perf_counter() - start) / 20000)
    hits = sum(fn.stats.cache_hits.values())
    print(f"{{name}} {{1e6 * best:.3f}} {{hits}}")
"""


def main() -> None:
    with tempfile.TemporaryDirectory() as root:
        Path(root, "toy.py").write_text(textwrap.dedent(TOY))
        runs = []
        for _ in range(2):
            done = subprocess.run(
                [sys.executable, "-c", RUN.format(root=root)],
                capture_output=True,
                text=True,
                check=True,
            )
            runs.append([line.split() for line in done.stdout.splitlines()])
    print(f"{'option':>24} {'us per call':>12} {'cached in a 2nd process':>24}")
    for (name, _, _), (_, us, hits) in zip(runs[0], runs[1], strict=True):
        print(f"{name:>24} {float(us):12.3f} {'yes' if int(hits) else 'no':>24}")


if __name__ == "__main__":
    main()
