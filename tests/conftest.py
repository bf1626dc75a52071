"""Session-wide test settings.

* Builds are shared: ``SYMKIN_CACHE`` (symkin's one cache folder, :func:`symkin.toolchain.cache_dir`)
  points into pytest's cache (``.pytest_cache``), so an export, a CasADi external, a compiled IK
  solver or a test's own ``make`` (``helpers.cached_make``) whose sources, build command and compiler
  are those of an earlier build (in this run or an earlier run) copies that build instead of compiling
  again (:func:`symkin.toolchain.cached_build`).
  A test that needs a fresh compile changes its sources, flags or compiler, which changes the key,
  or points ``SYMKIN_CACHE`` at a folder of its own.
* JAX's compiled programs are shared the same way: JAX's persistent compilation cache
  (``JAX_COMPILATION_CACHE_DIR``, every compile however short) is a folder beside it in pytest's cache, so
  a JAX test (or a subprocess it starts) whose operations were compiled in an earlier run, or by the other
  pytest-xdist worker, reads them back instead of compiling them again (JAX keys an entry by the program,
  the compile options, the backend and the jax/jaxlib versions). JAX reports a program read back as a
  compile all the same (its ``backend_compile_duration`` event times the compile-or-read), so a test that
  counts compiles counts the same with the cache warm or cold.
* Bytecode is cached even where ``PYTHONDONTWRITEBYTECODE`` is set (some machines set it for every
  process): without the caches, each test process rewrites and compiles every test module again
  (11 s of CPU per pytest-xdist worker, 3 s with them), and every subprocess that imports symkin
  compiles its modules again. The caches are the usual ``__pycache__`` folders, which git ignores.
* NumPy's OpenBLAS runs one thread per process (``OPENBLAS_NUM_THREADS=1`` unless the environment
  sets it; read when OpenBLAS loads, and no NumPy is loaded before this file; subprocesses inherit it).
  The tests already fill every core with pytest-xdist workers, and each BLAS/LAPACK call of a
  multi-threaded OpenBLAS then has its threads spin-wait for a core: 50 SVDs of a 1400 x 70 regressor
  take 1.4 CPU-s instead of 0.07, ``tests/test_identification_base.py`` 11.1 CPU-s instead of 6.5.
  The computations are the same; which tests run and what they check does not change.
* Python's cyclic garbage collector examines the whole heap less often: a full (generation-2)
  collection is considered after 100 collections of generation 1 instead of 10
  (``gc.set_threshold(700, 10, 100)``; the young generations, where cycles mostly die, are collected as
  before). A pytest-xdist worker's heap grows to 0.5-1.5 million objects (SymPy, CasADi, JAX and
  PyTorch and the tests' module fixtures), and each full collection walks all of them: 37 of them took
  10 CPU-s of a whole run. At the end of the run a worker collects once and freezes what is left
  (``gc.freeze()``) before pytest's own five collections that look for unraisable exceptions (those
  then walk only what the finalizers of that first collection left; 6.4 CPU-s before). The garbage of
  the run and its finalizers' exceptions are found all the same (the session's fixtures are torn down
  before); what runs and what it checks does not change.
"""
from __future__ import annotations

import gc
import os
import sys
import tempfile

import pytest

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
gc.set_threshold(700, 10, 100)

if os.environ.pop("PYTHONDONTWRITEBYTECODE", None) is not None:
    sys.dont_write_bytecode = False


#: how many tests this run deselected (``-k``, ``-m``, ``--deselect``): a run that deselected none and ran
#: the default paths has collected every test (``test_setup`` compares that count with a fresh venv's)
DESELECTED = pytest.StashKey[int]()


def pytest_deselected(items):
    config = items[0].config if items else None
    if config is not None:
        config.stash[DESELECTED] = config.stash.get(DESELECTED, 0) + len(items)


def _cache_folder(config, name):
    cache = getattr(config, "cache", None)
    return str(cache.mkdir(name) if cache is not None else tempfile.mkdtemp(prefix=f"{name}-"))


def pytest_configure(config):
    if not os.environ.get("JAX_COMPILATION_CACHE_DIR"):      # read by JAX when it is imported
        os.environ["JAX_COMPILATION_CACHE_DIR"] = _cache_folder(config, "jax-cache")
        os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
        os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "-1")
    if not os.environ.get("SYMKIN_CACHE"):
        os.environ["SYMKIN_CACHE"] = _cache_folder(config, "symkin-cache")


def pytest_sessionfinish(session):
    """One full collection, then the survivors frozen (see the module docstring): pytest's own collections
    at its cleanup, which report the finalizers' unraisable exceptions, then walk only what is new."""
    gc.collect()
    gc.freeze()
