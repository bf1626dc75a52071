"""One --verbose/--quiet policy: --quiet leaves stderr empty on success, the default says ``wrote
FILE`` on stderr (never stdout), --verbose prints a progress line for every slow step; and the
residual panels of ``identify --plot``."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from helpers import run
from symkin.cli import main


@pytest.mark.parametrize("argv", [
    ["derive", "planar2r", "--fk", "--out", "{d}/fk.md"],
    ["init", "{d}/arm.yaml"],
    ["eval", "planar2r", "M", "--q", "0.1,0.2"],
])
def test_quiet_success_prints_nothing_on_stderr(capsys, tmp_path, argv):
    (tmp_path / "q").mkdir()
    (tmp_path / "n").mkdir()
    rc, out, err = run(capsys, *[a.format(d=tmp_path / "q") for a in argv], "--quiet")
    assert rc == 0 and err == ""
    argv = [a.format(d=tmp_path / "n") for a in argv]
    rc, out, err = run(capsys, *argv)
    if "--out" in argv or argv[0] == "init":             # the default: the file written is named on stderr
        path = argv[argv.index("--out") + 1] if "--out" in argv else argv[1]
        assert rc == 0 and f"wrote {path}" in err and "wrote" not in out


def test_verbose_prints_a_progress_line_per_step(capsys, tmp_path):
    rc, out, err = run(capsys, "derive", "planar2r", "--fk", "--verbose")
    assert rc == 0 and "T" in out
    lines = err.splitlines()
    assert any(ln.startswith("deriving ") and ln.endswith(" s") for ln in lines), err
    rc, out, err = run(capsys, "excite", "planar2r", "--out", str(tmp_path / "e.csv"), "--starts", "1",
                       "--harmonics", "2", "--period", "2", "--rate", "50", "--verbose")
    assert rc == 0, err
    assert any(ln.startswith("excite: optimising the excitation trajectory") and " … " in ln for ln in err.splitlines())
    assert f"wrote {tmp_path / 'e.csv'}" in err


def test_quiet_and_verbose_exclude_each_other(capsys):
    rc, _, err = run(capsys, "eval", "planar2r", "M", "--q", "0,0", "--quiet", "--verbose")
    assert rc == 2 and err.startswith("error: ") and "not allowed with" in err


def test_identify_plot_has_a_residual_panel_per_joint():
    from symkin.identification.plotting import COLOURS, fit_figure, joint_units
    import symkin
    rng = np.random.default_rng(3)
    t = np.linspace(0, 1, 50)
    measured = rng.normal(size=(50, 2))
    predicted = measured + rng.normal(scale=0.1, size=(50, 2))
    fit = SimpleNamespace(t=t, measured=measured, predicted=predicted, method="ls", cond=12.0,
                          residual_rms=np.sqrt(np.mean((predicted - measured) ** 2, axis=0)))
    units = joint_units(symkin.load("scara"))
    assert units == ["N m", "N m", "N", "N m"]                 # scara: the third joint is prismatic
    fig = fit_figure(fit, ["q1", "d3"], "demo", ["N m", "N"])
    axes = {ax.get_gid(): ax for ax in fig.axes}
    for k, unit in enumerate(["N m", "N"]):
        res = axes[f"residual_{k}"]
        assert np.allclose(res.lines[0].get_ydata(), measured[:, k] - predicted[:, k])
        assert res.lines[0].get_color() == COLOURS["residual"]
        assert f"({unit})" in res.get_ylabel() and f"({unit})" in axes[f"torque_{k}"].get_ylabel()
        assert [ln.get_color() for ln in axes[f"torque_{k}"].lines] == [COLOURS["measured"], COLOURS["predicted"]]
    assert axes["residual_1"].get_xlabel() == "t (s)"


def test_main_resets_the_policy_between_calls(capsys, tmp_path):
    assert main(["init", str(tmp_path / "a.yaml"), "--quiet"]) == 0
    assert main(["init", str(tmp_path / "b.yaml")]) == 0
    assert capsys.readouterr().err == f"wrote {tmp_path / 'b.yaml'}\n"


def test_a_slow_steps_progress_line_comes_before_wrote_and_is_dropped_when_the_command_fails(capsys, tmp_path,
                                                                                          monkeypatch):
    """In a log (stderr not a terminal) a step past a second gets its line once it ends, before the
    next stderr line (``wrote``); a command that fails later prints only its error, whatever the
    machine's speed. The clock is made slow (every reading 10 s after the last), not waited for."""
    import itertools

    from symkin.commands import derive as derive_command
    from symkin.commands import progress
    from symkin.errors import UserError
    ticks = itertools.count()
    monkeypatch.setattr(progress.time, "perf_counter", lambda: 10.0 * next(ticks))
    out = tmp_path / "fk.md"
    rc, _, err = run(capsys, "derive", "planar2r", "--fk", "--out", str(out))
    lines = err.splitlines()
    assert rc == 0 and out.exists() and len(lines) >= 2, err
    assert all(" … " in ln and ln.endswith(" s") for ln in lines[:-1]), err     # the steps' lines, then
    assert lines[-1] == f"wrote {out}"                                          # what was written

    def full_disk(*args, **kwargs):
        raise UserError("--out: cannot write: No space left on device")
    monkeypatch.setattr(derive_command, "write_atomic", full_disk)
    rc, _, err = run(capsys, "derive", "planar2r", "--fk", "--out", str(tmp_path / "again.md"))
    assert rc == 2 and err == "error: --out: cannot write: No space left on device\n", err
