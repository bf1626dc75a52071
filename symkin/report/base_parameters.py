"""The base parameters as a section of ``symkin derive`` (``--base-parameters``), textbook style.

Each grouped base parameter is printed as Khalil & Dombre print them, the parameter of the joint
frame it is named after (``ZZ1R``, ``MX2R``) equal to the standard parameters it combines::

    ZZ1R = Izz_1 + Ia_1 + Iyy_2 + a_1² m_2 + ...        (text)
    ZZ_{1R} = I_{zz1} + I_{a1} + I_{yy2} + a_{1}^{2} m_{2} + ...   (LaTeX, Markdown)

followed by the base parameters that are one standard parameter alone and the parameters without
effect. The blocks are those of :mod:`symkin.report.document`, so the three formats come from its
renderers.
"""
from __future__ import annotations

import re

import sympy as sp

from ..identification import parameters as par
from . import sections
from .document import Bullets, Equation, Heading, Math, Para, Terms

#: LaTeX of each kind of standard parameter: (symbol, subscript before the joint number)
_LATEX_STD = {"m": ("m", ""), "mx": (r"\mathit{mx}", ""), "my": (r"\mathit{my}", ""), "mz": (r"\mathit{mz}", ""),
              "Ixx": ("I", "xx"), "Ixy": ("I", "xy"), "Ixz": ("I", "xz"), "Iyy": ("I", "yy"), "Iyz": ("I", "yz"),
              "Izz": ("I", "zz"), "Ia": ("I", "a"), "fv": ("f", "v"), "fc": ("f", "c"), "off": (r"\tau", "off,")}


class StandardParameter(sp.Symbol):
    """A standard parameter as a derivation prints it (``Izz_1`` in text, ``I_{zz1}`` in LaTeX)."""

    def _symkin_text(self, printer):
        return self.name

    def _symkin_latex(self, printer=None):
        kind, j = self.name.rsplit("_", 1)
        base, sub = _LATEX_STD[kind]
        if sub and not sub.endswith(",") and len(j) > 1:
            sub += ","
        return "%s_{%s%s}" % (base, sub, j)


def base_name_latex(name: str) -> str:
    """``ZZ1R -> \\mathit{ZZ}_{1R}``, ``MX12 -> \\mathit{MX}_{12}``."""
    m = re.fullmatch(r"([A-Z]+)(\d+)(R?)", name)
    return r"\mathit{%s}_{%s%s}" % m.groups() if m else name


def blocks(robot, numeric=False, friction=True, rotor=True) -> list:
    """The document blocks of the base-parameter section of ``robot``."""
    B = robot.base_parameters(numeric=numeric, friction=friction, rotor=rotor)
    syms = par.symbols(robot)
    show = {s: StandardParameter(s.name) for s in syms}
    P = len(syms)
    out = [Heading("Base parameters"),
           Para([f"{B.count} base parameters of the {P} standard ones (per link m, mx, my, mz, Ixx, Ixy, Ixz, "
                 "Iyy, Iyz, Izz at the link frame origin in link axes, per joint Ia = r² Jm, fv, fc, off), "
                 f"so that τ = Y_b(q, q̇, q̈) π_b. Found by QR of the regressor at random states (Gautier); "
                 f"grouped in the joint frames and named as Khalil & Dombre name the parameters there "
                 f"(XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M, IA, FV, FC, OFF; R: regrouped)"
                 + ("" if B.exact or not B.grouped else "; the coefficients are the numbers of the robot's geometry")
                 + "."])]
    alone = []
    for row, (name, own) in enumerate(zip(B.names, B.independent)):
        cols = [own] + [c for c in range(P) if c != own and B.K[row, c] != 0]
        terms = [(B.K[row, c], show[syms[c]]) for c in cols if B.K[row, c] != 0]
        if len(terms) == 1 and terms[0][0] == 1:
            alone.append((name, terms[0][1]))
            continue
        out.append(Equation(Math(name, base_name_latex(name)), Terms(terms)))
    if alone:
        out.append(Para(["Base parameters that are one standard parameter alone: "]
                        + _listing([Math(f"{nm} = {s.name}", f"{base_name_latex(nm)} = {s._symkin_latex()}")
                                    for nm, s in alone]) + ["."]))
    if B.no_effect:
        out.append(Para([f"Without effect on the dynamics ({len(B.no_effect)}): "]
                        + _listing([Math(nm, base_name_latex(nm)) for nm in B.no_effect]) + ["."]))
    out.append(Bullets([["Y_b is robot.function(\"base_regressor\") (symkin eval ROBOT base_regressor, "
                         "symkin export --functions base_regressor); π_b = K π with K = "
                         "robot.base_parameters().K."]]))
    return out


def _listing(items):
    parts = []
    for k, it in enumerate(items):
        parts += [it, ", " if k < len(items) - 1 else ""]
    return parts


# ----------------------------------------------------------------------------- symkin derive --base-parameters


def build_base_parameters(d):
    """``symkin derive ROBOT --base-parameters``: the grouping of the standard parameters, textbook style."""
    d.add(*blocks(d.robot, numeric=d.o.numeric))


sections.add_group("base_parameters", "the base dynamic parameters as combinations of the standard ones "
                                      "(identification; not printed by default)")
sections.register(sections.Section("base_parameters", "the base parameters", build_base_parameters,
                                   "base_parameters", aliases=("base",), default=False))
