"""``export(robot, out_dir, ...)``: write (and build) the generated code of one robot.

Steps: collect the CasADi functions (:mod:`.catalog`), render every file into memory
(:mod:`.c`, :mod:`.python_module`, :mod:`.casadi_files`, templates in the top-level ``templates/``),
then, as one transaction of :mod:`symkin.output` under an exclusive lock on ``out_dir``: write
them into a temporary folder next to ``out_dir``, build the shared library there (``make``), and
only then swap the files into ``out_dir``. Ownership is the folder's ``.symkin-manifest.json``
alone: files of an earlier export of the same name that this one does not produce are removed,
a file symkin did not write (or that changed since) is kept and reported, or replaced with
``force``. Any failure leaves ``out_dir`` as it was.
"""
from __future__ import annotations

import shutil
import sys
import sysconfig
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UserError
from ..output import FolderTransaction, clean_temporaries
from ..names import check_export_name
from . import catalog
from ..quantities import link_suffix
from .batch import render_batch
from .c import PRECISIONS, SOURCE_HASH_PLACEHOLDER, casadi_body, context_functions, render_c, seal_sources
from .casadi_files import render_casadi
from .operations import count_operations
from .learning import ARRAY_TARGETS, left_out, render_array_modules
from .python_module import python_context, render_python
from .render import render
from .. import toolchain
from ..toolchain import checked_cflags, find_compiler
from ..suggest import did_you_mean

#: the default targets
TARGETS = ("c", "python", "casadi")
#: every target ``--target`` accepts: the default ones and the array-code modules for JAX and PyTorch
ALL_TARGETS = TARGETS + ARRAY_TARGETS


@dataclass
class ExportResult:
    out_dir: Path
    written: list = field(default_factory=list)      # file names written (or replaced)
    kept: list = field(default_factory=list)         # foreign files left alone
    built: list = field(default_factory=list)        # build outputs
    build_seconds: float = 0.0
    build_skipped: str = ""                          # why nothing was built, if so
    removed: list = field(default_factory=list)      # files of an earlier export that this one does not produce
    changed: list = field(default_factory=list)      # files of an earlier export, changed since: kept
    cleaned: list = field(default_factory=list)      # stale temporaries of killed exports, removed
    operations: list = field(default_factory=list)   # (key, OperationCounts) of every exported function


def check_name(name: str) -> str:
    """The prefix of the generated files and symbols: :func:`symkin.names.check_export_name`."""
    return check_export_name(name)


def render_files(robot, targets=TARGETS, functions=catalog.DEFAULT_FUNCTIONS, name=None,
                 precision="double") -> dict:
    """Every generated file of the export, ``{filename: text}``, nothing written.

    ``precision``: ``double`` (default) or ``single`` (float C for microcontrollers: the C target
    only, without ``ik``/``ik_all``; docs/codegen.md gives its accuracy)."""
    return _render(robot, targets, functions, name, precision)[0]


