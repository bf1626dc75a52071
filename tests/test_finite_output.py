"""No command prints ``inf`` or ``nan`` (issue 24): inputs that make the numbers overflow or the model
singular give one ``error:`` line (exit 2) or say so in words (``not finite``, ``infinite``).

The inputs: a two-link arm whose lengths, masses and first moments are 1e300 (every product
overflows a double: M, tau, the regressor, the frames of a drawing), and a massless arm (M = 0,
singular). Before this change ``ik`` printed ``position_error: inf m``, ``plan`` printed
``peak |tau|: [nan, nan]`` after CasADi's raw NaN warnings, and ``derive``, ``excite`` and
``identify`` stopped with an internal error (an ``OverflowError``, an ``IndexError``, a ``ValueError``).
"""
from __future__ import annotations

import re

import pytest

from helpers import run

#: ``inf``, ``-inf``, ``nan``, ``Infinity``, ``NaN`` as words (not inside "information" or "finance")
NON_FINITE = re.compile(r"(?<![A-Za-z0-9_])[-+]?(inf|infinity|nan)(?![A-Za-z0-9_])", re.IGNORECASE)

HUGE = """name: huge
convention: dh
joints:
  - {name: q1, type: revolute, a: 1e300, alpha: 0, d: 0, theta: 0, link: {mass: 1e300, com: [1e300, 0, 0], inertia: [1, 1, 1, 0, 0, 0]}}
  - {name: q2, type: revolute, a: 1e300, alpha: 0, d: 0, theta: 0, link: {mass: 1e300, com: [1e300, 0, 0], inertia: [1, 1, 1, 0, 0, 0]}}
"""
ZERO = """name: zero
convention: dh
joints:
  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0, link: {mass: 0, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}}
  - {name: q2, type: revolute, a: 1, alpha: 0, d: 0, theta: 0, link: {mass: 0, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}}
"""
DATA = ("t,q_1,q_2,qd_1,qd_2,qdd_1,qdd_2,tau_1,tau_2\n"            # with rates: no filter (no SciPy import)
        + "".join(f"{0.01 * k:.2f},{0.1 * k:.2f},{-0.05 * k:.3f},10,-5,0,0,1,2\n" for k in range(40)))
TRAJ = "t,q_1,q_2\n" + "".join(f"{0.01 * k:.2f},{0.1 * k:.2f},{-0.05 * k:.3f}\n" for k in range(40))

# (id, argv, "error" -- one error line, exit 2, nothing on stdout -- or the words that must say it)
CASES = [
    ("eval M", ["eval", "HUGE", "M", "--q", "0,0"], "error"),
    ("eval M --json", ["eval", "HUGE", "M", "--q", "0,0", "--json"], "error"),
    ("eval qdd singular", ["eval", "ZERO", "qdd", "--q", "0,0", "--qd", "0,0", "--tau", "1,1"], "error"),
    ("eval --input", ["eval", "HUGE", "M", "--input", "TRAJ", "--out", "OUT.csv"], "error"),
    ("ik", ["ik", "HUGE", "--pose", "1,0,0,0,0,0"], "error"),
    ("ik --json", ["ik", "HUGE", "--pose", "1,0,0,0,0,0", "--json"], "error"),
    ("ik --target", ["ik", "HUGE", "--target", "link2=1,0,0"], "error"),
    ("derive --dynamics --numeric", ["derive", "HUGE", "--dynamics", "--numeric", "--quiet"], "error"),
    ("derive --fk --jacobian", ["derive", "HUGE", "--fk", "--jacobian", "--quiet"], "error"),
    ("derive --base-parameters", ["derive", "HUGE", "--base-parameters", "--quiet"], "error"),
    ("draw", ["draw", "HUGE", "--q", "0,0", "--out", "OUT.png"], "error"),
    ("plan", ["plan", "HUGE", "--from", "0,0", "--to", "0.5,0.5", "--intervals", "4", "--quiet"], "error"),
    ("excite", ["excite", "HUGE", "--out", "OUT.csv", "--harmonics", "1", "--period", "2", "--rate", "20",
                "--starts", "1"], "error"),
    ("identify", ["identify", "HUGE", "DATA"], "error"),
    ("simulate", ["simulate", "HUGE", "TRAJ", "--out", "OUT.csv"], "error"),
    ("check", ["check", "HUGE", "--samples", "2"], "not finite"),
    ("check --json", ["check", "HUGE", "--samples", "2", "--json"], '"passed": false'),
    ("excite, cond infinite", ["excite", "ZERO", "--out", "KEEP.csv", "--harmonics", "1", "--period", "2",
                               "--rate", "20", "--starts", "1"], "cond(Y_b) = infinite"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("nonfinite")
    out = {}
    for key, text in (("HUGE", HUGE), ("ZERO", ZERO), ("DATA", DATA), ("TRAJ", TRAJ)):
        path = d / (key.lower() + (".yaml" if key in ("HUGE", "ZERO") else ".csv"))
        path.write_text(text)
        out[key] = str(path)
    return out


@pytest.mark.parametrize("argv, expect", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_no_command_prints_inf_or_nan(files, tmp_path, capsys, argv, expect):
    argv = [files.get(a, str(tmp_path / a) if a.startswith(("OUT", "KEEP")) else a) for a in argv]
    rc, out, err = run(capsys, *argv)
    assert not NON_FINITE.search(out) and not NON_FINITE.search(err), (out, err)
    assert "internal error" not in err and "Traceback" not in err, err
    if expect == "error":
        errors = [line for line in err.splitlines() if line.startswith("error: ")]
        assert rc == 2 and out == "" and len(errors) == 1, (rc, out, err)
        assert not [line for line in err.splitlines() if line.startswith("warning: ") and "overflow" in line], err
    else:
        assert rc in (0, 1) and expect in out, (rc, out)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith("OUT")]
