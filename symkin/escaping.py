"""One escaping layer: untrusted text (a URDF joint name may hold anything) made safe for every
language symkin writes.

Each function takes any ``str`` and returns text that, placed where its name says, is read back
as exactly that text (literals) or as plain text that cannot start markup, close a comment or
break a line (documents and comments):

=====================  ======================================================================
``c_string(s)``        a C string literal of ``s``'s UTF-8 bytes; round-trips exactly
``c_comment(s)``       text inside ``/* ... */``: one line, no ``*/``, ``/*``, trigraphs
``py_string(s)``       a Python string literal (ASCII only); round-trips exactly
``py_doc(s)``          text inside a ``\"\"\"`` docstring; ``__doc__`` holds ``s`` again
``markdown_text(s)``   inline Markdown (CommonMark / GitHub): no HTML, links, emphasis, math
``markdown_code(s)``   a Markdown code span showing ``s`` literally (not inside a table)
``latex_text(s)``      LaTeX text mode: specials escaped, one line, ASCII only
``py_float(x)``,       number literals (``inf`` as ``np.inf`` / ``INFINITY``; ``repr`` / ``%.17g``
``c_float(x)``         round-trip every double)
=====================  ======================================================================

"One line": line breaks of every kind (LF, CR, VT, FF, NEL U+0085, LINE SEPARATOR U+2028,
PARAGRAPH SEPARATOR U+2029, ...) and other control or format characters (bidi overrides too)
never reach a comment or a document as themselves.
"""
from __future__ import annotations

import math
import unicodedata

#: Unicode categories that are not visible text: controls, format (bidi overrides, ZWJ),
#: line / paragraph separators, surrogates, private use, unassigned
_INVISIBLE = {"Cc", "Cf", "Zl", "Zp", "Cs", "Co", "Cn"}
#: characters that read as white space or a line break: shown as one space in documents
_SPACELIKE = set("\t\n\v\f\r\x1c\x1d\x1e\x1f\x85\u2028\u2029")


def _visible(ch: str, other) -> str:
    """``ch`` itself when it is visible text, one space when it is white space or a line break,
    else ``other(ch)``."""
    if ch in _SPACELIKE:
        return " "
    if unicodedata.category(ch) in _INVISIBLE:
        return other(ch)
    return ch


def _code_point(ch: str) -> str:
    return "U+%04X" % ord(ch)


def visible(text: str) -> str:
    """``text`` on one line, character for character: white space and line breaks of every kind
    as one space each, other invisible characters (controls, bidi overrides) as ``U+XXXX``."""
    return "".join(_visible(ch, _code_point) for ch in str(text))


# ---------------------------------------------------------------------------- C


def c_string(text: str) -> str:
    """A C string literal (double quotes included) of ``text`` in UTF-8: printable ASCII stays as
    it is, every other byte is a three-digit octal escape, and ``?`` is escaped (no trigraphs)."""
    out = ['"']
    for b in str(text).encode("utf-8", errors="surrogatepass"):
        ch = chr(b)
        if ch in '\\"?':
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif 32 <= b < 127:
            out.append(ch)
        else:
            out.append("\\%03o" % b)
    out.append('"')
    return "".join(out)


def c_comment(text: str) -> str:
    """``text`` made safe inside a C block comment: no ``*/`` or ``/*``, no line breaks or control
    characters (each becomes a space), no trigraphs, no trailing backslash."""
    s = "".join(ch if ch.isprintable() else " " for ch in str(text))
    while "*/" in s or "/*" in s or "??" in s:
        s = s.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")
    return s.rstrip("\\")


def c_float(x: float) -> str:
    x = float(x)
    if x == math.inf:
        return "INFINITY"
    if x == -math.inf:
        return "-INFINITY"
    return "%.17g" % x


# ---------------------------------------------------------------------------- Python


def py_string(text: str) -> str:
    """A Python string literal of ``text``, ASCII only (``ascii()``): every code point comes back,
    astral ones included (JSON's ``\\ud83d\\ude00`` surrogate pairs would not)."""
    return ascii(str(text))


def py_doc(text: str) -> str:
    """``text`` for the inside of a ``\"\"\"...\"\"\"`` docstring (not a raw one): backslashes,
    quotes and every non-printable or non-ASCII character as an escape."""
    s = str(text).encode("unicode_escape").decode("ascii")
    return s.replace('"', '\\"')


def py_float(x: float) -> str:
    x = float(x)
    if x == math.inf:
        return "np.inf"
    if x == -math.inf:
        return "-np.inf"
    return repr(x)


# ---------------------------------------------------------------------------- Markdown

#: ASCII punctuation that can open or close an inline construct anywhere in a line
#: (emphasis, code, links, images, raw HTML, entities, GFM tables and strikethrough, math)
_MD_INLINE = set("\\`*_[]<>|$~&")
#: characters that start a block (heading, list, quote, setext underline) at a line's start
_MD_LEADING = set("#-+=>")


def markdown_text(text: str) -> str:
    """Inline Markdown that shows ``text`` as plain text: no raw HTML, no links, emphasis, code
    or math, no table cell break, and no line break (so no new list item or heading).

    Invisible characters show as ``U+XXXX``; a block marker at the start is escaped too.
    """
    s = visible(text)
    out = []
    for ch in s:
        out.append("\\" + ch if ch in _MD_INLINE else ch)
    if out and out[0] in _MD_LEADING:
        out[0] = "\\" + out[0]
    elif s[:1].isdigit():          # "1." or "1)" would start an ordered list
        k = len(s) - len(s.lstrip("0123456789"))
        if s[k:k + 1] in (".", ")"):
            out[k] = "\\" + out[k]
    return "".join(out)


def markdown_code(text: str) -> str:
    """A Markdown code span showing ``text`` literally (HTML inside a code span is text): fenced
    by more backticks than any run inside it. Line breaks become spaces. Not for table cells
    (a ``|`` there still ends the cell: use :func:`markdown_text`)."""
    s = visible(text)
    longest = run = 0
    for ch in s:
        run = run + 1 if ch == "`" else 0
        longest = max(longest, run)
    if not s:
        return "` `"                    # CommonMark has no empty code span: one space
    fence = "`" * (longest + 1)
    # a code span drops one space at each end when it has both (and is not all spaces)
    pad = " " if s.strip(" ") and (s.startswith(("`", " ")) or s.endswith(("`", " "))) else ""
    return f"{fence}{pad}{s}{pad}{fence}"


# ---------------------------------------------------------------------------- LaTeX

_LATEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
          "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
          "<": r"$<$", ">": r"$>$"}


def latex_char(ch: str) -> str:
    """One character for LaTeX text mode (pdflatex, no inputenc assumptions): specials escaped,
    line breaks and controls as a space, other non-ASCII as ``?``."""
    if ch in _LATEX:
        return _LATEX[ch]
    ch = _visible(ch, lambda c: " ")
    return ch if ord(ch) < 127 else "?"


def latex_text(text: str) -> str:
    """``text`` for LaTeX text mode, character by character (:func:`latex_char`)."""
    return "".join(latex_char(ch) for ch in str(text))
