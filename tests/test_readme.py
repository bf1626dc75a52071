"""The README's "A taste" runs as written: every shell line, in order, in a fresh temporary folder
(so the files a line names were made by an earlier line: ``my_arm.yaml`` by ``symkin init``,
``measured.csv`` by ``symkin simulate``), exit 0, and nothing on stderr but ``wrote ...``,
``warning: ...`` and progress lines.

The lines run in-process (``symkin.cli.main``), with the build cache of tests/conftest.py, so the
two panda exports reuse the C builds of earlier runs.
"""
from __future__ import annotations

import re
import shlex
from pathlib import Path

from symkin.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
#: what a command may say on stderr besides an error: it wrote a file, a warning, a progress line
#: (a progress line: ``deriving M(q) … 4.1 s``, ``excite: optimising ... … 10.7 s``; export's ``NAME: wrote N files``)
QUIET = re.compile(r"^(wrote |\w+: wrote \d+ files |warning: |\S+: \d+ samples of tau |plan: IPOPT iteration "
                   r"|plan: \w+ in \d+ IPOPT |\w[\w ]*(: [^…]+)? … [\d.]+ s$)")


def taste_lines():
    text = README.read_text(encoding="utf-8")
    section = text.split("## A taste", 1)[1]
    block = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    out = []
    for line in block.splitlines():
        words = shlex.split(line, comments=True)
        if words:
            out.append(words)
    return out


def test_readme_lines_are_symkin_commands():
    lines = taste_lines()
    assert len(lines) >= 15 and all(w[0] == "symkin" for w in lines)
    outs = [w[w.index("--out") + 1] for w in lines if "--out" in w and w[1] != "export"]
    assert len(outs) == len(set(outs)), f"two README lines write the same file: {outs}"


def test_readme_taste_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for words in taste_lines():
        rc = main(words[1:])
        out = capsys.readouterr()
        line = " ".join(words)
        assert rc == 0, f"{line}: exit {rc}\n{out.err}"
        noisy = [ln for ln in out.err.splitlines() if ln.strip() and not QUIET.match(ln)]
        assert not noisy, f"{line}: stderr has more than wrote/warning/progress lines:\n" + "\n".join(noisy[:10])
    for name in ("planar2r.tex", "my_arm.yaml", "plan.csv", "plan.png", "traj.csv", "measured.csv",
                 "ur5_identified.yaml", "build/panda"):
        assert (tmp_path / name).exists(), name
