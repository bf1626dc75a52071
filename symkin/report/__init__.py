"""The report of ``symkin derive``: a robot's textbook derivation as a document, in four formats.

* :mod:`.derivation` -- :func:`derive` builds the :class:`Document` of a robot from the sections
  asked for (the registry :mod:`.sections`; the built-in ones in :mod:`.kinematic_sections`,
  :mod:`.dynamic_sections`, :mod:`.ik_derivation`, :mod:`.base_parameters` and :mod:`.closed_loops`), with the named
  constants of :mod:`.constants` and the line breaking of :mod:`.layout`;
* :mod:`.document` -- the document model (headings, paragraphs, equations, tables);
* one renderer per format: :mod:`.text`, :mod:`.latex`, :mod:`.markdown`, :mod:`.json_out`, and
  :func:`render` (:mod:`.formats`) to pick one by name; :mod:`.pdf` runs pdflatex on the LaTeX.

Every expression is printed by :mod:`symkin.printing` (notation, printers, the simplification
pipeline); this package only arranges them.
"""
from __future__ import annotations

from .derivation import Options, Result, derive
from .document import (Bullets, ConstantTable, Document, Elements, Elided, Equation, Heading, Legend, Math,
                       Para, Table, Terms)
from .formats import FORMATS, render
from .latex import latex_escape

__all__ = ["Bullets", "ConstantTable", "Document", "Elements", "Elided", "Equation", "FORMATS", "Heading",
           "Legend", "Math", "Options", "Para", "Result", "Table", "Terms", "derive", "latex_escape", "render"]
