"""symkin.escaping: every target language reads the escaped text back as the original (literals) or
as plain one-line text (comments, documents).

Oracles, all independent of the implementation: Python's own parser (``ast.literal_eval``, a
compiled docstring), a C compiler (the literals printed byte by byte by a compiled program; the
comments between tokens of a program built with ``-trigraphs -Werror``), a CommonMark renderer
(markdown-it-py: the HTML of the escaped text must be the HTML-escaped text itself, nothing else),
and pdflatex (the escaped text must compile). Random strings come from hypothesis, seeded.
"""
from __future__ import annotations

import ast
import html
import shutil
import subprocess

import pytest
from hypothesis import given, settings, strategies as st

from symkin.escaping import (c_comment, c_string, latex_text, markdown_code, markdown_text, py_doc, py_string,
                             visible)

#: names a URDF (or a Python user) can give a joint: markup, code, comment ends, every line break
HOSTILE = [
    "panda_joint1",
    "j1 */ int evil; /* \"\\\") ??/ #",
    "j2\nimport os; os.system('touch PWNED') \u95a2",
    "a\n- `*`",
    "<img src=x onerror=alert(1)> <script>alert(2)</script>",
    "line\u2028sep\u2029para\x85nel\x0bvt\x0cff\rcr\ttab",
    "emoji \U0001F600 astral \U00010348",
    "bidi \u202e override \u200d zwj",
    "``code`` and `tick",
    "# heading", "- item", "+ item", "1. ordered", "2) ordered", "> quote", "===", "---",
    "[link](http://x) ![img](y) <http://z> &amp; &lt; &#65;",
    "$x^2$ \\(a\\) \\input{x} 100% #_{}~^",
    "trailing backslash\\",
    "| table | cell |",
    "*emph* _em_ **strong** ~~strike~~",
    "",
    " leading and trailing ",
    "   ",
    "\x00nul\x1besc\x7fdel",
    '"""; import os; """',
]
SETTINGS = settings(max_examples=200, deadline=None, derandomize=True)
TEXT = st.text(max_size=40)


# ---------------------------------------------------------------------------- Python


@pytest.mark.parametrize("s", HOSTILE)
def test_py_string_is_an_ascii_literal_of_exactly_the_text(s):
    lit = py_string(s)
    assert lit.isascii() and ast.literal_eval(lit) == s


@SETTINGS
@given(TEXT)
def test_py_string_round_trips_any_text(s):
    assert ast.literal_eval(py_string(s)) == s


def _docstring(body: str) -> str:
    namespace = {}
    exec(compile(f'def f():\n    """{body}"""\n', "<doc>", "exec"), namespace)
    return namespace["f"].__doc__


@pytest.mark.parametrize("s", HOSTILE)
def test_py_doc_gives_the_text_back_as_the_docstring(s):
    assert _docstring(py_doc(s)) == s


@SETTINGS
@given(TEXT)
def test_py_doc_round_trips_any_text(s):
    assert _docstring(py_doc(s)) == s


# ---------------------------------------------------------------------------- C

C_PROGRAM = r"""
#include <stdio.h>
%(literals)s
int main(void) {
  int k;
  size_t i;
  const unsigned char *all[] = { %(names)s };
  const size_t sizes[] = { %(sizes)s };
  for (k = 0; k < %(count)d; ++k) {
    for (i = 0; i < sizes[k]; ++i) printf("%%02x", all[k][i]);
    printf("\n");
  }
  return 0 %(comments)s;
}
"""


