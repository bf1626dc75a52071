"""CasADi functions compiled to C once and loaded back as CasADi ``external`` functions.

:func:`compiled_functions` writes the functions with CasADi's code generator, compiles them into a
shared library with :func:`symkin.codegen.toolchain.build_cached` (in ``$SYMKIN_CACHE``, default
``~/.cache/symkin``; the file name carries the hash of the source -- CasADi's version in its first
line -- and of the flags, so a library is built once and reused by later processes), and returns ``casadi.external`` functions with the same names and
signatures. An external call runs compiled code (well under a nanosecond per SX instruction)
where CasADi's SX virtual machine interprets some 20 ns per instruction.
"""
from __future__ import annotations

import casadi as ca

from . import toolchain

#: the C flags of the cached libraries (-O1: compiles several times faster than -O3 on long
#: straight-line code and runs nearly as fast)
CFLAGS = ["-O1", "-fPIC", "-shared"]


def compiled_functions(functions, tag: str) -> list:
    """``casadi.external`` versions of ``functions`` (SX Functions with distinct C-identifier names),
    from one shared library compiled once (cached on disk). ``RuntimeError`` when there is no C
    compiler or the build fails."""
    cg = ca.CodeGenerator(f"{tag}.c", {"with_header": False, "casadi_real": "double", "verbose": False})
    for f in functions:
        cg.add(f)
    source = f"/* CasADi {ca.__version__} */\n" + cg.dump()
    lib = toolchain.build_cached(source, tag, CFLAGS)
    return [ca.external(f.name(), str(lib)) for f in functions]
