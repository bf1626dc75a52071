"""``export(robot, out_dir, ...)``: write (and build) the generated code of one robot.

Steps: collect the CasADi functions (:mod:`.catalog`), render every file into memory
(:mod:`.c`, :mod:`.python_module`, :mod:`.casadi_files`, templates in ``codegen/templates/``),
write them to a temporary folder next to ``out_dir``, build the shared library there
(``make``), and only then move the files into ``out_dir``. A file already in ``out_dir``
that symkin did not write (no symkin header, not listed in a symkin ``README.md`` there)
is kept and reported.
"""
from __future__ import annotations

import copy
import fnmatch
import hashlib
import keyword
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UserError
from . import catalog
from .c import casadi_body, context_functions, render_c
from .casadi_files import render_casadi
from .operations import count_operations
from .python_module import python_context, render_python
from .render import is_own, render
from .toolchain import checked_cflags, find_compiler

TARGETS = ("c", "python", "casadi")
IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
C_KEYWORDS = set("""auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef union unsigned
void volatile while _Bool _Complex _Imaginary""".split())


@dataclass
class ExportResult:
    out_dir: Path
    written: list = field(default_factory=list)      # file names written (or replaced)
    kept: list = field(default_factory=list)         # foreign files left alone
    built: list = field(default_factory=list)        # build outputs
    build_seconds: float = 0.0
    build_skipped: str = ""                          # why nothing was built, if so
    operations: list = field(default_factory=list)   # (key, OperationCounts) of every exported function


def check_name(name: str) -> str:
    if not isinstance(name, str) or not IDENTIFIER.match(name) or name in C_KEYWORDS or keyword.iskeyword(name):
        raise UserError(f"robot name {name!r} is not a C identifier (letters, digits and _, not starting "
                        f"with a digit, not a C or Python keyword); rename the robot in its spec "
                        f"(`name:`) or pass --name")
    return name


def render_files(robot, targets=TARGETS, functions=catalog.DEFAULT_FUNCTIONS, name=None) -> dict:
    """Every generated file of the export, ``{filename: text}``, nothing written."""
    files, readme_ctx = _render(robot, targets, functions, name)
    files["README.md"] = _readme(readme_ctx, files)
    return files


def _render(robot, targets, functions, name):
    from ..version import __version__
    import casadi as ca
    name = check_name(name or robot.name)
    targets = list(targets)
    functions = list(functions)
    if not targets:
        raise UserError("--target: give at least one of c, python, casadi")
    free = ", ".join(str(s) for s in robot.free_parameters)
    if free and "ik" in functions:
        raise UserError(f"cannot export ik: parameters without a value: {free}; give them with "
                        "--param NAME=VALUE (the other functions keep them as their last input p)")
    ik = None
    if "ik" in functions:
        ik = _ik_fragments(robot, name)
        for needed in ("fk", "jacobian"):
            if needed not in functions:
                functions.insert(0, needed)
    exported = catalog.collect(robot, functions, allow_params=bool(free))
    if not exported:
        raise UserError("--functions: nothing to export")
    ctx = dict(name=name, macro=name.upper(), guard=f"SYMKIN_{name.upper()}_H", robot_name=robot.name,
               spec_hash=robot.spec_hash, symkin_version=__version__, casadi_version=ca.__version__,
               n=robot.n, joint_names=list(robot.joint_names), lower=robot.lower, upper=robot.upper,
               pool=64, targets=targets, param_names=[str(s) for s in robot.free_parameters])
    files = {}
    need_c = "c" in targets or "python" in targets      # the Python module runs the compiled C
    if need_c:
        casadi_text, sizes = casadi_body(exported, name)
        fctx = context_functions(exported, name, sizes)
        python_context(fctx, robot.n)
        cctx = dict(ctx, functions=fctx, max_out=max(f["total_out"] for f in fctx))
        files.update(render_c(cctx, casadi_text, ik=ik))
        if "python" in targets:
            files.update(render_python(cctx, ik=ik))
    if "casadi" in targets:
        files.update(render_casadi(exported, name))
    build_outputs = []
    if need_c:
        build_outputs.append(f"lib{name}.so")
        if "python" in targets:
            build_outputs.append(f"_{name}_ext.*.so")   # the suffix depends on the Python: keep the pattern
    readme_ctx = dict(ctx, build_outputs=build_outputs,
                      function_keys=[e.key for e in exported] + (["ik"] if ik else []),
                      operations=[(e.key, count_operations(e.c_function(e.key))) for e in exported])
    return files, readme_ctx


