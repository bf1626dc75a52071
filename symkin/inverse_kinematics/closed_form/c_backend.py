"""The C backend of the closed-form IK: the solution steps written as straight-line C.

``symkin export --functions ik_all`` (:mod:`symkin.codegen.ik_all`) wraps the body into
``NAME_ik_all.c``; the constants of the arm are baked in, every branch is a ``for`` loop over a sign.
"""
from __future__ import annotations

import math
import re

from ...escaping import c_comment
from .backend import PolarAngles


def _num(x: float) -> str:
    x = float(x)
    if x == 0:
        return "0.0"
    text = repr(x)
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return f"({text})" if x < 0 else text


class CVal:
    """A C expression of type double (or int, for conditions) held in a named temporary."""
    __slots__ = ("B", "code")

    def __init__(self, B, code):
        self.B, self.code = B, code

    def __add__(self, o):
        return self.B.op("+", self, o)

    def __radd__(self, o):
        return self.B.op("+", o, self)

    def __sub__(self, o):
        return self.B.op("-", self, o)

    def __rsub__(self, o):
        return self.B.op("-", o, self)

    def __mul__(self, o):
        return self.B.op("*", self, o)

    def __rmul__(self, o):
        return self.B.op("*", o, self)

    def __truediv__(self, o):
        return self.B.op("/", self, o)

    def __rtruediv__(self, o):
        return self.B.op("/", o, self)

    def __neg__(self):
        return self.B.op("*", -1.0, self)

    def __float__(self):   # pragma: no cover - a plan asked a run-time value for a decision
        raise TypeError(f"the C value {self.code} is only known at run time")


def _is_num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