def test_c_literals_and_comments_compile_and_hold_the_text(tmp_path):
    """Every literal holds exactly the UTF-8 bytes of the name (read back by the compiled program),
    and every comment sits between two tokens of ``return 0 ... ;`` without changing the program."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    names = HOSTILE + ["\U0001F600\u2028?" * 3]
    literals = "\n".join(f"static const char s{k}[] = {c_string(s)};" for k, s in enumerate(names))
    program = C_PROGRAM % dict(
        literals=literals, count=len(names),
        names=", ".join(f"(const unsigned char *)s{k}" for k in range(len(names))),
        sizes=", ".join(f"sizeof s{k} - 1" for k in range(len(names))),
        comments="".join(f"\n  /* {c_comment(s)} */" for s in names))
    for s in names:
        assert len(c_comment(s).splitlines()) <= 1 and "*/" not in c_comment(s) and "??" not in c_comment(s)
        assert not any(ch in c_comment(s) for ch in "\u2028\u2029\x85\x0b\x0c\r\n")
    (tmp_path / "lit.c").write_text(program, encoding="utf-8")
    build = subprocess.run([cc, "-std=c99", "-trigraphs", "-Wall", "-Wextra", "-Werror", "-Wtrigraphs", "-Wcomment",
                            "lit.c", "-o", "lit"], cwd=tmp_path, capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    run = subprocess.run(["./lit"], cwd=tmp_path, capture_output=True, text=True, check=True)
    got = [bytes.fromhex(line) for line in run.stdout.splitlines()]
    assert got == [s.encode("utf-8") for s in names]


# ---------------------------------------------------------------------------- Markdown

markdown_it = pytest.importorskip("markdown_it", reason="markdown-it-py renders the Markdown (pip install markdown-it-py)")


def _md():
    return markdown_it.MarkdownIt("commonmark").enable("table").enable("strikethrough")


def _html_text(s: str) -> str:
    """What a renderer must show for text ``s``: the text on one line, HTML-escaped, nothing else."""
    return html.escape(visible(s), quote=True).replace("&#x27;", "'")


@pytest.mark.parametrize("s", HOSTILE)
def test_markdown_text_renders_as_exactly_the_text(s):
    md = _md()
    assert md.render(f"before {markdown_text(s)} after") == f"<p>before {_html_text(s)} after</p>\n"
    # at the start of a line (a list item, a heading or a quote must not start) and in a bullet
    alone = md.render(markdown_text(s))
    assert alone == (f"<p>{_html_text(s).strip(' ')}</p>\n" if visible(s).strip(" ") else "")
    assert md.render(f"- x\n- {markdown_text(s)}\n").count("<li>") == 2
    # in a table cell: one row, one cell
    table = md.render(f"| h |\n|---|\n| {markdown_text(s)} |\n")
    assert table.count("<td>") == 1 and "<tr>" in table


@SETTINGS
@given(TEXT)
def test_markdown_text_renders_any_text_as_itself(s):
    assert _md().render(f"before {markdown_text(s)} after") == f"<p>before {_html_text(s)} after</p>\n"


@pytest.mark.parametrize("s", HOSTILE)
def test_markdown_code_is_one_code_span_of_the_text(s):
    out = _md().render(f"x {markdown_code(s)} y")
    assert out == f"<p>x <code>{_html_text(s) or ' '}</code> y</p>\n"


@SETTINGS
@given(TEXT)
def test_markdown_code_shows_any_text(s):
    assert _md().render(f"x {markdown_code(s)} y") == f"<p>x <code>{_html_text(s) or ' '}</code> y</p>\n"


# ---------------------------------------------------------------------------- LaTeX


def test_latex_text_compiles_as_one_line_of_text(tmp_path):
    engine = shutil.which("pdflatex")
    if engine is None:
        pytest.skip("no pdflatex: the LaTeX escaping was not compiled")
    body = "\n\n".join(f"[{k}] {latex_text(s)} [/{k}]" for k, s in enumerate(HOSTILE))
    for s in HOSTILE:
        assert latex_text(s).isascii() and len(latex_text(s).splitlines()) <= 1
    (tmp_path / "t.tex").write_text("\\documentclass{article}\n\\begin{document}\n" + body + "\n\\end{document}\n")
    r = subprocess.run([engine, "-interaction=nonstopmode", "-halt-on-error", "t.tex"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-3000:]
    if shutil.which("pdftotext"):
        text = subprocess.run(["pdftotext", "t.pdf", "-"], cwd=tmp_path, capture_output=True, text=True).stdout
        flat = " ".join(text.split())
        for k in range(len(HOSTILE)):                   # every name stayed inside its own markers
            assert flat.index(f"[{k}]") < flat.index(f"[/{k}]")
        # printed as text, not run (the OT1 font has no extractable "_")
        assert "$x" in flat and "\\input{x} 100% #" in flat and "trailing backslash\\" in flat


# ---------------------------------------------------------------------------- in the documents symkin writes

HTML_URDF = """<robot name="hostile">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="&lt;img src=x onerror=alert(1)&gt;" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="a`b`&lt;script&gt;x&lt;/script&gt;&#10;- `*` [l](javascript:alert(2))" type="revolute">
    <parent link="b"/><child link="c"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def _html_and_links(markdown: str):
    tokens = _md().parse(markdown)
    kinds, hrefs = set(), []
    for t in tokens:
        kinds.add(t.type)
        for c in t.children or []:
            kinds.add(c.type)
            if c.type == "link_open":
                hrefs.append(c.attrs.get("href"))
    return kinds, hrefs


def test_joint_names_put_no_html_or_links_into_derives_markdown(tmp_path, capsys):
    from symkin.cli import main
    (tmp_path / "html.urdf").write_text(HTML_URDF)
    assert main(["derive", str(tmp_path / "html.urdf"), "--fk", "--format", "markdown"]) == 0
    out = capsys.readouterr().out
    kinds, hrefs = _html_and_links(out)
    assert not {"html_inline", "html_block"} & kinds and hrefs == []
    assert "onerror" in out                                    # the name is shown, as text


def test_joint_names_put_no_html_or_links_into_the_exports_readme(tmp_path):
    import symkin
    from symkin.codegen.export import render_files
    (tmp_path / "html.urdf").write_text(HTML_URDF)
    readme = render_files(symkin.load(str(tmp_path / "html.urdf")), functions=["fk"])["README.md"]
    body = readme.split("\n", 1)[1]                            # after the header comment
    kinds, hrefs = _html_and_links(body)
    assert not {"html_inline", "html_block"} & kinds and hrefs == []
    assert not [ln for ln in body.splitlines() if ln.startswith("- `*`")]
