"""The textbook derivation of one robot as a :class:`~symkin.report.Document` (what ``symkin derive`` prints).

The sections (:mod:`symkin.report.sections`): ``fk`` -- the joint table, each ``A_i``, ``T_0^n``
(with the wrist centre and the rotation blocks of a spherical wrist); ``jacobian`` -- ``J``, ``det J``
factored and the singular configurations; ``dynamics`` -- the link inertials, ``M``, ``C`` (its
Christoffel symbols ``c_ijk`` and ``C_ij``), ``g``, the friction and the equations of motion.

Every printed expression goes through the fixed pipeline of :mod:`symkin.printing.pipeline` and is
bounded by sizes, not by time, so the same input prints the same document on any machine. A matrix
that fits the line prints whole; one that does not prints element by element (``M_11 = ...``, the
upper triangle of a symmetric one). With numeric inertial parameters the constant combinations of
the dynamics are named once (``K_1 = ...``, :mod:`symkin.report.constants`).
"""
from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field

import sympy as sp

from ..model import Convention, Memo
from ..printing.notation import Notation, one_line
from ..printing.numbers import clean
from ..printing.pipeline import DEFAULT_TERMS, Form, Simplifier
from ..printing.printers import text
from ..printing.trig import tidy
from ..sympy_helpers import as_expr
from . import kinematic_sections  # noqa: F401  (the built-in sections register, in this order)
from . import dynamic_sections  # noqa: F401,I001
from . import ik_derivation  # noqa: F401,I001  (derive --ik)
from . import base_parameters  # noqa: F401,I001  (derive --base-parameters)
from . import lagrange_steps  # noqa: F401,I001  (derive --steps)
from . import kinematic_steps  # noqa: F401,I001  (derive --steps: FK, J and statics, before the dynamics)
from . import closed_loops  # noqa: F401,I001  (derive --loops: closed loops and contacts)
from . import sections as registry
from .constants import NamedConstants
from .document import ConstantTable, Document, Elements, Elided, Equation, Heading, Legend, Math, Para, Terms
from .latex import latex_escape
from .layout import LINE_PT, matrix_width_pt, width_pt

ALL = ("fk", "jacobian", "dynamics")
EXPORT_HINT = "symkin export {name} --out DIR"


def _too_many_operations(M, line_pt) -> bool:
    """Whether the widest element of each column, in operations, at 3 pt each, sums to more than
    ``line_pt``: a quick bound for :meth:`Derivation.fits` (every operation prints at least one
    character, about 3 pt).

    It stops at the first element that takes the sum over the budget, and a sum of ``k`` terms counts
    as its ``k - 1`` additions before ``count_ops`` walks the whole expression (``count_ops`` is at
    least that): the answer is that of summing every column's ``count_ops`` maximum."""
    total = 0
    for j in range(M.cols):
        widest = 0
        for i in range(M.rows):
            e = M[i, j]
            if (total + max(widest, len(sp.Add.make_args(e)) - 1)) * 3.0 > line_pt:
                return True
            widest = max(widest, sp.count_ops(e))
            if (total + widest) * 3.0 > line_pt:
                return True
        total += widest
    return False


@dataclass
class Options:
    """How :func:`derive` prints.

    ``group_constants``: name the constant combinations of the dynamics (``K_1 = ...``); ``None``
    (default) does so when the inertial parameters are numbers. ``constants``: the
    :class:`~symkin.report.constants.NamedConstants` to use (the hook for other names, e.g. base
    parameters). ``budget``: the size budget in terms -- of the expansion of one expression, and of
    all the printed elements of one quantity (the Christoffel symbols of a 7-DoF arm are over it).
    ``progress``: ``callable(title) -> context manager`` around each section (the CLI's stderr line).
    """
    shorthand: bool = True
    numeric: bool = False
    joint_symbols: str = "spec"      # spec | textbook (θ_i, d_i) | q
    group_constants: bool | None = None
    constants: NamedConstants | None = None
    budget: int = DEFAULT_TERMS
    progress: object = None
    christoffel: bool = False        # C by its Christoffel symbols (default: C q̇ element by element)
    timings: dict = field(default_factory=dict)


def inertials_are_numeric(robot) -> bool:
    """True when no link mass, centre of mass, inertia or motor constant holds a parameter."""
    for j in robot.joints:
        L = j.link
        for x in [L.mass, j.motor_inertia, j.gear_ratio] + list(L.com) + list(L.inertia):
            if as_expr(x).free_symbols:
                return False
    return True


