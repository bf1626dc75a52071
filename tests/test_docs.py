"""The docs cannot rot: every ```python block of a page runs, in order, in a fresh process.

The pages of docs/ run file by file (one process each, the blocks concatenated so later blocks
see earlier names); every page, none opted out. The index's links must resolve. Each page runs as
``python doc_script.py`` would, in a child of a fork server that has imported NumPy, SymPy and
CasADi but nothing of symkin (:mod:`fresh_python`): the page imports symkin itself.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import fresh_python

DOCS = Path(__file__).resolve().parents[1] / "docs"
BLOCK = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)
#: a page that starts with ``<!-- needs: jax -->`` (or other importable names, comma-separated) runs only
#: where those packages are installed, and is skipped with the reason otherwise (optional extras)
NEEDS = re.compile(r"\A<!-- needs: ([\w, ]+) -->")


def pages():
    out = []
    for p in sorted(DOCS.rglob("*.md")):
        rel = p.relative_to(DOCS).as_posix()
        out.append(rel)
    return out


def blocks(text):
    return [m.group(1) for m in BLOCK.finditer(text)]


def test_the_docs_exist():
    names = set(pages())
    for required in ("index.md", "conventions.md", "spec.md", "api.md", "cli.md",
                     "tutorials/planar2r.md", "tutorials/planar3r_ik.md", "tutorials/twist_exponential.md",
                     "tutorials/stanford.md", "tutorials/geared_link.md", "tutorials/panda.md", "tutorials/own_arm.md",
                     "tutorials/whole_robot.md", "identification.md",
                     "tutorials/identify_your_arm.md", "constraints.md", "tutorials/fourbar.md", "tutorials/delta.md",
                     "tutorials/learn_residual_dynamics.md"):
        assert required in names, required


def test_block_extraction():
    text = "a\n```python\nx = 1\n```\nb\n```text\nno\n```\n```python\ny = x\n```\n"
    assert blocks(text) == ["x = 1\n", "y = x\n"]


@pytest.mark.parametrize("page", pages())
def test_code_blocks_run(page, tmp_path):
    text = (DOCS / page).read_text(encoding="utf-8")
    needs = NEEDS.match(text)
    if needs:
        import importlib.util
        missing = [m.strip() for m in needs.group(1).split(",") if importlib.util.find_spec(m.strip()) is None]
        if missing:
            pytest.skip(f"{page} needs {', '.join(missing)} (not installed)")
    code = blocks(text)
    if not code:
        pytest.skip(f"{page} has no python blocks")
    script = "\n".join(f"# --- block {k + 1}\n{b}" for k, b in enumerate(code))
    (tmp_path / "doc_script.py").write_text(script, encoding="utf-8")
    rc, output = fresh_python.run(tmp_path / "doc_script.py", tmp_path, env=_env())
    assert rc == 0, f"{page}:\n{output[-3000:]}"


def _env():
    import os
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    return env


def test_index_links_resolve():
    text = (DOCS / "index.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)#]+\.md)\)", text)
    assert len(links) >= 10
    for link in links:
        assert (DOCS / link).is_file(), link
