"""What the renderers of every format share: the walk over a document's blocks, and the legend.

A renderer (:class:`~symkin.report.text.TextRenderer`, ...) has one ``b_<block>`` method per block
type of :mod:`.document`, ``legend()`` and ``wrap(doc, blocks)``."""
from __future__ import annotations

from ..printing.notation import GREEK, Notation
from .document import Document, Legend


def legend_bullets(notation: Notation, fmt: str):
    """The shorthand the document used, one ``c_12 = cos(q_1 + q_2)`` item each (text or LaTeX)."""
    items = []
    for (func, idx), expr in notation.legend_items():
        name = notation.shorthand_name(func, idx)
        if fmt == "text":
            items.append(f"{name} = {'cos' if func == 'c' else 'sin'}({_plain_sum(idx, notation, 'text')})")
        else:
            lname = "%s_{%s}" % (func, notation.separator.join(str(i) for i in idx))
            items.append("%s = \\%s(%s)" % (lname, "cos" if func == "c" else "sin", _plain_sum(idx, notation, "latex")))
    return items


def _plain_sum(idx, notation, fmt):
    parts = [notation.joints[i - 1].text() if fmt == "text" else notation.joints[i - 1].latex() for i in idx]
    return " + ".join(parts)


def joint_legend(notation: Notation, fmt: str):
    """``q_1 = panda_joint1`` lines when the printed names differ from the spec's."""
    out = []
    for jn in notation.joints:
        shown = jn.text()
        if shown.replace("_", "") != jn.spec_name and GREEK.get(jn.base, jn.base) + jn.sub != jn.spec_name:
            out.append((jn, jn.spec_name))
    return out


class Renderer:
    fmt = ""

    def __init__(self, notation: Notation):
        self.notation = notation

    def render(self, doc: Document) -> str:
        self.notation.reset()
        body = [self.block(b) for b in doc.blocks if not isinstance(b, Legend)]
        # the legend is printed where the document puts it, after every other block printed
        out = []
        it = iter(body)
        for b in doc.blocks:
            out.append(self.legend() if isinstance(b, Legend) else next(it))
        return self.wrap(doc, [x for x in out if x])

    def block(self, b):
        return getattr(self, "b_" + type(b).__name__.lower())(b)

    def legend(self):
        raise NotImplementedError

    def wrap(self, doc, blocks):
        raise NotImplementedError