class Derivation:
    """Builds the :class:`~symkin.report.Document` of one robot; the section builders call its
    helpers (:meth:`form`, :meth:`shown`, :meth:`matrix`, :meth:`add`)."""

    def __init__(self, robot, options: Options | None = None):
        o = options or Options()
        self.robot = robot
        self.o = o
        self.notation = Notation(robot, shorthand=o.shorthand, joint_symbols=o.joint_symbols)
        self.collect = sorted(robot.parameters, key=str)
        self.doc = Document(f"{robot.name}: symbolic kinematics and dynamics")
        self.doc.data.update(robot=robot.name, quantities={}, equations=[])
        group = o.group_constants
        if group is None:                   # auto: given constants, or numbers for the inertial parameters
            group = o.constants is not None or inertials_are_numeric(robot)
        values = {} if o.numeric else dict(robot.parameter_values)
        taken = {str(s) for s in list(robot.parameters) + list(robot.q)}
        self.constants = (o.constants or self._new_constants(values, taken)) if group else None
        self.notation.by_magnitude = o.numeric
        self._memo = Memo(namespaces=None)
        self._forms: dict = {}             # the forms of each quantity shown, for the JSON output
        self.incomplete: list = []          # quantities the budget left unexpanded or unprinted

    def _new_constants(self, values, taken):
        """The named constants of this derivation, named in the notation's term order: floats named
        too, and the combinations that vanish at the spec's values left out when the inertial
        parameters are numbers (neither with ``--numeric``, which prints the numbers)."""
        numeric_inertials = inertials_are_numeric(self.robot)
        return NamedConstants(values, taken, numbers=not self.o.numeric, order=self.notation.term_key,
                              drop_zero=not self.o.numeric and numeric_inertials)

    @property
    def simplifier(self) -> Simplifier:
        """The printing pipeline (made on first use: it looks at the Jacobian for parallel joints)."""
        if "simplifier" not in self.__dict__:
            self.__dict__["simplifier"] = Simplifier(self.robot, numeric=self.o.numeric, max_terms=self.o.budget)
        return self.__dict__["simplifier"]

    # -- quantities ------------------------------------------------------------
    def memo(self, key, fn):
        return self._memo.get(key, fn)

    def once(self, key) -> bool:
        """True the first time it is called with ``key`` (a heading printed once)."""
        if ("once", key) in self._memo:
            return False
        self._memo.get(("once", key), lambda: True)
        return True

    def value(self, x):
        """A constant of the model (spec parameters substituted with ``--numeric``)."""
        x = as_expr(x) if not isinstance(x, sp.MatrixBase) else x
        if self.o.numeric:
            x = x.subs(self.robot.parameter_values)
        return x

    def form(self, expr) -> Form:
        return self.simplifier.simplify(expr)

    def forms(self, key):
        """The :class:`~symkin.printing.pipeline.Form` of each entry of a quantity :meth:`shown` printed."""
        return self._forms.get(key)

    def present(self, f: Form, group: bool = False):
        """The printed expression of a form: grouped into named constants, or tidied."""
        if not f.complete:
            return f.value
        if group and self.constants is not None and f.terms is not None:
            items = self.constants.group_keyed(f)
            f.grouped = [(c, key) for c, key, _ in items]       # for the derivatives of the print (C)
            return sp.Add(*[c * mono for c, _, mono in items])
        # tidied once per expression: the sections print the same entries again (M's in C, the steps,
        # the equations of motion), and tidy (factor_terms, collect) is a pure function of it
        return self._memo.get(("tidy", f.value), lambda: tidy(f.value, self.collect))

    def shown(self, key, compute, group=False):
        """The printed matrix of a quantity: each entry through the pipeline (memoised under ``key``),
        recorded for the JSON output. ``compute()`` gives the raw SymPy matrix."""
        def run():
            M = sp.Matrix(compute())
            out, full = sp.zeros(*M.shape), sp.zeros(*M.shape)
            forms = [[None] * M.cols for _ in range(M.rows)]
            for i in range(M.rows):
                for j in range(M.cols):
                    f = forms[i][j] = self.form(M[i, j])
                    full[i, j] = out[i, j] = self.present(f, group)
                    if not f.complete:
                        self.incomplete.append((key, f.note))
                        if sp.count_ops(f.value) > self.o.budget:
                            out[i, j] = Elided()      # printed as ⋯; the JSON keeps it whole
            self.doc.data["quantities"][key] = full
            self._forms[key] = forms
            return out
        return self.memo(("shown", key, group), run)

    # -- blocks ----------------------------------------------------------------
    def add(self, *blocks):
        for b in blocks:
            self.doc.add(b)
            for e in (b.items if isinstance(b, Elements) else [b] if isinstance(b, Equation) else []):
                if e.key:
                    rhs = e.rhs[-1] if isinstance(e.rhs, list) else e.rhs
                    if isinstance(rhs, Terms):
                        rhs = sp.Add(*[as_expr(c) * (1 if v is None else v) for c, v in rhs.items]) * \
                            (sp.Rational(1, 2) if rhs.half else 1)
                    if isinstance(rhs, (sp.Basic, sp.MatrixBase)):
                        self.doc.data["equations"].append((e.key, rhs))

    def heading(self, title, level=2):
        self.add(Heading(title, level))

    def element(self, name, *idx) -> Math:
        """``M_12`` / ``M_{12}`` (indices separated by commas from 10 joints on)."""
        sep = "," if self.robot.n >= 10 else ""
        sub = sep.join(str(i) for i in idx)
        return Math(f"{name}_{sub}", "%s_{%s}" % (name, sub))

    def fits(self, M, lhs_text="") -> bool:
        if _too_many_operations(M, LINE_PT):
            return False
        cells = [[text(M[i, j], self.notation) for j in range(M.cols)] for i in range(M.rows)]
        return matrix_width_pt(cells, lhs_text) <= LINE_PT

    def table_fits(self, header, rows) -> bool:
        """Whether a table of these cells fits the line (estimated from their text forms)."""
        def w(c):
            return width_pt(c.text if isinstance(c, Math) else c if isinstance(c, str) else text(c, self.notation))
        cols = len(header)
        return sum(max(w(r[j]) for r in [header] + rows) + 12.0 for j in range(cols)) <= LINE_PT

    def matrix(self, key, lhs: Math, M, name=None, symmetric=False, chain=(), element=None, rows=None,
               intro=None):
        """``lhs = M`` whole when it fits the line, else its non-zero elements one per equation
        (upper triangle only when ``symmetric``; the first ``rows`` rows). ``element(i, j)`` names
        an element (default ``name_ij``, 1-based); ``intro`` replaces the sentence before them."""
        chain = list(chain)
        if self.fits(M, " = ".join([lhs.text] + [c.text for c in chain])):
            self.add(Equation(lhs, chain + [M], key=key))
            return
        name = name or key
        element = element or (lambda i, j: self.element(name, i + 1, j + 1) if M.cols > 1
                              else self.element(name, i + 1))
        cells = [(i, j) for i in range(M.rows if rows is None else rows) for j in range(M.cols)
                 if not symmetric or j >= i]
        items = [Equation(element(i, j), M[i, j], key=f"{key}[{i + 1},{j + 1}]" if M.cols > 1 else f"{key}[{i + 1}]")
                 for i, j in cells if M[i, j] != 0]
        zeros = [element(i, j) for i, j in cells if M[i, j] == 0]
        self.add(Para(intro or ["The elements of ", lhs,
                                " (symmetric: the upper triangle)" if symmetric else "", ":"]))
        if items:
            self.add(Elements(items))
        if zeros:
            self.add(Para(self.zero_note(zeros)))

    def zero_note(self, zeros):
        if len(zeros) > 12:
            return [f"The other {len(zeros)} elements are zero."]
        joined = Math(" = ".join(z.text for z in zeros) + " = 0", " = ".join(z.latex for z in zeros) + " = 0")
        return ["The other elements are zero: ", joined, "."]

    def export_note(self, what: Math):
        return Para(["The full ", what, " is in the generated code (",
                     f"`{EXPORT_HINT.format(name=self.robot.name)}`, or robot.function(...) in Python)."])

    # -- header ----------------------------------------------------------------
    def header(self):
        r = self.robot
        conv = {Convention.DH: "standard Denavit-Hartenberg (Spong)",
                Convention.MDH: "modified Denavit-Hartenberg (Craig)",
                Convention.POE: "product of exponentials (space-frame screws)",
                Convention.URDF: "URDF joints", Convention.MJCF: "MJCF (MuJoCo) joints"}[r.convention]
        parts = [f"{r.n} joints, {conv}. Joint variables: "]
        for k, q in enumerate(r.q):
            parts += [q, ", " if k < r.n - 1 else "."]
        self.add(Para(parts))
        self.model_notes()
        if r.parameters:
            valued = [(s, v) for s, v in r.parameters.items() if v is not None]
            free = [s for s, v in r.parameters.items() if v is None]
            parts = ["Parameters"]
            if valued:
                parts.append(", substituted: " if self.o.numeric else ", kept as symbols (the spec's values: ")
                for k, (s, v) in enumerate(valued):
                    parts += [sp.Eq(s, clean(sp.Float(v), 0.0), evaluate=False), ", " if k < len(valued) - 1 else ""]
            if valued and not self.o.numeric:
                parts.append(")")
            if free:
                parts.append("; without a value: " if valued else " without a value: ")
                for k, s in enumerate(free):
                    parts += [s, ", " if k < len(free) - 1 else ""]
            parts.append(".")
            self.add(Para(parts))
        self.add(Legend())

    def model_notes(self):
        """A tree's tool frames, mimic joints and what the loader decided (locks, --drop-below-tip)."""
        r = self.robot
        if len(r.tips) > 1:
            self.add(Para([f"A tree with {len(r.tips)} tool frames: {', '.join(one_line(t) for t in r.tips)}; "
                           "each joint's transform A_i starts at the link of its parent joint."]))
        q = {j.name: s for j, s in zip(r.coordinates, r.q)}
        for j in r.joints:
            if j.mimic is not None:
                master = r.joints[j.mimic.master]
                self.add(Para([f"Joint {one_line(j.name)} follows {one_line(master.name)} (mimic): ",
                               Math(f"{one_line(j.name)} = ", f"\\mathrm{{{latex_escape(one_line(j.name))}}} = "),
                               j.mimic.multiplier * q[master.name] + j.mimic.offset, "."]))
        for note in r.notes:
            self.add(Para([note[0].upper() + note[1:] + "."]))

    # -- progress --------------------------------------------------------------
    def section(self, title):
        progress = self.o.progress
        return progress(title) if progress is not None else contextlib.nullcontext()

    # -- all -------------------------------------------------------------------
    def build(self, requested=()):
        """The document of the sections named (section names, aliases or groups; all when empty)."""
        chosen = self.sections(list(requested))
        self.requested = list(requested)
        if any(s.name == "steps" for s in chosen) and self.constants is not None and self.o.constants is None \
                and self.constants.prefix == "K":       # K_i are the links' kinetic energies there
            taken = {str(s) for s in list(self.robot.parameters) + list(self.robot.q)} | {"K"}
            self.constants = self._new_constants(self.constants.values, taken)
        self.doc.data["sections"] = [s.name for s in chosen]
        self.header()
        done_groups = []
        for s in chosen:
            if s.group not in done_groups:
                done_groups.append(s.group)
            t0 = time.perf_counter()
            with self.section(s.title):
                s.build(self)
            self.o.timings[s.name] = time.perf_counter() - t0
        self.constant_table()
        skipped = [x["quantity"] for x in self.doc.data.get("skipped", [])]
        if self.incomplete or skipped:
            names = sorted({k for k, _ in self.incomplete})
            printed = (f"Some expressions ({', '.join(names)}) were over the size budget of "
                       f"{self.o.budget} terms (raise it with --budget) and are printed as computed, "
                       f"unsimplified (as ⋯ when even that is over it; the JSON output has them whole). "
                       if names else "")
            if skipped:
                printed += (f"{'These' if len(skipped) > 1 else 'This'} were not derived, being over the "
                            f"budget: {', '.join(skipped)}. ")
            self.add(Heading("Where the full expressions are"),
                     Para([printed + "The generated code has them all: "
                           f"`{EXPORT_HINT.format(name=self.robot.name)}` (C, Python, CasADi), or in Python "
                           "robot.function(\"M\") and the like."]))
        self.doc.data["parameters"] = {} if self.o.numeric else dict(self.robot.parameter_values)
        return self.doc

    def sections(self, requested):
        """The :class:`~symkin.report.sections.Section` s to build for the names asked for (a floating
        base replaces some, :mod:`symkin.report.floating_base`)."""
        return registry.resolve(requested)

    def constant_table(self):
        if self.constants is None or not self.constants.used():
            self.doc.data["constants"] = []
            return
        used = self.constants.used()
        self.notation.constant_rank = {c.symbol: k for k, c in enumerate(used)}
        rows = [(c.symbol, c.definition, None if c.value is None or c.definition.is_number
                 else clean(sp.Float(c.value), 0.0)) for c in used]
        self.add(Heading("Named constants"),
                 Para(["The constant coefficients of the dynamics above, each named once "
                       "(Armstrong, Khatib and Burdick; Corke): ", Math("K_j", "K_j"),
                       ", with its value for the spec's parameters" if any(r[2] is not None for r in rows) else "",
                       "."]),
                 ConstantTable(rows))
        vanished = getattr(self.constants, "vanished", [])
        if vanished:
            parts = [f"{'These combinations are' if len(vanished) > 1 else 'This combination is'} 0 at the spec's "
                     "parameter values, so the terms they multiply are left out: "]
            for k, v in enumerate(vanished):
                parts += [sp.factor_terms(clean(v)), ", " if k < len(vanished) - 1 else ""]
            self.add(Para(parts + ["."]))
        self.doc.data["vanished"] = list(vanished)
        self.doc.data["constants"] = [(c.symbol, c.definition, c.value) for c in used]


