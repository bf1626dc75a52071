"""One entry point for every output format of a derivation: text, LaTeX, Markdown and JSON."""
from __future__ import annotations

from .json_out import render_json
from .latex import LatexRenderer
from .markdown import MarkdownRenderer
from .text import TextRenderer
from ..suggest import did_you_mean

RENDERERS = {"text": TextRenderer, "latex": LatexRenderer, "markdown": MarkdownRenderer}
FORMATS = tuple(RENDERERS) + ("json",)


def render(doc, notation, fmt: str = "text", **options) -> str:
    """Render a :class:`~symkin.report.Document` as ``text``, ``latex`` (a complete document;
    ``standalone=False`` for its body), ``markdown`` or ``json``."""
    if fmt == "json":
        return render_json(doc, notation)
    if fmt not in RENDERERS:
        raise ValueError(f"unknown format {fmt!r}{did_you_mean(fmt, FORMATS)} (pick one of {', '.join(FORMATS)})")
    return RENDERERS[fmt](notation, **options).render(doc)
