"""The C toolchain: which compiler, one compile-and-cache step, and user compiler flags checked
before they reach ``make``.

:func:`cached_build` is the one build step: a command (the compiler, or ``make`` in an export's folder)
run over its sources once per key -- the hash of the sources, the command, the compiler's version and the
environment variables that ``make`` and the compiler read (:data:`BUILD_ENVIRONMENT`: ``CFLAGS``, ...) --
its outputs kept in :func:`cache_dir` and copied back by later builds of the same key, in this process
or another. :func:`build_cached` is its one-file form, how symkin compiles C for its own use (the
CasADi externals of :func:`compiled_functions`, the runtime IK solver of :mod:`symkin.codegen.ik`);
``symkin export`` runs the export's ``make`` through :func:`cached_build`, so an unchanged export is
not compiled twice. A leaf: code generation, the planner, batch evaluation and the IK solver use it.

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

import contextlib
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


#: the file of a cache entry that lists its outputs
_LISTING = "BUILT"
_COMPILER_ID: dict = {}


class BuildFailed(RuntimeError):
    """A build that failed: ``str()`` is ``compiling <tag> failed:`` and the end of the compiler's
    message; :attr:`output` is the whole of it."""

    def __init__(self, tag: str, command, output: str):
        super().__init__(f"compiling {tag} failed:\n{output[-2000:]}")
        self.tag, self.command, self.output = tag, list(command), output


_PROBES: dict = {}


def start_probes(cc: str | None) -> None:
    """Ask ``cc`` its version (:func:`compiler_id`) and the host's vector variant
    (:func:`host_batch_variant`) in a background thread, while the caller renders sources: the two
    answers wait on compiler processes (some 40 ms), which then run on another core. The functions
    wait for the thread's answer instead of asking again."""
    if cc is None or cc in _PROBES or (cc in _COMPILER_ID and cc in _HOST_ISA):
        return
    import threading
    thread = threading.Thread(target=lambda: (compiler_id(cc), host_batch_variant(cc)), daemon=True,
                              name="symkin-compiler-probe")
    _PROBES[cc] = thread
    thread.start()


def _wait_probes(cc) -> None:
    import threading
    thread = _PROBES.get(cc)
    if thread is not None and thread is not threading.current_thread():
        thread.join()


def compiler_id(cc: str) -> str:
    """The first line of ``cc --version`` (asked once per compiler and process): part of every key."""
    _wait_probes(cc)
    if cc not in _COMPILER_ID:
        try:
            out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=60).stdout
            _COMPILER_ID[cc] = (out.splitlines() or ["?"])[0]
        except (OSError, subprocess.SubprocessError):
            _COMPILER_ID[cc] = "?"
    return _COMPILER_ID[cc]


#: ``make``'s options from the environment (they may hold the job server's handle: :func:`_build_setting`)
_MAKE_OPTIONS = ("MAKEFLAGS", "MFLAGS", "GNUMAKEFLAGS")
#: the environment variables a build reads besides its command line: the export Makefile's variables
#: (``make`` takes ``CFLAGS``, ``LDFLAGS``, ``AR``, ``THREADS``, ... from the environment where the command
#: line does not set them: ``CFLAGS=-O0 symkin export`` compiles at -O0), ``make``'s own, and the
#: compiler driver's search paths
BUILD_ENVIRONMENT = ("CC", "AR", "CFLAGS", "CPPFLAGS", "LDFLAGS", "LDLIBS", "THREADS", "BATCH_FLAGS", "PYTHON",
                     "PY_INCLUDE", "EXT_SUFFIX", *_MAKE_OPTIONS, "MAKEFILES", "CPATH", "C_INCLUDE_PATH",
                     "LIBRARY_PATH", "GCC_EXEC_PREFIX", "COMPILER_PATH")


def build_key(inputs: dict, command, cc: str) -> str:
    """The hash of a build: each input's name and bytes, the command, the compiler's version line and
    the :data:`BUILD_ENVIRONMENT` variables that are set (the same sources and command built under another
    ``CFLAGS`` are another build)."""
    h = hashlib.sha256()
    for name in sorted(inputs):
        data = inputs[name]
        h.update(name.encode() + b"\0" + (data.encode() if isinstance(data, str) else data) + b"\0")
    h.update("\0".join(command).encode() + b"\0" + compiler_id(cc).encode())
    for var in BUILD_ENVIRONMENT:
        if var in os.environ:
            h.update(f"\0{var}={_build_setting(var, os.environ[var])}".encode())
    return h.hexdigest()[:20]


def _build_setting(var: str, value: str) -> str:
    """``value`` as it bears on the build: ``make``'s job-server handle (``--jobserver-auth=...`` in the
    ``MAKEFLAGS`` of an export run from a recipe: another pipe or fifo on every run) left out."""
    if var in _MAKE_OPTIONS:
        return " ".join(w for w in value.split() if not w.startswith(("--jobserver-auth=", "--jobserver-fds=")))
    return value