def _render(robot, targets, functions, name, precision="double"):
    """``(files, operations)``: the generated files and the operation counts of every exported function."""
    name = check_name(name or robot.name)
    targets = list(targets)
    functions = list(functions)
    if not targets:
        raise UserError(f"--target: give at least one of {', '.join(ALL_TARGETS)}")
    for t in targets:
        if t not in ALL_TARGETS:
            raise UserError(f"--target: unknown target {t!r}{did_you_mean(t, ALL_TARGETS)} "
                            f"(pick from {', '.join(ALL_TARGETS)})")
    native = [t for t in targets if t in TARGETS]
    if not native:       # only JAX/PyTorch modules: ik and ik_all have no array code (learning.NOT_ARRAY_CODE)
        functions = [f for f in functions if f not in ("ik", "ik_all")]
    _check_precision(precision, targets, functions)
    free = ", ".join(str(s) for s in robot.free_parameters)
    fragments = {key: _fragment(robot, name, key, free) for key in functions if key in catalog.FRAGMENTS}
    for key, texts in fragments.items():          # the functions a fragment calls join the export
        for needed in catalog.FRAGMENTS[key].needs + tuple(texts.get("needs", ())):
            if needed not in functions:
                functions.insert(0, needed)
    ik, ik_all = fragments.get("ik"), fragments.get("ik_all")
    exported = catalog.collect(robot, functions, allow_params=bool(free))
    if not exported:
        raise UserError("--functions: nothing to export")
    ctx = _context(robot, name, targets, precision)
    files = {}
    need_c = "c" in targets or "python" in targets      # the Python module runs the compiled C
    if need_c:
        cctx = _c_files(ctx, exported, files, ik, ik_all)
        if "python" in targets:
            files.update(render_python(cctx, ik=ik, ik_all=ik_all))
    if "casadi" in targets:
        files.update(render_casadi(exported, name))
    array_targets = [t for t in targets if t in ARRAY_TARGETS]
    if array_targets:
        files.update(render_array_modules(ctx, exported, array_targets))
    build_outputs = []
    if need_c:
        build_outputs.extend([f"lib{name}.so", f"lib{name}.a"])
        if "python" in targets:
            build_outputs.append(f"_{name}_ext.*.so")   # the suffix depends on the Python: keep the pattern
    operations = [(e.key, count_operations(e.c_function(e.key))) for e in exported]
    files["README.md"] = render("README.md.j2", "html", **dict(
        ctx, build_outputs=build_outputs, files=sorted(files), operations=operations,
        function_keys=[e.key for e in exported] + list(fragments)))
    return files, operations


def _context(robot, name, targets=("c",), precision="double") -> dict:
    """The template context every generated file shares."""
    from ..version import __version__
    import casadi as ca
    return dict(name=name, macro=name.upper(), guard=f"SYMKIN_{name.upper()}_H", robot_name=robot.name,
                spec_hash=robot.spec_hash, symkin_version=__version__, casadi_version=ca.__version__,
                n=robot.n, nq=robot.nq, joint_names=list(robot.joint_names), lower=robot.lower, upper=robot.upper,
                pool=64, targets=list(targets), param_names=[str(s) for s in robot.free_parameters],
                tips=list(robot.tips), tip_suffixes=[link_suffix(robot, t) for t in robot.tips],
                precision=precision, **PRECISIONS[precision])


def _c_files(ctx, exported, files, ik=None, ik_all=None, split=True) -> dict:
    """Render the C library (``NAME.h``, ``NAME.c``, ``NAME_batch.c``, ``NAME_kernels.inc``, the
    Makefile, the large functions' ``NAME_<key>.c``, ...) of ``exported`` into ``files``; the C
    context. ``split=False``: the large functions stay in ``NAME.c``."""
    name = ctx["name"]
    casadi_text, sizes, units = casadi_body(exported, name, real=ctx["real"], split=split)
    fctx = context_functions(exported, name, sizes)
    python_context(fctx, ctx["n"])
    cctx = dict(ctx, functions=fctx, max_out=max(f["total_out"] for f in fctx),
                source_hash=SOURCE_HASH_PLACEHOLDER)
    files.update(render_c(cctx, casadi_text, ik=ik, ik_all=ik_all, units=units))
    files.update(render_batch(cctx, exported))      # NAME_batch.c, NAME_kernels.inc
    cctx["source_hash"] = seal_sources(files, name)
    return cctx


