"""Session-wide test settings.

* Exports share their builds: ``SYMKIN_BUILD_CACHE`` points into pytest's cache (``.pytest_cache``),
  so an export whose sources, build command and compiler are those of an earlier one (in this run or
  an earlier run) copies that build instead of compiling again (symkin/toolchain.py). A test
  that needs a fresh compile changes its sources, flags or compiler, which changes the key.
"""
from __future__ import annotations

import os
import tempfile


def pytest_configure(config):
    if os.environ.get("SYMKIN_BUILD_CACHE"):
        return
    cache = getattr(config, "cache", None)
    folder = cache.mkdir("symkin-builds") if cache is not None else tempfile.mkdtemp(prefix="symkin-builds-")
    os.environ["SYMKIN_BUILD_CACHE"] = str(folder)
