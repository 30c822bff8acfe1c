"""The force terms of the equations of motion (paper Eq. 15), one module each.

    r(q, q_dot, q_ddot, t) = f_I + f_E + f_a + f_h + C_s q_dot - Q_applied = 0

is the sum of the terms registered in `TERMS`, in that order (the packed layout and the
generated assembly follow it). A term module ``solver/terms/<name>.py`` provides:

- its **slots**: integer constants 0, 1, ... naming the arrays it keeps in the packed model,
  with their shapes and units in a comment; declared once, at the top of the module;
- ``pack(setup: TermSetup) -> dict[int, ndarray] | None``: those arrays for a model, keyed
  by slot (float64 or int64, up to 3-D, work buffers included: kernels allocate nothing);
  None when the term does not act on this model (no absorber, no point masses, ...);
- ``residual(f, i, step, q, q_dot, q_ddot, r)``: compiled (``numba.njit(**JIT)``), adds its
  part of r into ``r``; ``f, i`` are its float and int segments, read by slot with
  `solver.terms._packing.floats_1d` (and ``_2d``, ``_3d``, ``ints_1d``, ``ints_2d``), ``step``
  the inputs every term may read (time, azimuth, pitch and its rates, rotor speed: the
  ``STEP_*`` indices of `solver.terms._packing`);
- its tangent kernel, one of two kinds:

  - ``residual_tangent(f, i, step, q, q_dot, q_ddot, r, M, C, K)``: the same r, and its
    tangents ``M = dr/dq_ddot``, ``C = dr/dq_dot``, ``K = dr/dq`` added into M, C, K;
  - or, for an *element term* (``ELEMENT_TERM = True``: a force on the beam elements, like
    elastic, inertia, the absorber on its element), ``element_residual_tangent(f, i, step,
    e, q, q_dot, q_ddot, local, local_dofs, f_loc, X_loc)``: its force and tangents on
    element e's local vectors (`solver.terms._elements`), which the assembly's element loop
    sums over the element terms before it adds them into r, M, C, K.

Signs and units: ``docs/solver-conventions.md`` (r in N on force DOFs, N m on moment
DOFs). Inputs of a term that change between steps (the absorber's k_a and c_a, the applied
force) are slots of its own that `solver.system.BladeSystem` writes
(``BladeSystem.term_array``).
``tests/solver/test_terms.py`` checks every term's tangent against finite differences of its
own residual, and the residual kernel against the residual of the tangent kernel.

Adding a term: write its module, add its name to `TERMS`, run
``python -m solver.terms._codegen`` (it rewrites ``_assembly_generated.py``, the straight-line
sum the compiled Newton iterations call; a test checks it is current). Aerodynamics, say, is a
term with its own slots for its inputs (air density, advance ratio, the inflow of the step:
written between steps like the absorber's tuning) that reads the section kinematics of the
iterate from q, q_dot; inflow states that are DOFs of their own make it a global term.

Clear the numba cache (``find solver -name '*.nb[ic]' -delete``) after changing a kernel
that a kernel in another file calls (a term's kernel, and the generated sum that calls it):
numba keys each cached function on its own source file only.
"""

TERMS = (
    "elastic",
    "inertia",
    "absorber",
    "end_stops",
    "aerodynamics",
    "point_masses",
    "hinges",
    "structural_damping",
    "applied",
)
"""The registered terms, in the order they are summed (the one registration of a term)."""
