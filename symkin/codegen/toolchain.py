"""Moved to :mod:`symkin.toolchain` (the compiler, flag checks, ``build_cached``, the cache folder):
a leaf shared by code generation, the planner, batch evaluation and the IK solver. This module keeps
the old name importable."""
from __future__ import annotations

from ..toolchain import (build_cached, cache_dir, checked_cflags, compiled_functions,  # noqa: F401
                         find_compiler, flag_problem)