def cached_build(folder, sources, tag: str, command, cc: str, outputs) -> tuple:
    """Run ``command`` in ``folder`` (which holds ``sources``) once per key, the one build step of symkin.

    The key (:func:`build_key`) hashes the sources' bytes, the command and the compiler; the outputs
    (``outputs``: their names, or a function of the folder giving them) are kept in
    :func:`cache_dir` as ``<tag>_<key>/``, written aside and renamed whole, so an interrupted or
    concurrent build is never half reused. Later builds of the same key copy them into ``folder``
    instead of running ``command``. Returns ``(the entry, the output names, True when reused)``, the
    entry ``None`` when the cache folder cannot be written; :class:`BuildFailed` when the command
    fails (nothing is cached)."""
    folder = Path(folder)
    entry = cache_dir() / f"{tag}_{build_key({n: (folder / n).read_bytes() for n in sources}, command, cc)}"
    names = _restore(entry, folder)
    if names is not None:
        return entry, names, True
    with _building(entry):               # a concurrent build of the same key: wait for it, then reuse it
        names = _restore(entry, folder)
        if names is not None:
            return entry, names, True
        proc = subprocess.run(list(command), cwd=folder, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildFailed(tag, command, (proc.stderr or proc.stdout).strip())
        names = sorted(outputs(folder) if callable(outputs) else outputs)
        try:
            _store(entry, folder, names)
        except OSError:                      # an unwritable cache: the build stands, uncached
            entry = None
    return entry, names, False


@contextlib.contextmanager
def _building(entry: Path):
    """Hold the lock of the build ``entry`` (``flock`` on ``.ENTRY.lock`` beside it; released when the
    process dies), so that two processes or threads building the same key at once compile it once.
    Without a writable cache folder or ``fcntl``, no lock."""
    try:
        import fcntl
        entry.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(entry.parent / f".{entry.name}.lock", os.O_RDWR | os.O_CREAT, 0o666)
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:                  # a file system without locks: build unlocked
            pass
        yield
    finally:
        os.close(fd)


def _restore(entry: Path, folder: Path):
    """The names of ``entry`` copied into ``folder`` (``folder`` is the entry: nothing copied), or
    ``None`` when there is no such entry."""
    try:
        names = (entry / _LISTING).read_text(encoding="utf-8").split()
    except OSError:
        return None
    if folder != entry:
        for name in names:
            shutil.copy2(entry / name, folder / name)
    return names


def _store(entry: Path, folder: Path, names) -> None:
    """Keep ``names`` of ``folder`` as ``entry``: copied into a folder beside it, renamed whole (a
    concurrent build that renamed first wins; the two are the same build)."""
    entry.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=entry.parent, prefix=".tmp-"))
    try:
        for name in names:
            shutil.copy2(folder / name, tmp / name)
        (tmp / _LISTING).write_text("\n".join(names) + "\n", encoding="utf-8")
        try:
            os.rename(tmp, entry)
        except OSError:
            if not (entry / _LISTING).is_file():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def build_cached(source: str, tag: str, flags) -> Path:
    """The shared library of the C ``source`` compiled with ``flags`` (and ``-lm``), built once by
    :func:`cached_build` into :func:`cache_dir` (``<tag>_<key>/<tag>.so``) and reused by later processes.

    ``RuntimeError`` when there is no C compiler or the build fails (the compiler's message ends it).
    """
    cc = find_compiler()
    if cc is None:
        raise RuntimeError("compiling needs a C compiler (cc, gcc or clang on PATH, or $CC)")
    src, lib = f"{tag}.c", f"{tag}.so"
    command = [cc, *flags, "-o", lib, src, "-lm"]
    entry = cache_dir() / f"{tag}_{build_key({src: source}, command, cc)}"
    if _restore(entry, entry) is None:
        cache_dir().mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=cache_dir(), prefix=".tmp-") as tmp:
            (Path(tmp) / src).write_bytes(source.encode())
            entry, _, _ = cached_build(tmp, [src], tag, command, cc, [lib])
        if entry is None:
            raise RuntimeError(f"compiling {tag}: cannot write the cache folder {cache_dir()}")
    return entry / lib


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
_IS_GCC: dict = {}


