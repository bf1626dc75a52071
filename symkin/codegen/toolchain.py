"""The C toolchain: which compiler, and user compiler flags checked before they reach ``make``.

``make`` hands ``CFLAGS`` to the shell in its recipes, so ``--cflags`` is split into tokens and
each must look like a compiler flag (``-O2``, ``-march=native``, ``-DNAME=1``, ``-I/opt/include``);
anything with shell syntax (``;``, ``$``, quotes, backticks, redirections) is refused.
"""
from __future__ import annotations

import os
import re
import shlex
import shutil

_FLAG = re.compile(r"-[A-Za-z0-9_+=,./:@%-]+\Z")


def find_compiler() -> str | None:
    """``$CC`` when it is an executable, else the first of cc, gcc, clang on ``PATH``."""
    for cc in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cc and shutil.which(cc):
            return cc
    return None


def checked_cflags(text: str) -> list[str]:
    """``"-O2 -march=native"`` -> ``["-O2", "-march=native"]``; ``ValueError`` for anything else."""
    try:
        tokens = shlex.split(text)
    except ValueError as exc:
        raise ValueError(f"cannot split {text!r}: {exc}") from None
    for t in tokens:
        if not _FLAG.match(t):
            raise ValueError(f"{t!r} is not a compiler flag (flags look like -O2 -march=native -DNAME=1; "
                             f"shell syntax is not allowed)")
    return tokens
