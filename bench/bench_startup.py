"""Start-up time of the command line and the package (no test times this: see tests/test_setup.py
for what must not be imported).

    python bench/bench_startup.py [--repeat 10]

Best wall time of ``symkin --help``, ``symkin robots`` (the console script's way: ``python -m
symkin``) and ``python -c "import symkin"`` over ``--repeat`` runs, next to a bare ``python -c pass``
(the interpreter's own start-up, the floor), and ``import sympy``, ``import casadi`` for scale.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time

CASES = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "symkin --help": [sys.executable, "-m", "symkin", "--help"],
    "symkin robots": [sys.executable, "-m", "symkin", "robots"],
    "import symkin": [sys.executable, "-c", "import symkin"],
    "import sympy": [sys.executable, "-c", "import sympy"],
    "import casadi": [sys.executable, "-c", "import casadi"],
}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=10)
    args = p.parse_args(argv)
    for label, cmd in CASES.items():
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=True)
            best = min(best, time.perf_counter() - t0)
        print(f"{label:<16} {best * 1e3:8.1f} ms")


if __name__ == "__main__":
    main()