class Result:
    """A derivation's document and notation, renderable: ``str(d)`` is the text, ``d.latex()``,
    ``d.markdown()``, ``d.json()``; Jupyter shows it through ``_repr_markdown_`` / ``_repr_latex_``.
    Unpacks as ``(document, notation)``."""

    def __init__(self, document, notation):
        self.document = document
        self.notation = notation

    def __iter__(self):
        return iter((self.document, self.notation))

    def render(self, fmt="text", **options) -> str:
        from .formats import render
        return render(self.document, self.notation, fmt, **options)

    def text(self):
        return self.render("text")

    def latex(self, standalone=True):
        return self.render("latex", standalone=standalone)

    def markdown(self):
        return self.render("markdown")

    def json(self):
        return self.render("json")

    def __str__(self):
        return self.text()

    def _repr_markdown_(self):
        return self.markdown()

    def _repr_latex_(self):
        return self.latex(standalone=False)


def summary(robot) -> Result:
    """A robot in a few lines: its name, joints and convention, and its joint table (``repr(robot)``,
    and ``_repr_markdown_`` / ``_repr_latex_`` in Jupyter). Cheap: nothing is derived."""
    d = Derivation(robot, Options())
    r = robot
    kinds = "".join("P" if j.type.value == "prismatic" else "R" for j in r.coordinates)
    conv = {Convention.DH: "standard DH", Convention.MDH: "modified DH", Convention.POE: "product of exponentials",
            Convention.URDF: "URDF joints", Convention.MJCF: "MJCF joints"}.get(r.convention, str(r.convention.value))
    if getattr(r, "multi_dof", False):       # a free-flyer or another multi-DoF joint: name the joints
        kinds = ", ".join(f"{one_line(j.name)} ({j.type.value})" for j in r.joints)
        d.doc.title = f"{r.name}: nq = {r.nq}, nv = {r.nv}, {conv}"
        parts = [f"Joints: {kinds}"]
    else:
        d.doc.title = f"{r.name}: {r.n} joints ({kinds}), {conv}"
        parts = ["Joint variables: "]
        for k, q in enumerate(r.q):
            parts += [q, ", " if k < r.n - 1 else ""]
    valued = [s for s, v in r.parameters.items() if v is not None]
    parts.append(f"; {len(r.parameters)} parameters ({len(valued)} with values)." if r.parameters else ".")
    d.add(Para(parts))
    registry.SECTIONS["table"].build(d)
    d.doc.blocks = [b for b in d.doc.blocks if not (isinstance(b, Para) and b is not d.doc.blocks[0])]
    return Result(d.doc, d.notation)


def derive(robot, sections=(), options: Options | None = None) -> Result:
    """The derivation of ``robot``: a :class:`Result` (unpacks as ``(Document, Notation)``; render with
    :func:`symkin.report.render`). ``sections``: names of sections or groups (all when empty)."""
    d = Derivation(robot, options)
    return Result(d.build(list(sections)), d.notation)
