"""Textbook notation for SymPy expressions: ``cos(q1) -> c_1``, ``sin(q1 + q2) -> s_12``.

Printing is a *view*: nothing here changes what a quantity is. The pieces:

* :class:`Notation` -- how one robot's symbols print: joint variables (``theta_1``, ``d_3`` or the
  spec's names, index-based ``q_i`` for long URDF names), their rates (``\\dot q_1``), the
  parameters (``a_1``, ``alpha_1``, ``m_1``), and the trigonometric shorthand it used (for the legend).
* :func:`collapse_trig` -- a fast, rule-based trigonometric simplifier for kinematic expressions:
  it expands to a sum of products and merges ``c_a c_b - s_a s_b -> c_{a+b}``,
  ``s_a c_b + c_a s_b -> s_{a+b}`` (and the differences) and ``s_a^2 + c_a^2 -> 1`` until nothing
  changes, then collects the terms by parameter. It never runs SymPy's general ``simplify``, and it
  is bounded by the size of the expansion (terms), never by time (:mod:`.trigpoly`).
* :class:`TextPrinter` (Unicode, ``a_1 c_1 + a_2 c_12``) and :class:`LatexPrinter`
  (``a_{1} c_{1} + a_{2} c_{12}``), subclasses of SymPy's ``StrPrinter`` / ``LatexPrinter``.
* :func:`matrix_text` -- a matrix as aligned rows between Unicode brackets, for a terminal.
* :class:`~symkin.printing.pipeline.Simplifier` -- the fixed simplification pipeline every
  expression of ``symkin derive`` goes through.

The document of ``symkin derive`` that arranges these expressions is :mod:`symkin.report`.
"""
from __future__ import annotations

from .notation import GREEK, JointName, Notation, one_line
from .printers import LatexPrinter, TextPrinter, display_width, grid_text, latex, matrix_text, text
from .trig import Simplified, collapse_trig, det_collapsed, factored_determinant, simplify, size, tidy

__all__ = ["GREEK", "JointName", "LatexPrinter", "Notation", "Simplified", "TextPrinter", "collapse_trig",
           "det_collapsed", "display_width", "factored_determinant", "grid_text", "latex", "matrix_text", "one_line",
           "simplify", "size", "text", "tidy"]
