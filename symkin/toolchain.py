"""The C toolchain: which compiler, one compile-and-cache step, and user compiler flags checked
before they reach ``make``.

:func:`build_cached` is the one way symkin compiles C for its own use (the CasADi externals of
:func:`compiled_functions`, the runtime IK solver of :mod:`symkin.codegen.ik`): a shared library in
:func:`cache_dir`, named by a tag and the hash of the source and flags, built once and reused by
later processes. A leaf: code generation, the planner, batch evaluation and the IK solver use it.

:func:`compiled_functions` writes CasADi functions with CasADi's code generator, compiles them with
:func:`build_cached` and returns ``casadi.external`` functions with the same names and signatures: an
external call runs compiled code (well under a nanosecond per SX instruction) where CasADi's SX
virtual machine interprets some 20 ns per instruction.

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


_HOST_ISA: dict = {}


def host_batch_variant(cc: str | None) -> str | None:
    """The batch-kernel variant of the machine this runs on, as the compiler sees it with
    ``-march=native``: ``"avx512"`` (avx512f + avx512dq), ``"avx2"`` (avx2 + fma) or ``"base"``;
    ``None`` when the compiler cannot tell (then every variant is built). Asked once per compiler."""
    import subprocess
    if cc is None:
        return None
    if cc not in _HOST_ISA:
        try:
            proc = subprocess.run([cc, "-march=native", "-dM", "-E", "-x", "c", os.devnull],
                                  capture_output=True, text=True, timeout=60)
            macros = set(re.findall(r"#define (__\w+__)", proc.stdout)) if proc.returncode == 0 else None
        except (OSError, subprocess.SubprocessError):
            macros = None
        if not macros or "__x86_64__" not in macros:
            _HOST_ISA[cc] = None if not macros else "base"
        elif {"__AVX512F__", "__AVX512DQ__"} <= macros:
            _HOST_ISA[cc] = "avx512"
        elif {"__AVX2__", "__FMA__"} <= macros:
            _HOST_ISA[cc] = "avx2"
        else:
            _HOST_ISA[cc] = "base"
    return _HOST_ISA[cc]


def batch_flags(cc: str | None, portable: bool) -> str:
    """``BATCH_FLAGS`` for the Makefile: empty (every variant) when ``portable`` or the host is
    unknown, else the host's variant alone (``-DSYMKIN_BATCH_ONLY_AVX2``)."""
    variant = None if portable else host_batch_variant(cc)
    return f"-DSYMKIN_BATCH_ONLY_{variant.upper()}" if variant else ""


# ---------------------------------------------------------------------------- the build cache

#: the environment variable naming a folder where built libraries are kept by the hash of their
#: sources and build command (the test suite points it into pytest's cache): an export whose sources
#: are unchanged is not compiled again. Unset: every export compiles.
BUILD_CACHE_ENV = "SYMKIN_BUILD_CACHE"


def build_key(folder, sources, command) -> str:
    """The hash of the build inputs: each source's name and bytes, the build command, the compiler's
    version line."""
    import hashlib
    import subprocess
    from pathlib import Path
    h = hashlib.sha256()
    for name in sorted(sources):
        h.update(name.encode() + b"\0" + (Path(folder) / name).read_bytes() + b"\0")
    h.update("\0".join(command).encode())
    cc = next((c.split("=", 1)[1] for c in command if c.startswith("CC=")), None)
    if cc:
        try:
            h.update(subprocess.run([cc, "--version"], capture_output=True, timeout=60).stdout.split(b"\n")[0])
        except (OSError, subprocess.SubprocessError):
            h.update(b"?")
    return h.hexdigest()


def _cache_entry(key):
    from pathlib import Path
    root = os.environ.get(BUILD_CACHE_ENV)
    return Path(root) / key[:40] if root else None


def restore_build(key, folder) -> list[str] | None:
    """Copy the cached build of ``key`` into ``folder``; the names copied, or ``None`` (no cache, a miss)."""
    entry = _cache_entry(key)
    if entry is None or not (entry / "COMPLETE").is_file():
        return None
    names = (entry / "COMPLETE").read_text().split()
    for name in names:
        shutil.copy2(entry / name, os.path.join(folder, name))
    return names


def store_build(key, folder, names) -> None:
    """Keep ``names`` of ``folder`` as the build of ``key`` (written aside, then renamed in whole;
    a failure to cache is not an error of the export)."""
    import tempfile
    entry = _cache_entry(key)
    if entry is None or entry.exists():
        return
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        tmp = tempfile.mkdtemp(dir=entry.parent, prefix=".tmp-")
        for name in names:
            shutil.copy2(os.path.join(folder, name), os.path.join(tmp, name))
        with open(os.path.join(tmp, "COMPLETE"), "w") as fh:
            fh.write("\n".join(names) + "\n")
        os.rename(tmp, entry)
    except OSError:
        shutil.rmtree(locals().get("tmp", ""), ignore_errors=True)


#: the C flags of the cached libraries (-O1: compiles several times faster than -O3 on long
#: straight-line code and runs nearly as fast)
EXTERNAL_CFLAGS = ["-O1", "-fPIC", "-shared"]


def compiled_functions(functions, tag: str) -> list:
    """``casadi.external`` versions of ``functions`` (SX Functions with distinct C-identifier names),
    from one shared library compiled once (cached on disk). ``RuntimeError`` when there is no C
    compiler or the build fails."""
    import casadi as ca
    cg = ca.CodeGenerator(f"{tag}.c", {"with_header": False, "casadi_real": "double", "verbose": False})
    for f in functions:
        cg.add(f)
    source = f"/* CasADi {ca.__version__} */\n" + cg.dump()
    lib = build_cached(source, tag, EXTERNAL_CFLAGS)
    return [ca.external(f.name(), str(lib)) for f in functions]
