"""Run a Python script as ``python SCRIPT`` would, in a fresh process, without paying for the imports
of NumPy, SymPy and CasADi every time.

One *zygote* per test process (``python fresh_python.py``, started on first use) imports those
third-party packages and nothing of symkin, then forks one child per script. The child is a new
process that imports symkin itself (no attribute, cache or generated module another test set up),
with the working directory, environment, ``sys.argv`` and ``sys.path`` of ``python SCRIPT`` run
there; its stdout and stderr (the C libraries' output too: the file descriptors are redirected) go to
a file, and its exit status is the one ``python SCRIPT`` gives: 0, the ``SystemExit`` code, or 1 with
the traceback on stderr for an uncaught exception. At its end it joins its threads and runs its
``atexit`` functions, as an interpreter does when it exits.

A hash seed is the zygote's: ``run(..., hash_seed=N)`` forks from a zygote started with
``PYTHONHASHSEED=N`` (one zygote per seed asked for; without one, the zygote has this process's
environment). What a fork cannot give is other interpreter flags: tests that need those (``-X``)
start ``sys.executable`` themselves.
"""
from __future__ import annotations

import atexit
import json
import os
import subprocess
import sys
import threading
from pathlib import Path

#: imported once by the zygote (each costs 0.1-0.5 s per interpreter); symkin is NOT among them
PRELOAD = ("numpy", "sympy", "casadi", "yaml", "jinja2", "scipy.linalg")

_lock = threading.Lock()
#: the zygotes by hash seed (``None``: this process's environment decides)
_zygotes: dict = {}


def run(script, cwd, env=None, timeout=300, hash_seed=None):
    """``(returncode, output)`` of ``python SCRIPT`` run in ``cwd`` with ``env`` (default: this process's
    environment) and, if given, ``PYTHONHASHSEED=hash_seed``; ``output`` is stdout and stderr as written."""
    cwd = Path(cwd)
    log = cwd / f".{Path(script).name}.out"
    env = dict(env or os.environ)
    if hash_seed is not None:
        env["PYTHONHASHSEED"] = str(int(hash_seed))
    request = json.dumps(dict(script=str(script), cwd=str(cwd), env=env, log=str(log), timeout=timeout))
    with _lock:
        zygote = _zygotes.get(hash_seed)
        if zygote is None or zygote.poll() is not None:
            zygote_env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
            if hash_seed is not None:
                zygote_env["PYTHONHASHSEED"] = str(int(hash_seed))
            zygote = _zygotes[hash_seed] = subprocess.Popen([sys.executable, __file__], stdin=subprocess.PIPE,
                                                            stdout=subprocess.PIPE, text=True, env=zygote_env)
            atexit.register(_stop, zygote)
        zygote.stdin.write(request + "\n")
        zygote.stdin.flush()
        reply = zygote.stdout.readline()
    if not reply:
        raise RuntimeError("the zygote of fresh_python died")
    code = json.loads(reply)["code"]
    if code == "timeout":
        raise TimeoutError(f"{script} ran for more than {timeout} s")
    output = log.read_text(encoding="utf-8", errors="replace") if log.exists() else ""
    return code, output


def _stop(zygote):
    """End the zygote with this process (its stdin closes, it exits) and wait for it."""
    try:
        zygote.stdin.close()
        zygote.wait(30)
    except (OSError, subprocess.TimeoutExpired):
        zygote.kill()


# ----------------------------------------------------------------------------- the zygote

def _child(req):
    import runpy
    import traceback
    fd = os.open(req["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
    sys.stdin = open(0, closefd=False)
    sys.stdout = open(1, "w", closefd=False)
    sys.stderr = open(2, "w", closefd=False)
    os.chdir(req["cwd"])
    os.environ.clear()
    os.environ.update(req["env"])
    script = req["script"]
    sys.argv = [script]
    # the script's folder first, then what site makes of PYTHONPATH and the rest (repeats removed)
    sys.path[:] = [str(Path(script).resolve().parent)] + _unique(_pythonpath(req["env"]) + _BASE_PATH)
    code = 0
    try:
        runpy.run_path(script, run_name="__main__")
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            code = exc.code or 0
        else:
            print(exc.code, file=sys.stderr)
            code = 1
    except BaseException:          # noqa: BLE001 -- what the interpreter does with an uncaught exception
        traceback.print_exc()
        code = 1
    try:                           # what the interpreter does at exit: join the threads, run atexit
        import atexit
        import threading
        try:
            threading._shutdown()
        except Exception:          # noqa: BLE001 -- as at exit: reported, the exit goes on
            traceback.print_exc()
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:      # noqa: BLE001
                pass
        os._exit(code)             # never back into the zygote's loop


#: the zygote's sys.path without its own folder and its own PYTHONPATH entries (set by _serve)
_BASE_PATH: list = []


def _pythonpath(env) -> list:
    """The ``sys.path`` entries ``PYTHONPATH`` gives in the working directory (empty: that directory)."""
    value = env.get("PYTHONPATH", "")
    return [os.path.abspath(p) if p else os.getcwd() for p in value.split(os.pathsep)] if value else []


def _unique(paths) -> list:
    """``paths`` without repeats, first places kept (as ``site`` leaves ``sys.path``)."""
    seen: set = set()
    return [p for p in paths if not (p in seen or seen.add(p))]


def _serve():
    import importlib
    import signal
    import time
    for name in PRELOAD:
        try:
            importlib.import_module(name)
        except ImportError:
            pass
    requests, replies = sys.stdin, sys.stdout
    for line in requests:
        req = json.loads(line)
        pid = os.fork()
        if pid == 0:
            _child(req)
        deadline = time.monotonic() + req["timeout"]
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                code = os.waitstatus_to_exitcode(status)
                break
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                code = "timeout"
                break
            time.sleep(0.01)
        replies.write(json.dumps(dict(code=code)) + "\n")
        replies.flush()


if __name__ == "__main__":
    own = _pythonpath(os.environ)
    rest = sys.path[1:]                 # this folder (tests/) is not on a script's path
    _BASE_PATH[:] = [p for p in rest if p not in own]
    _serve()