def batch_library_source(robot, exported, name) -> str:
    """One C translation unit with the single-state functions and the batch entry points
    (``NAME_<key>_batch``, vector kernels, threads) of ``exported`` (:class:`~.catalog.Exported`),
    headers and kernels inlined: what :func:`symkin.toolchain.build_cached` compiles for symkin's own
    use of a batch kernel (e.g. the streamed identification's regressor).

    Its "spec hash" is the sha256 prefix of the exported CasADi functions (their serialisation), not
    of the robot's description: the code depends on the functions alone, so two descriptions of one
    kinematics (a CAD URDF and the model identified from it: the regressor does not read the inertias)
    give the same source, which :func:`~symkin.toolchain.build_cached` then compiles once."""
    import hashlib
    name = check_name(name)
    files = {}
    ctx = _context(robot, name)
    digest = hashlib.sha256()
    for e in exported:
        digest.update(e.function.serialize().encode() + b"\0")
    ctx["spec_hash"] = digest.hexdigest()[:16]
    _c_files(ctx, exported, files, split=False)
    header, kernels = files[f"{name}.h"], files[f"{name}_kernels.inc"]

    def inline(text):
        text = text.replace(f'#include "{name}_kernels.inc"', kernels)
        return text.replace(f'#include "{name}.h"', header)
    # sched_getaffinity (the batch's thread count) needs _GNU_SOURCE before any system header
    return "#define _GNU_SOURCE 1\n" + inline(files[f"{name}_batch.c"]) + "\n" + inline(files[f"{name}.c"])


def _check_precision(precision, targets, functions):
    if precision not in PRECISIONS:
        raise UserError(f"--precision: {precision!r} is not one of {', '.join(PRECISIONS)}")
    if precision == "double":
        return
    if "python" in targets:
        raise UserError("--precision single is for the C target (--target c); the Python module calls the "
                        "double-precision C")
    arrays = [t for t in targets if t in ARRAY_TARGETS]
    if arrays:
        raise UserError(f"--precision single is for the C target (--target c); the {'/'.join(arrays)} module "
                        "computes in the dtype of its inputs (float32 inputs give float32 results)")
    solvers = [f for f in functions if f in ("ik", "ik_all")]
    if solvers:
        raise UserError(f"--precision single: {', '.join(solvers)} are generated in double precision only; "
                        f"export them separately")


def _fragment(robot, name, key, free):
    """The texts of the catalog's fragment ``key`` (``ik``, ``ik_all``) for the export ``name``."""
    if free:
        raise UserError(f"cannot export {key}: parameters without a value: {free}; give them with "
                        "--param NAME=VALUE (the other functions keep them as their last input p)")
    if robot.multi_dof:
        raise UserError(f"--functions {key}: the exported IK solves chains of 1-DoF joints; " + robot.multi_dof_refusal(
            "solve it with symkin.ik(robot, {frame: pose}) (the whole-body solver, compiled by symkin itself)"))
    texts = catalog.FRAGMENTS[key].render(robot, name)
    missing = {"c", "h", "py"} - set(texts)
    if missing:
        raise UserError(f"--functions {key}: its renderer gave no {', '.join(sorted(missing))} part")
    return texts


def _ext_suffix():
    return sysconfig.get_config_var("EXT_SUFFIX") or ".so"


def export(robot, out_dir, targets=TARGETS, functions=catalog.DEFAULT_FUNCTIONS, name=None, build=True,
           cflags=None, warn=None, force=False, wait=True, precision="double", portable=False) -> ExportResult:
    """Render, build (when ``build`` and a C compiler and make exist) and swap into ``out_dir``.

    ``force`` replaces files in ``out_dir`` that symkin did not write there; ``wait=False`` fails at
    once (UserError) when another symkin process is writing to ``out_dir``, instead of waiting.
    ``portable`` builds every batch-kernel variant (AVX-512, AVX2, base) into the library instead of
    this machine's alone (see the Makefile's ``BATCH_FLAGS``).
    """
    try:
        return _export(robot, out_dir, targets, functions, name, build, cflags, warn, force, wait, precision,
                       portable)
    except OSError as exc:
        raise UserError(f"--out {out_dir}: cannot write: {exc.strerror or exc}") from None


