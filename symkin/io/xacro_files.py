"""``.xacro`` / ``.urdf.xacro`` -> URDF text, through the ``xacro`` package (the optional extra
``symkin[xacro]``), expanded in a sandbox process (:mod:`symkin.io.xacro_child`; docs/spec.md, "xacro files").

A xacro file is a program: its ``${...}`` and ``$(eval ...)`` are Python. symkin never expands it in
its own process. The sandbox is a separate ``python -I`` process with

* an empty environment but for the variables ``xacro_env`` names (``--xacro-env NAME``): ``$(env X)``
  and ``$(optenv X)`` see nothing else;
* read access to the xacro's own folder and the package folders ``packages`` gives
  (``--xacro-package NAME=DIR``, which also resolves ``$(find NAME)``) and nothing else; no file
  writes, no processes, no sockets, no new imports (an audit hook in the child refuses them, and
  symkin refuses the robot when the xacro tried any);
* limits: :data:`CPU_SECONDS` of CPU, :data:`MEMORY_BYTES` of address space, :data:`WALL_SECONDS`
  of wall time, :data:`MAX_URDF_BYTES` of output;
* unless ``trust`` (``--trust-xacro``): ``${...}`` and ``$(eval ...)`` limited to arithmetic,
  literals, references and calls of xacro's functions (no ``_`` attributes, no ``python.type``).
"""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from ..errors import SpecError

INSTALL = "pip install 'symkin[xacro]'"
CHILD = Path(__file__).with_name("xacro_child.py")

#: CPU seconds a xacro expansion may use
CPU_SECONDS = 20
#: wall-clock seconds before the sandbox is killed
WALL_SECONDS = 60
#: address space of the sandbox process
MEMORY_BYTES = 1 << 30
#: the largest expanded URDF accepted
MAX_URDF_BYTES = 20_000_000


def is_xacro(path: str) -> bool:
    return str(path).lower().endswith(".xacro")


def xacro_to_urdf(path: str, args: dict | None = None, *, env: tuple | list = (), packages: dict | None = None,
                  trust: bool = False, cpu_seconds: float | None = None) -> str:
    """The URDF text that ``xacro path NAME:=VALUE ...`` prints, expanded in the sandbox.

    ``env``: names of environment variables the xacro may read; ``packages`` ``{name: folder}`` for
    ``$(find name)`` (and readable); ``trust``: allow any ``${}`` expression xacro itself allows.
    """
    try:
        found = importlib.util.find_spec("xacro") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise SpecError(f"{path}: reading .xacro files needs the xacro package: {INSTALL}")
    cfg, environment = sandbox_config(path, args, env, packages, trust, cpu_seconds)
    result = run_sandbox(path, cfg, environment)
    if result.get("refused"):
        raise SpecError(f"{path}: symkin's xacro sandbox refused {result['refused'][0]}; see 'xacro files' "
                        f"in docs/spec.md")
    if "error" in result:
        hint = ""
        if "environment variable" in result["error"]:
            hint = " (a xacro sees only the variables --xacro-env NAME gives it)"
        raise SpecError(f"{path}: xacro failed: {_line(result['error'])}{hint}")
    return result["urdf"]


def sandbox_config(path, args=None, env=(), packages=None, trust=False, cpu_seconds=None):
    """The sandbox's configuration (see :mod:`symkin.io.xacro_child`) and its environment."""
    real = os.path.realpath(path)
    folder = os.path.dirname(real)
    pkgs = {}
    for name, d in (packages or {}).items():
        if not os.path.isdir(d):
            raise SpecError(f"--xacro-package {name}={d}: no such folder")
        pkgs[str(name)] = os.path.realpath(d)
    environment = {}
    for name in env or ():
        if name not in os.environ:
            raise SpecError(f"--xacro-env {name}: the environment variable is not set")
        environment[name] = os.environ[name]
    cfg = {"path": real, "mappings": {str(k): str(v) for k, v in (args or {}).items()},
           "roots": [folder, *pkgs.values()], "packages": pkgs, "trust": bool(trust),
           "cpu_s": int(cpu_seconds or CPU_SECONDS), "memory_bytes": MEMORY_BYTES,
           "output_bytes": MAX_URDF_BYTES}
    return cfg, environment


def _line(text, limit=300) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit] + " ..."


def run_sandbox(path, cfg, environment) -> dict:
    """Expand in the sandbox process: its JSON answer (``urdf`` or ``error``, ``refused``)."""
    folder = cfg["roots"][0]
    cmd = [sys.executable, "-I", str(CHILD)]
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        try:
            proc = subprocess.run(cmd, input=json.dumps(cfg).encode(), stdout=out, stderr=err, cwd=folder,
                                  env=environment, timeout=WALL_SECONDS, close_fds=True)
        except subprocess.TimeoutExpired:
            raise SpecError(f"{path}: the xacro expansion took more than {WALL_SECONDS} s; stopped") from None
        except OSError as exc:
            raise SpecError(f"{path}: cannot start the xacro sandbox: {exc.strerror or exc}") from None
        rc = proc.returncode
        out.seek(0)
        data = out.read(MAX_URDF_BYTES + 1_000_000)
    import signal
    if rc < 0 and -rc in (signal.SIGXCPU, signal.SIGKILL):
        raise SpecError(f"{path}: the xacro expansion used more than {cfg['cpu_s']} s of CPU; stopped")
    if rc < 0 and -rc == signal.SIGXFSZ:
        raise SpecError(f"{path}: the expanded URDF is larger than {MAX_URDF_BYTES // 1_000_000} MB")
    try:
        result = json.loads(data.decode("utf-8"))
        if not isinstance(result, dict) or not ("urdf" in result or "error" in result):
            raise ValueError
    except (UnicodeDecodeError, ValueError):
        if rc != 0 and rc not in (1,):
            what = f"was killed by signal {-rc}" if rc < 0 else f"exited with status {rc}"
        else:
            what = "gave no result"
        raise SpecError(f"{path}: the xacro expansion {what} (over its limits of {cfg['cpu_s']} s CPU and "
                        f"{MEMORY_BYTES >> 20} MB memory?)") from None
    if "urdf" in result and not isinstance(result["urdf"], str):
        raise SpecError(f"{path}: the xacro expansion gave no URDF text")
    return result