class CBackend(PolarAngles):
    """Writes the solution steps as C statements (see :mod:`symkin.inverse_kinematics.closed_form.subproblems`).

    Constants fold (``0 * x``, ``1 * x``, ``x + 0``, numbers); every other operation becomes
    ``const double tK = ...;`` once per scope (common subexpressions are reused); temporaries
    nobody reads are removed at the end. Branches are ``for`` loops over the sign; an
    infeasible branch is ``continue``; a solution calls ``push``.
    """

    def __init__(self, solution_call):
        self.lines = []
        self.depth = 1
        self.scopes = [{}]
        self.counter = 0
        self.loops = 0
        self.solution_call = solution_call
        self.negated = {}

    # -- emission -------------------------------------------------------------
    def emit(self, text):
        self.lines.append("  " * self.depth + text)

    def temp(self, expr, ctype="double", prefix="t"):
        for scope in reversed(self.scopes):
            if expr in scope:
                return CVal(self, scope[expr])
        self.counter += 1
        name = f"{prefix}{self.counter}"
        self.emit(f"const {ctype} {name} = {expr};")
        self.scopes[-1][expr] = name
        return CVal(self, name)

    @staticmethod
    def code(x):
        if isinstance(x, CVal):
            return x.code
        if isinstance(x, bool):
            return "1" if x else "0"
        return _num(x)

    def op(self, sym, a, b):
        if _is_num(a) and _is_num(b):
            return {"+": a + b, "-": a - b, "*": a * b, "/": a / b}[sym]
        if sym == "+":
            if _is_num(a) and a == 0:
                return b
            if _is_num(b) and b == 0:
                return a
        elif sym == "-":
            if _is_num(b) and b == 0:
                return a
            if _is_num(a) and a == 0:
                return self.op("*", -1.0, b)
        elif sym == "*":
            for x, y in ((a, b), (b, a)):
                if _is_num(x):
                    if x == 0:
                        return 0.0
                    if x == 1:
                        return y
                    if x == -1:
                        return self.neg(y)
        elif sym == "/":
            if _is_num(b) and b == 1:
                return a
            if _is_num(a) and a == 0:
                return 0.0
        return self.temp(f"{self.code(a)} {sym} {self.code(b)}")

    def neg(self, y):
        if isinstance(y, CVal) and y.code in self.negated:
            return CVal(self, self.negated[y.code])
        t = self.temp(f"-{self.code(y)}")
        if isinstance(y, CVal):
            self.negated[t.code] = y.code
        return t

    def call(self, fn, *args, py=None):
        if py is not None and all(_is_num(a) for a in args):
            return py(*args)
        return self.temp(f"{fn}({', '.join(self.code(a) for a in args)})")

    # -- the backend interface ------------------------------------------------
    def sqrt(self, x):
        return self.call("sqrt", x, py=math.sqrt)

    def atan2(self, y, x):
        return self.call("ik_all_atan2_", y, x, py=math.atan2)

    def _sin(self, x):
        return self.call("sin", x, py=math.sin)

    def _cos(self, x):
        return self.call("cos", x, py=math.cos)

    def _remember(self, t, c, s):
        if isinstance(t, CVal):
            self.scopes[-1][("cs", t.code)] = (c, s)

    def _recall(self, t):
        if isinstance(t, CVal):
            for scope in reversed(self.scopes):
                if ("cs", t.code) in scope:
                    return scope[("cs", t.code)]
        return None

    def fmax(self, a, b):
        if _is_num(a) and _is_num(b):
            return max(a, b)
        x, y = self.code(a), self.code(b)
        return self.temp(f"{x} > {y} ? {x} : {y}")

    def lt(self, a, b):
        if _is_num(a) and _is_num(b):
            return a < b
        return self.temp(f"{self.code(a)} < {self.code(b)}", "int", "c")

    def both(self, a, b):
        if isinstance(a, bool) or isinstance(b, bool):
            if a is False or b is False:
                return False
            return b if a is True else a
        return self.temp(f"{a.code} && {b.code}", "int", "c")

    def either(self, a, b):
        if isinstance(a, bool) or isinstance(b, bool):
            if a is True or b is True:
                return True
            return b if a is False else a
        return self.temp(f"{a.code} || {b.code}", "int", "c")

    def negate(self, a):
        if isinstance(a, bool):
            return not a
        return self.temp(f"!{a.code}", "int", "c")

    def select(self, cond, a, b):
        if isinstance(cond, bool):
            return a if cond else b
        return self.temp(f"{cond.code} ? {self.code(a)} : {self.code(b)}")

    def require(self, cond):
        if cond is True:
            return True
        leave = "continue;" if self.loops else "return count;"
        if cond is False:
            self.emit(leave)
            return False
        self.emit(f"if (!{cond.code}) {leave}")
        return True

    def when(self, cond, compute, fallback):
        """``compute()`` inside ``if (cond) { ... }``, into variables that hold ``fallback`` otherwise."""
        if isinstance(cond, bool):
            return compute() if cond else fallback
        names = []
        for v in fallback:
            self.counter += 1
            names.append(f"w{self.counter}")
            self.emit(f"double {names[-1]} = {self.code(v)};")
        self.emit(f"if ({cond.code}) {{")
        self.depth += 1
        self.scopes.append({})
        out = compute()
        for n, v in zip(names, out):
            self.emit(f"{n} = {self.code(v)};")
        self.scopes.pop()
        self.depth -= 1
        self.emit("}")
        return tuple(CVal(self, n) for n in names)

    def note(self, cond, text):
        """A remark's condition: a solution under it may duplicate a sibling (checked in push)."""
        if cond is True or isinstance(cond, CVal):
            self.scopes[-1].setdefault(("notes",), []).append(cond)

    def _notes(self):
        conds = [c for scope in self.scopes for c in scope.get(("notes",), [])]
        if any(c is True for c in conds):
            return "1"
        return " || ".join(c.code for c in conds) or "0"

    def signs(self, label):
        self.counter += 1
        k = self.counter
        self.emit(f"for (int b{k} = 0; b{k} < 2; ++b{k}) {{  /* the two branches of {_comment(label)} */")
        self.depth += 1
        self.loops += 1
        self.scopes.append({})
        self.emit(f"const double s{k} = b{k} ? -1.0 : 1.0;")
        yield CVal(self, f"s{k}")
        self.scopes.pop()
        self.loops -= 1
        self.depth -= 1
        self.emit("}")

    def angle(self, joint, value):
        name = f"q{joint.index}"
        self.emit(f"const double {name} = {self.code(value)};  /* {_comment(joint.name)} */")
        cs = self._recall(value)
        if cs is not None:
            self.scopes[-1][("cs", name)] = cs
        return CVal(self, name)

    def define(self, name, value, meaning=""):
        if meaning:
            self.emit(f"/* {_comment(name)}: {_comment(meaning)} */")
        return value

    def solution(self, pairs):
        for ax, v in pairs:
            self.emit(f"sol[{ax.index}] = {self.code(v)};")
        self.emit(f"count = {self.solution_call.replace('@NOTES@', self._notes())};")

    # -- the result -------------------------------------------------------------
    def body(self) -> str:
        """The statements, without the temporaries nobody reads."""
        lines = list(self.lines)
        decl = re.compile(r"^\s*const (?:double|int) ([tc]\d+) = ")
        while True:
            text = "\n".join(lines)
            used = {}
            for tok in re.findall(r"\b[tc]\d+\b", text):
                used[tok] = used.get(tok, 0) + 1
            keep = [ln for ln in lines if not ((m := decl.match(ln)) and used.get(m.group(1), 0) <= 1)]
            if len(keep) == len(lines):
                return "\n".join(lines)
            lines = keep


def _comment(text) -> str:
    return c_comment(str(text))