def host_batch_variant(cc: str | None) -> str | None:
    """The batch-kernel variant of the machine this runs on, as the compiler sees it with
    ``-march=native``: ``"avx512"`` (avx512f + avx512dq), ``"avx2"`` (avx2 + fma) or ``"base"``;
    ``None`` when the compiler cannot tell (then every variant is built). Asked once per compiler."""
    import subprocess
    if cc is None:
        return None
    _wait_probes(cc)
    if cc not in _HOST_ISA:
        try:
            proc = subprocess.run([cc, "-march=native", "-dM", "-E", "-x", "c", os.devnull],
                                  capture_output=True, text=True, timeout=60)
            macros = set(re.findall(r"#define (__\w+__)", proc.stdout)) if proc.returncode == 0 else None
        except (OSError, subprocess.SubprocessError):
            macros = None
        _IS_GCC[cc] = bool(macros) and "__GNUC__" in macros and "__clang__" not in macros
        if not macros or "__x86_64__" not in macros:
            _HOST_ISA[cc] = None if not macros else "base"
        elif {"__AVX512F__", "__AVX512DQ__"} <= macros:
            _HOST_ISA[cc] = "avx512"
        elif {"__AVX2__", "__FMA__"} <= macros:
            _HOST_ISA[cc] = "avx2"
        else:
            _HOST_ISA[cc] = "base"
    return _HOST_ISA[cc]


#: with GCC, the batch kernels' compile: no interprocedural constant propagation, and at most 200
#: alias-oracle queries (GCC's default: 1,000) when value numbering looks for an earlier load or store
#: of the same memory (see :func:`batch_flag_list`)
GCC_BATCH_FLAGS = ["-fno-ipa-cp", "--param", "sccvn-max-alias-queries-per-access=200"]


def batch_flag_list(cc: str | None, portable: bool) -> list:
    """The flags of a batch kernel's compile: the host's variant alone (``-DSYMKIN_BATCH_ONLY_AVX2``)
    unless ``portable`` or the host is unknown (then every variant); with GCC also
    :data:`GCC_BATCH_FLAGS`. ``-fno-ipa-cp``: GCC's interprocedural constant propagation specialises
    the batch driver of a one-function library (a second copy of its block loops with the inputs'
    sizes made constants), 18 % of the compile of ``--functions tau``. The query limit: for each
    load and store, value numbering asks about the stores before it one by one, across a kernel's
    straight-line code; beyond 200 queries it found next to nothing in the kernels measured (the
    Panda's ``tau``: the same assembly; other robots: the same instructions up to operand order,
    stack slots and one register move), for 23 % fewer instructions in the compile of
    ``--functions tau``. The kernels run as fast with both (docs/codegen.md)."""
    variant = host_batch_variant(cc)
    flags = [f"-DSYMKIN_BATCH_ONLY_{variant.upper()}"] if variant and not portable else []
    if _IS_GCC.get(cc):
        flags.extend(GCC_BATCH_FLAGS)
    return flags


def batch_flags(cc: str | None, portable: bool) -> str:
    """``BATCH_FLAGS`` for the Makefile: :func:`batch_flag_list` as one string."""
    return " ".join(batch_flag_list(cc, portable))


#: the C flags of the cached libraries (-O1: compiles several times faster than -O3 on long
#: straight-line code and runs nearly as fast)
EXTERNAL_CFLAGS = ["-O1", "-fPIC", "-shared"]
#: with GCC, the register allocator's simpler algorithm for a function whose conflict table would exceed
#: 1 MB (only the long straight-line functions reach that: the Panda's Hessian of ``lam^T tau`` for the
#: planner, 19,795 instructions: 5.7 -> 3.2 s of CPU alone, the planner's library 6.6-7.5 -> 4.5-6.1 s),
#: it runs within 4 %, and its results are the same to the bit (the allocator decides where values
#: live, not how they are computed)
GCC_EXTERNAL_CFLAGS = ["--param", "ira-max-conflict-table-size=1"]


def external_flag_list(cc: str | None) -> list:
    """The flags of :func:`compiled_functions`' libraries: :data:`EXTERNAL_CFLAGS`, and with GCC
    :data:`GCC_EXTERNAL_CFLAGS`."""
    host_batch_variant(cc)                     # tells GCC from clang (asked once per compiler)
    return EXTERNAL_CFLAGS + (GCC_EXTERNAL_CFLAGS if _IS_GCC.get(cc) else [])


def compiled_functions(functions, tag: str) -> list:
    """``casadi.external`` versions of ``functions`` (SX Functions with distinct C-identifier names),
    from one shared library compiled once (cached on disk). ``RuntimeError`` when there is no C
    compiler or the build fails."""
    import casadi as ca
    cg = ca.CodeGenerator(f"{tag}.c", {"with_header": False, "casadi_real": "double", "verbose": False})
    for f in functions:
        cg.add(f)
    source = f"/* CasADi {ca.__version__} */\n" + cg.dump()
    lib = build_cached(source, tag, external_flag_list(find_compiler()))
    return [ca.external(f.name(), str(lib)) for f in functions]
