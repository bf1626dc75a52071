"""Exported closed-form IK: ``NAME_ik_all``, every solution in C with no Python at run time.

:func:`render_ik_all` gives the texts for ``symkin export ROBOT --functions ...,ik_all``:

* ``c``  -- ``NAME_ik_all.c``, a translation unit of its own (``templates/ik_all.c.j2``): the
  solution steps of :mod:`symkin.inverse_kinematics.closed_form`, written by :class:`CBackend` as straight-line
  C with the arm's constants baked in (the same subproblem code the Python solver runs, so the
  two give the same solutions in the same order), and the bookkeeping of every solution
  (angles wrapped into ``(-pi, pi]`` or shifted by ``2 pi`` into the limits, duplicates merged);
* ``h``  -- the declarations for ``NAME.h`` (``templates/ik_all.h.j2``);
* ``py`` -- the ctypes fallback of ``NAME.ik_all(T)`` for ``NAME.py`` (``templates/ik_all.py.j2``);
  the CPython extension calls the C directly.

The C signature is ``int NAME_ik_all(const double T[16], double q[8 * n])`` (``T`` row-major,
rows of ``n`` joint values, the number of solutions returned, -1 for a target that is not a
finite rigid transform), with ``const double free[k]`` before ``q`` for an arm whose closed
form needs ``k`` joints given (a 7-DoF arm), and ``NAME_ik_all_batch``.

Geometry that is parallel or concurrent only to within its rounding (a URDF) gets a Newton step
per solution (``NAME_fk``, ``NAME_jacobian_body``) when that rounding exceeds
:data:`POLISH_ABOVE`; arms with fewer joints than pose equations (planar, SCARA) check each
candidate with ``NAME_fk``.
"""
from __future__ import annotations

import math
import re

from ..errors import UserError
from ..inverse_kinematics.subproblems import PolarAngles

#: the geometry's deviation from the exact structure above which the C polishes each solution
POLISH_ABOVE = 1e-10
#: a candidate of an over-determined arm counts when both errors are below this (m, rad)
CHECK_TOLERANCE = 1e-9
MAX_SOLUTIONS = 8


# ----------------------------------------------------------------------------
# the C-writing backend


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
    """Writes the solution steps as C statements (see :mod:`symkin.inverse_kinematics.subproblems`).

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
    from .render import c_comment
    return c_comment(str(text))


# ----------------------------------------------------------------------------
# the export


def free_joint_choice(robot):
    """The joints an export of ``ik_all`` leaves as inputs: none for a 6-joint arm; for an arm
    with ``n > 6`` the last (else the first) joints whose values make a closed form."""
    from ..inverse_kinematics.closed_form import NoClosedFormError, analyze
    n = robot.n
    if n <= 6:
        return ()
    if n > 7:
        raise UserError(f"--functions ik_all: {robot.name} has {n} joints; the export gives one joint as an "
                        f"input (7 joints at most)")
    reasons = []
    for k in (n - 1, 0):
        name = robot.joint_names[k]
        try:
            analyze(robot, {name: 0.0})
            return (k,)
        except NoClosedFormError as exc:
            reasons.append(str(exc))
    raise UserError(f"--functions ik_all: {robot.name} has 7 joints and neither its last nor its first joint "
                    f"given leaves a closed form ({reasons[0]})")


def render_ik_all(robot, name: str | None = None) -> dict:
    """``dict(c=..., h=..., py=..., needs=[...])`` for ``robot``; ``needs``: the exported functions the C calls."""
    from ..version import __version__
    from ..inverse_kinematics.closed_form import NoClosedFormError, analyze
    from ..inverse_kinematics.geometry import reduce_target
    from ..inverse_kinematics.steps import run
    from ..inverse_kinematics.subproblems import matmul, matvec, sub, transpose
    from .render import render
    name = name or robot.name
    free = free_joint_choice(robot)
    try:
        a = analyze(robot, {robot.joint_names[k]: 0.0 for k in free})
    except NoClosedFormError as exc:
        raise UserError(f"--functions ik_all: {exc}") from None
    except ValueError as exc:
        raise UserError(f"--functions ik_all: {exc}") from None
    if not a.static:   # pragma: no cover - free_joint_choice gives the first or the last joint
        raise UserError("--functions ik_all: the given joint must be the first or the last of the chain")
    check = a.plan.overdetermined
    # Newton steps need a square Jacobian (six solved joints); an over-determined arm is checked instead
    polish = a.deviation > POLISH_ABOVE and robot.n - len(free) == 6
    B = CBackend(f"{name}_ik_all_push_(q, count, sol, @NOTES@{', T' if (polish or check) else ''})")
    T = [[CVal(B, f"T[{4 * r + c}]") for c in range(3)] for r in range(3)]
    p_t = tuple(CVal(B, f"T[{4 * r + 3}]") for r in range(3))
    R_t = tuple(tuple(row) for row in T)
    R_g = matmul(R_t, transpose(a.R_M))
    p_g = sub(p_t, matvec(R_g, a.p_M))
    for i, k in enumerate(free):
        B.emit(f"sol[{k}] = free[{i}];")
    R, p = reduce_target(B, a.full_axes, {k: CVal(B, f"free[{i}]") for i, k in enumerate(free)}, R_g, p_g)
    run(B, a.plan, a.constants, R, p)
    body = B.body()
    n = robot.n
    joints = []
    for i, j in enumerate(robot.coordinates):
        lo, hi = robot.lower[i], robot.upper[i]
        joints.append(dict(index=i, revolute=j.type.value != "prismatic", lower=lo, upper=hi,
                           shift=j.type.value != "prismatic" and not (lo <= -math.pi and hi >= math.pi)))
    ctx = dict(name=name, joints=joints, robot_name=robot.name, spec_hash=robot.spec_hash, version=__version__, n=n,
               max_solutions=MAX_SOLUTIONS, family=a.family, description=a.plan.description,
               joint_names=list(robot.joint_names), lower=robot.lower, upper=robot.upper,
               revolute=[0 if j.type.value == "prismatic" else 1 for j in robot.coordinates],
               free=list(free), free_names=[robot.joint_names[k] for k in free], body=body,
               polish=polish, check=check, check_tolerance=CHECK_TOLERANCE, deviation=a.deviation,
               solve_idx=[i for i in range(n) if i not in free], duplicate_tol=_duplicate_tol())
    needs = (["fk"] if (polish or check) else []) + (["jacobian"] if polish else [])
    return {"c": render("ik_all.c.j2", "c", **ctx), "h": _fragment("ik_all.h.j2", ctx),
            "py": _fragment("ik_all.py.j2", ctx), "needs": needs, "n_free": len(free), "max": MAX_SOLUTIONS}


def _duplicate_tol():
    from ..inverse_kinematics.closed_form import DUPLICATE_TOL
    return DUPLICATE_TOL


def _fragment(template, ctx):
    from .render import environment
    return environment().get_template(template).render(**ctx).rstrip("\n")