def _export(robot, out_dir, targets, functions, name, build, cflags, warn, force, wait, precision,
            portable=False) -> ExportResult:
    warn = warn or (lambda msg: print(f"warning: {msg}", file=sys.stderr))
    name = check_name(name or robot.name)
    if cflags is not None:
        try:
            cflags = " ".join(checked_cflags(cflags))
        except ValueError as exc:
            raise UserError(f"--cflags: {exc}") from None
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"--out {out_dir}: exists and is not a folder")
    result = ExportResult(out_dir)
    if any(t in ARRAY_TARGETS for t in targets):
        for f, why in left_out(functions):
            warn(f"{f} is not in the {'/'.join(t for t in targets if t in ARRAY_TARGETS)} module: it is {why}"
                 + ("" if any(t in TARGETS for t in targets) else "; export it with --target c,python"))
    if build and any(t in ("c", "python") for t in targets):
        toolchain.start_probes(find_compiler())    # the compiler's answers come while the sources render
    with FolderTransaction(out_dir, f"export {name}", force=force, wait=wait) as tx:
        files, result.operations = _render(robot, targets, functions, name, precision)
        for fname, text in files.items():
            with open(tx.staging / fname, "w", encoding="utf-8", newline="\n") as fh:
                fh.write(text)
        if build and f"{name}.c" in files:
            _build(tx.staging, name, "python" in targets, cflags, result, portable)
        for p in tx.staging.iterdir():
            if p.name.endswith(".o"):
                p.unlink()
        outcome = tx.commit()
    result.written = [f for f in outcome.written if f in files]
    result.kept, result.removed, result.changed = outcome.kept, outcome.removed, outcome.changed
    result.cleaned = outcome.cleaned
    for fname in result.kept:
        warn(f"{out_dir / fname} exists and is not a file symkin wrote there (not recorded in .symkin-manifest.json, "
             f"or changed since); kept it, not overwritten (--force replaces it)")
    for fname in result.changed:
        warn(f"{out_dir / fname} was written by an earlier export but has changed since; kept it "
             f"(this export does not produce it; delete it if it is not needed)")
    return result


def clean(out_dir) -> list:
    """Remove the stale temporaries that killed exports left next to (or in) ``out_dir``; the
    folder's contents are not touched. Returns the paths removed."""
    try:
        return clean_temporaries(out_dir)
    except OSError as exc:
        raise UserError(f"--out {out_dir}: cannot clean: {exc.strerror or exc}") from None


def _build(tmp, name, python, cflags, result, portable=False):
    cc = find_compiler()
    make = shutil.which("make")
    if cc is None or make is None:
        result.build_skipped = "no C compiler" if cc is None else "no make"
        return
    targets = ["all"] + (["python"] if python else [])
    cmd = [make, "-s", "-j2", *targets, f"CC={cc}", f"PYTHON={sys.executable}",
           f"PY_INCLUDE={sysconfig.get_paths()['include']}", f"EXT_SUFFIX={_ext_suffix()}"]
    if cflags is not None:
        cmd.append(f"CFLAGS={cflags}")       # checked by checked_cflags: no shell syntax
    flags = toolchain.batch_flags(cc, portable)
    if flags:
        cmd.append(f"BATCH_FLAGS={flags}")   # this machine's vector kernels alone, -fno-ipa-cp (docs/codegen.md)
    if python and not (Path(sysconfig.get_paths()["include"]) / "Python.h").is_file():
        cmd.remove("python")          # no Python headers: the module falls back to ctypes
    t0 = time.perf_counter()
    sources = [p.name for p in tmp.iterdir() if p.suffix in (".c", ".h", ".inc") or p.name == "Makefile"]
    try:
        _, result.built, _ = toolchain.cached_build(tmp, sources, f"export_{name}", cmd, cc, _built)
    except toolchain.BuildFailed as exc:
        tail = exc.output.splitlines()[-5:]
        raise UserError(f"building lib{name}.so failed ({' '.join(cmd[1:3])}...): " + " | ".join(tail)) from None
    result.build_seconds = time.perf_counter() - t0


def _built(folder) -> list:
    """What ``make`` builds in an export's folder: the libraries and the extension module."""
    return [p.name for p in Path(folder).iterdir() if p.suffix in (".so", ".a") or p.name.endswith(_ext_suffix())]