def _readme(readme_ctx, files, exclude=()):
    """README.md: what the export holds; it lists the files symkin wrote (minus kept foreign ones)."""
    listing = []
    for fname in sorted(files):
        if fname in exclude or fname == "README.md":
            continue
        digest = "" if is_own(files[fname]) else hashlib.sha256(files[fname].encode()).hexdigest()
        listing.append({"name": fname, "sha256": digest})
    ctx = dict(readme_ctx, files=listing,
               build_outputs=[b for b in readme_ctx["build_outputs"]
                              if b not in exclude and not any(fnmatch.fnmatch(x, b) for x in exclude)])
    return render("README.md.j2", "html", **ctx)


def _ik_fragments(robot, name):
    try:
        from . import ik as ik_module
    except ImportError:
        raise UserError("--functions ik: code generation for ik is not available "
                        "(symkin.codegen.ik is not installed)") from None
    if name != robot.name:            # the fragment names its library after robot.name
        robot = copy.copy(robot)
        robot.name = name
    frag = ik_module.render_ik_c(robot, f"{name}_")
    missing = {"c", "h", "py"} - set(frag)
    if missing:
        raise UserError(f"--functions ik: symkin.codegen.ik gave no {', '.join(sorted(missing))} fragment")
    return {k: str(frag[k]).rstrip("\n") for k in ("c", "h", "py")}


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _ext_suffix():
    return sysconfig.get_config_var("EXT_SUFFIX") or ".so"


def export(robot, out_dir, targets=TARGETS, functions=catalog.DEFAULT_FUNCTIONS, name=None, build=True,
           cflags=None, warn=None) -> ExportResult:
    """Render, build (when ``build`` and a C compiler and make exist) and move into ``out_dir``."""
    try:
        return _export(robot, out_dir, targets, functions, name, build, cflags, warn)
    except OSError as exc:
        raise UserError(f"--out {out_dir}: cannot write: {exc.strerror or exc}") from None


def _export(robot, out_dir, targets, functions, name, build, cflags, warn) -> ExportResult:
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
    files, readme_ctx = _render(robot, targets, functions, name)
    result = ExportResult(out_dir, operations=readme_ctx["operations"])
    owned_before = _owned_listing(out_dir)
    candidates = list(files) + ["README.md"] + [b.replace(".*.so", _ext_suffix()) for b in readme_ctx["build_outputs"]]
    foreign = [f for f in candidates if (out_dir / f).exists() and not _is_ours(out_dir / f, owned_before)]
    files["README.md"] = _readme(readme_ctx, files, exclude=foreign)
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.symkin-", dir=parent))
    try:
        for fname, text in files.items():
            with open(tmp / fname, "w", encoding="utf-8", newline="\n") as fh:
                fh.write(text)
        if build and f"{name}.c" in files:
            _build(tmp, name, "python" in targets, cflags, result)
        produced = sorted(p.name for p in tmp.iterdir() if p.is_file() and not p.name.endswith(".o"))
        for fname in produced:
            dest = out_dir / fname
            if fname in foreign or (dest.exists() and not _is_ours(dest, owned_before)):
                result.kept.append(fname)
        if not out_dir.exists() and not result.kept:
            for p in tmp.iterdir():
                if p.name.endswith(".o"):
                    p.unlink()
            os.chmod(tmp, 0o777 & ~_umask())
            os.rename(tmp, out_dir)            # one atomic step
            tmp = None
            result.written = [f for f in produced if f in files]
        else:
            out_dir.mkdir(parents=True, exist_ok=True)
            for fname in produced:
                if fname in result.kept:
                    continue
                os.replace(tmp / fname, out_dir / fname)   # each file atomically
                if fname in files:
                    result.written.append(fname)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    for fname in result.kept:
        warn(f"{out_dir / fname} exists and was not written by symkin; kept it, not overwritten")
    return result


def _build(tmp, name, python, cflags, result):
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
    if python and not (Path(sysconfig.get_paths()["include"]) / "Python.h").is_file():
        cmd.remove("python")          # no Python headers: the module falls back to ctypes
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
    result.build_seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-5:]
        raise UserError(f"building lib{name}.so failed ({' '.join(cmd[1:3])}...): " + " | ".join(tail))
    result.built = sorted(p.name for p in tmp.iterdir() if p.suffix == ".so" or p.name.endswith(_ext_suffix()))


def _owned_listing(out_dir: Path) -> set:
    """Files a previous symkin export listed in DIR/README.md (for files without a header)."""
    readme = out_dir / "README.md"
    try:
        text = readme.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return set()
    if not is_own(text):
        return set()
    return set(re.findall(r"^- `([^`]+)`", text, flags=re.M))


def _is_ours(path: Path, owned_listing: set) -> bool:
    if any(fnmatch.fnmatch(path.name, pattern) for pattern in owned_listing):
        return True
    try:
        with open(path, "rb") as fh:
            head = fh.read(200)
    except OSError:
        return False
    try:
        return is_own(head.decode("utf-8", errors="replace"))
    except UnicodeDecodeError:  # pragma: no cover
        return False
