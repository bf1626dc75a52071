"""CasADi functions compiled to C once and loaded back as CasADi ``external`` functions.

:func:`compiled_functions` writes the functions with CasADi's code generator, compiles them into a
shared library in the cache directory (``$SYMKIN_CACHE``, default ``~/.cache/symkin``, under
``compiled/``; the file name carries the hash of the source and flags, so a library is built once
and reused by later processes), and returns ``casadi.external`` functions with the same names and
signatures. An external call runs compiled code (well under a nanosecond per SX instruction)
where CasADi's SX virtual machine interprets some 20 ns per instruction.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from . import toolchain

#: the C flags of the cached libraries (-O1: compiles several times faster than -O3 on long
#: straight-line code and runs nearly as fast)
CFLAGS = ["-O1", "-fPIC", "-shared"]


def cache_dir() -> Path:
    root = os.environ.get("SYMKIN_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "symkin")
    return Path(root) / "compiled"


def compiled_functions(functions, tag: str) -> list:
    """``casadi.external`` versions of ``functions`` (SX Functions with distinct C-identifier names),
    from one shared library compiled once (cached on disk). ``RuntimeError`` when there is no C
    compiler or the build fails."""
    cc = toolchain.find_compiler()
    if cc is None:
        raise RuntimeError("compiling needs a C compiler (cc, gcc or clang on PATH, or $CC)")
    cg = ca.CodeGenerator(f"{tag}.c", {"with_header": False, "casadi_real": "double", "verbose": False})
    for f in functions:
        cg.add(f)
    text = cg.dump()
    digest = hashlib.sha256((text + " ".join(CFLAGS) + ca.__version__).encode()).hexdigest()[:20]
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    lib = d / f"{tag}_{digest}.so"
    if not lib.is_file():
        with tempfile.TemporaryDirectory(dir=d) as tmp:
            src = Path(tmp) / f"{tag}.c"
            src.write_text(text, encoding="utf-8")
            out = Path(tmp) / "lib.so"
            proc = subprocess.run([cc, *CFLAGS, "-o", str(out), str(src), "-lm"], capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"compiling {tag} failed:\n{proc.stderr[-2000:]}")
            os.replace(out, lib)
    return [ca.external(f.name(), str(lib)) for f in functions]
