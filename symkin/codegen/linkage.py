"""Internal linkage for CasADi's generated C: only symkin's documented API leaves an object file.

CasADi's code generator defines every function it writes with external linkage: the entry
points (``NAME_cs_fk``), their metadata (``NAME_cs_fk_sparsity_in``, ``_work``, ``_checkout``,
...) and helpers (``NAME_cs_sq``): about a hundred global symbols per export, none of them part
of symkin's API. :func:`internal` makes each of them ``static``, so that ``libNAME.so``,
``libNAME.a`` and the object files export exactly the functions declared in ``NAME.h`` and two
robots' libraries (or a robot's and the user's own CasADi code) link into one program.

The wrappers that call them must live in the same translation unit (they do: ``NAME.c`` holds
CasADi's section and the wrappers; ``NAME_ik.c`` the IK step and its loop). The section that
holds the result is compiled with ``-Wunused-function`` off (see :data:`PRAGMAS`): the metadata
functions are no longer reachable and the compiler drops them.
"""
from __future__ import annotations

import re

#: a function definition at file scope, as CasADi writes it: return type, name, "(" on one line
_DEFINITION = re.compile(r"(?:const\s+)?[A-Za-z_]\w*(?:\s*\*)*\s+\**\s*[A-Za-z_]\w*\s*\(")
#: lines at column 0 that are not definitions: preprocessor, comments, braces, static items
_OTHER = re.compile(r"(#|/\*|\*|//|}|\{|static\b|extern\s+\"C\"|$)")

_LITERAL = re.compile(r"""("(?:\\.|[^"\\])*")|('(?:\\.|[^'\\])*')""")

#: the warnings to silence around CasADi's code (unused static metadata and parameters)
PRAGMAS = ('#pragma GCC diagnostic ignored "-Wunused-function"',
           '#pragma GCC diagnostic ignored "-Wunused-parameter"')


def internal(code: str) -> str:
    """``code`` (CasADi's C, ``with_header=False``) with ``static`` before every function definition
    at file scope that has external linkage.

    Raises ``ValueError`` on a line at file scope that is neither (a new construct of a later
    CasADi): better a failed export than a symbol that silently escapes.
    """
    out = []
    depth = 0
    for line in code.split("\n"):
        if depth == 0 and line and not line[0].isspace() and not _OTHER.match(line):
            if not _DEFINITION.match(line):
                raise ValueError(f"unexpected file-scope line in CasADi's generated C: {line[:80]!r}")
            line = "static " + line
        depth += _braces(line)
        out.append(line)
    return "\n".join(out)


def _braces(line: str) -> int:
    """Net ``{`` minus ``}`` of a line of C, string and character literals left out."""
    line = _LITERAL.sub('""', line)
    return line.count("{") - line.count("}")


__all__ = ["internal", "PRAGMAS"]
