"""The SymPy backend of the closed-form IK: the solution steps as a textbook derivation.

The robot's parameters stay symbols; every two-branch step yields a :class:`PlusMinus`; every angle
and named quantity becomes an :class:`IKStep` (``symkin.report.ik_derivation`` prints them).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ...printing.trig import simplify
from .backend import Backend

#: step values with more operations than this are not simplified (printed as they come)
SIMPLIFY_LIMIT = 600


class PlusMinus(sp.Symbol):
    """The sign of a step with two branches: prints as ``±`` (``\\pm``); evaluates as +1 or -1."""

    def _symkin_text(self, printer):
        return "±"

    def _symkin_latex(self, printer):
        return r"\pm"

    _sympystr = _symkin_text
    _latex = _symkin_latex


@dataclass
class IKStep:
    """One line of the derivation: ``symbol = value``.

    ``kind``: ``angle`` (a joint solved; ``joint`` is its index) or ``define`` (a named
    intermediate: a point, a rotation, ``phi``, ``D``). ``symbol``/``value``: SymPy (a Symbol and
    an expression, or matrices of them). ``sign``: the :class:`PlusMinus` of a two-branch step.
    """
    kind: str
    name: str
    symbol: object
    value: object
    meaning: str = ""
    sign: object = None
    joint: int | None = None


def _clean(e):
    """A step's value, simplified when small (bounded time)."""
    e = sp.sympify(e)
    if sp.count_ops(e) > SIMPLIFY_LIMIT:
        return e
    return simplify(e).value


class SympyBackend(Backend):
    """The solution steps as SymPy expressions (see :mod:`symkin.inverse_kinematics.closed_form.subproblems`).

    One pass: every two-branch step yields one :class:`PlusMinus`; every angle and named quantity
    becomes a symbol that later steps use.
    """

    def __init__(self, robot):
        self.robot = robot
        self.steps = []
        self.remarks = []
        self.solution_symbols = None
        self.count = 0
        self._sign = None

    sqrt = staticmethod(sp.sqrt)
    atan2 = staticmethod(sp.atan2)
    wrist_flip = False           # both wrist branches written out, as a textbook does

    def cos(self, t):
        return sp.cos(t)

    def sin(self, t):
        return sp.sin(t)

    def polar(self, y, x):
        return sp.atan2(_clean(y), _clean(x))

    def trig_angle(self, A, Bc, C, base, half, s, sr, degenerate):
        """``A cos + B sin = C``: ``atan2(B, A) + atan2(±sqrt(A² + B² - C²), C)``; where ``A`` and
        ``B`` are constants, the textbook ``D = C / sqrt(A² + B²)`` and ``atan2(±sqrt(1 - D²), D)``."""
        A, Bc, C = _clean(A), _clean(Bc), _clean(C)
        if not (A.free_symbols | Bc.free_symbols) - set(self.robot.parameters) and (A != 0 or Bc != 0):
            r = _clean(sp.sqrt(A * A + Bc * Bc))
            self.count += 1
            D = self.define(f"D_{self.count}", C / r, "the cosine of the angle to solve, by the law of cosines")
            return sp.atan2(Bc, A) + sp.atan2(s * sp.sqrt(1 - D ** 2), D)
        return sp.atan2(Bc, A) + sp.atan2(s * sp.sqrt(_clean(A * A + Bc * Bc - C * C)), C)

    @staticmethod
    def fmax(a, b):
        return a

    @staticmethod
    def lt(a, b):
        return False

    @staticmethod
    def both(a, b):
        return bool(a) and bool(b)

    @staticmethod
    def either(a, b):
        return bool(a) or bool(b)

    @staticmethod
    def negate(a):
        return not a

    @staticmethod
    def select(cond, a, b):
        return a if cond is True else b

    @staticmethod
    def require(cond):
        return True

    @staticmethod
    def when(cond, compute, fallback):
        """The textbook writes the regular case: the work only singular targets need is left out."""
        return compute() if cond is True else fallback

    @staticmethod
    def remember(t, c, s):
        pass

    def note(self, cond, text):
        pass

    def signs(self, label):
        sign = PlusMinus(f"pm_{len(self.steps)}_{label}")
        self._sign = sign
        yield sign

    def _own_sign(self, value):
        """The pending ± when ``value`` uses it (the step that owns the branch), else None."""
        sign = self._sign
        if sign is not None and sign in sp.sympify(value).free_symbols:
            self._sign = None
            return sign
        return None

    def angle(self, joint, value):
        q = self.robot.q[joint.index]
        value = _clean(value)
        kind = "prismatic joint" if joint.prismatic else "joint"
        self.steps.append(IKStep("angle", joint.name, q, value, f"{kind} {joint.name}", self._own_sign(value),
                                 joint.index))
        return q

    def define(self, name, value, meaning=""):
        if isinstance(value, tuple) and value and isinstance(value[0], tuple):      # a 3x3 matrix
            M = sp.Matrix(value).applyfunc(_clean)
            letter = name.split("_")[-1].lower()          # R_w -> w_11 ... (r_ij are the target's)
            sym = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"{letter}_{i + 1}{j + 1}"))
            self.steps.append(IKStep("define", name, sym, M, meaning))
            return tuple(tuple(sym[i, j] for j in range(3)) for i in range(3))
        if isinstance(value, tuple):                                              # a point
            v = [_clean(x) for x in value]
            if all(x.is_Atom for x in v):
                return tuple(v)
            sym = sp.Matrix([sp.Symbol(f"{name}_{c}") for c in "xyz"])
            self.steps.append(IKStep("define", name, sym, sp.Matrix(v), meaning))
            return tuple(sym)
        v = _clean(value)
        if v.is_Atom:
            return v
        sym = sp.Symbol(name)
        self.steps.append(IKStep("define", name, sym, v, meaning, self._own_sign(v)))
        return sym

    def solution(self, pairs):
        self.solution_symbols = [q for _, q in pairs]
