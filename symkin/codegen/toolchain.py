"""The C toolchain: which compiler, one compile-and-cache step, and user compiler flags checked
before they reach ``make``.

:func:`build_cached` is the one way symkin compiles C for its own use (the CasADi externals of
:mod:`.compiled`, the runtime IK solver of :mod:`.ik`): a shared library in :func:`cache_dir`, named
by a tag and the hash of the source and flags, built once and reused by later processes.

``--cflags`` is split into tokens and each must be on the allow-list of :func:`flag_problem`:
optimisation (``-O2``, ``-Ofast``), target (``-march=native``, ``-mtune=``, ``-mavx2``), code generation
``-f<option>`` (not ``-fplugin``, ``-fprofile-*``, ``-fdump-*``, ``-fuse-ld`` and the other options that
load, run or write files), ``-D``/``-U`` macros, ``-W<warning>`` (not ``-Wl,``/``-Wa,``/``-Wp,``, which
pass options on to other programs), ``-g``, ``-std=``, ``-pipe``. Everything else -- ``-B<dir>`` (run
programs from ``dir``), ``-wrapper``, ``-specs=``, ``@file``, ``-o``, ``-I``/``-L`` paths, shell syntax -- is
refused: ``make`` hands ``CFLAGS`` to the shell and the compiler driver, and a flag must not be able to
run or read anything the user did not mean to.
"""
from __future__ import annotations

import hashlib
import os
import re
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

_VALUE = r"[A-Za-z0-9_.+,-]+"
_ALLOWED = [
    re.compile(r"-O(?:[0-3sgz]|fast)?"),
    re.compile(r"-m(?:arch|tune|cpu|fpu|float-abi|abi)=" + _VALUE),
    re.compile(r"-m(?:no-)?[a-z0-9][a-z0-9.-]*"),
    re.compile(r"-f(?:no-)?[A-Za-z0-9][A-Za-z0-9-]*(?:=" + _VALUE + ")?"),
    re.compile(r"-[DU][A-Za-z_][A-Za-z0-9_]*(?:=[A-Za-z0-9_.+-]*)?"),
    re.compile(r"-W(?:no-)?[a-z0-9][a-z0-9=-]*"),
    re.compile(r"-g(?:[0-3]|gdb|dwarf(?:-[2-5])?)?"),
    re.compile(r"-std=(?:c|gnu)(?:89|90|99|9x|11|1x|17|18|2x|23)"),
    re.compile(r"-pipe"),
]
#: ``-f`` options that load plugins, run or choose programs, or read or write files
_F_DENIED = ("plugin", "profile", "auto-profile", "dump", "save-optimization-record", "stack-usage",
             "callgraph-info", "debug-prefix-map", "file-prefix-map", "macro-prefix-map", "use-ld", "ld-path",
             "coverage", "opt-info", "record-gcc-switches", "diagnostics-format", "lto-wrapper", "wrapper",
             "specs", "sanitize-coverage", "instrument-functions-exclude-file-list")


def find_compiler() -> str | None:
    """``$CC`` when it is an executable, else the first of cc, gcc, clang on ``PATH``."""
    for cc in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cc and shutil.which(cc):
            return cc
    return None


def cache_dir() -> Path:
    """Where compiled libraries are kept: ``$SYMKIN_CACHE``, default ``~/.cache/symkin``."""
    return Path(os.environ.get("SYMKIN_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "symkin"))


def build_cached(source: str, tag: str, flags) -> Path:
    """The shared library of the C ``source`` compiled with ``flags`` (and ``-lm``): built once into
    :func:`cache_dir` as ``<tag>_<hash>.so`` (the hash of the source and the flags), then reused.

    ``RuntimeError`` when there is no C compiler or the build fails (the compiler's message ends it).
    The library appears at its final name only when complete (written beside it, then renamed),
    so processes that build the same library at once never load half of one.
    """
    cc = find_compiler()
    if cc is None:
        raise RuntimeError("compiling needs a C compiler (cc, gcc or clang on PATH, or $CC)")
    flags = list(flags)
    digest = hashlib.sha256((source + " ".join(flags)).encode()).hexdigest()[:20]
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    lib = d / f"{tag}_{digest}.so"
    if not lib.is_file():
        with tempfile.TemporaryDirectory(dir=d) as tmp:
            src = Path(tmp) / f"{tag}.c"
            src.write_text(source, encoding="utf-8")
            out = Path(tmp) / "lib.so"
            proc = subprocess.run([cc, *flags, "-o", str(out), str(src), "-lm"], capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"compiling {tag} failed:\n{proc.stderr[-2000:]}")
            os.replace(out, lib)
    return lib


def flag_problem(token: str) -> str | None:
    """Why ``token`` is not accepted as a compiler flag (``None``: it is)."""
    if not any(p.fullmatch(token) for p in _ALLOWED):
        return (f"{token!r} is not a compiler flag symkin accepts (accepted: -O*, -march=/-mtune=/-m<feature>, "
                f"-f<option>, -D/-U<macro>, -W<warning>, -g*, -std=, -pipe)")
    if token.startswith("-f"):
        name = token[2:].split("=", 1)[0]
        name = name[3:] if name.startswith("no-") else name
        if name.startswith(_F_DENIED):
            return f"{token!r} is not accepted: -f{name} loads, runs or writes other files"
    return None


def checked_cflags(text: str) -> list[str]:
    """``"-O2 -march=native"`` -> ``["-O2", "-march=native"]``; ``ValueError`` for anything else."""
    try:
        tokens = shlex.split(text)
    except ValueError as exc:
        raise ValueError(f"cannot split {text!r}: {exc}") from None
    for t in tokens:
        problem = flag_problem(t)
        if problem:
            raise ValueError(problem)
    return tokens
