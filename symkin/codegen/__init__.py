"""Code generation: ``symkin export ROBOT --out DIR [--target c,python,casadi] [--functions ...]``.

Backends, one module each; logic in Python, the shape of every file in a jinja2 template
(the top-level ``templates/*.j2``, shipped in the wheel as package data):

* :mod:`.catalog`      -- which registry functions (``robot.function(...)``) an export holds;
* :mod:`.c`            -- ``NAME.c`` (CasADi ``CodeGenerator`` + wrappers), ``NAME.h``, ``Makefile``,
                          ``CMakeLists.txt``, ``NAME_bench.c``; ``--precision single`` (float C);
* :mod:`.linkage`      -- CasADi's functions made ``static``: only the header's API is exported;
* :mod:`.precision`    -- the accuracy of a single-precision library against double;
* :mod:`.python_module` -- ``NAME.py`` (NumPy only) and ``_NAME_ext.c`` (its CPython extension);
* :mod:`.casadi_files` -- ``NAME_<key>.casadi``;
* :mod:`.export`       -- rendering, then one :mod:`symkin.output` transaction: build (``make``) in a
                          temporary folder, swap into DIR; ownership by DIR's manifest.

``python -m symkin.robots.refresh [--check]`` keeps ``generated/`` current (it loads the built-in
robots, so it lives beside them: this package never imports the loaders).

The C API, for each exported ``key`` in ``fk, jacobian_base, jacobian_space, jacobian_body, M, C,
g, tau, qdd``::

    int NAME_<key>(const double *in_1, ..., double *out);   /* matrices row-major (C order) */
    long NAME_<key>_batch(long n_states, const double *in_1, ..., double *out, int threads);
    long NAME_<key>_batch_f32(long n_states, const float *in_1, ..., float *out, int threads);

returning 0 (finite), 1 (an input or output entry NaN or infinite), -1 (bad arguments); a batch
``k + 1`` for the first such state ``k``, whatever ``threads`` (docs/codegen.md; the batch
kernels: :mod:`.batch`).

e.g. ``int NAME_fk(const double *q, double *T_world_tool)`` (16 doubles, row-major) and
``int NAME_jacobian_body(const double *q, double *J_body)`` (6 x n, row-major).

The ``ik`` hook (``--functions ...,ik``): when ``symkin.codegen.ik`` exists, export calls
``render_ik_c(robot, prefix="NAME_") -> dict(c=..., h=..., py=...)`` and

* writes ``c`` as its own translation unit ``NAME_ik.c``, compiled into ``libNAME.so`` (it may
  call ``NAME_fk`` / ``NAME_jacobian_body`` above, declared in ``NAME.h``, which it may include);
* appends ``h`` to ``NAME.h`` (inside its ``extern "C"`` block);
* appends ``py`` to the end of ``NAME.py``, where ``np`` (NumPy), ``n``, ``fk``, ``jacobian``,
  ``_as_f64(x)`` and ``_clib()`` (the ctypes handle of ``libNAME.so``, checked against the spec
  and source hashes) are defined; the fragment defines ``ik(T_target, q0=None, ...)``.

``fk`` and ``jacobian`` are added to the export when ``ik`` is requested.
"""
from . import ik, ik_all  # noqa: F401,I001  (declare the ik and ik_all fragments in the catalog)
from .catalog import DEFAULT_FUNCTIONS
from .export import TARGETS, ExportResult, render_files

__all__ = ["render_files", "ExportResult", "TARGETS", "DEFAULT_FUNCTIONS"]
# symkin.codegen.export.export(robot, out_dir, ...) writes and builds; not re-exported here so that
# the name `symkin.codegen.export` stays the module.
