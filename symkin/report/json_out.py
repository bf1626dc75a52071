"""The JSON output of a derivation: every printed expression, the full quantities and the named
constants as SymPy strings (``sympy.sympify`` reads them back), with a table of the symbols.

Symbols keep their names (``q1``, ``q1_dot``, ``a2``, ``K_1``) when ``sympify`` reads the name back as
that symbol; others (``lambda``, ``I``, URDF names with odd characters) get a safe name, and
``symbols`` says what each name is.
"""
from __future__ import annotations

import json
import keyword
import re

import sympy as sp

from ..model import Memo


def _safe(name: str) -> bool:
    if not name.isidentifier() or keyword.iskeyword(name):
        return False
    try:
        return sp.sympify(name) == sp.Symbol(name)
    except Exception:           # noqa: BLE001 - any failure means the name cannot be read back
        return False


class _Names:
    def __init__(self):
        self.map: dict = {}
        self.taken: set = set()

    def name(self, sym) -> str:
        if sym in self.map:
            return self.map[sym]
        base = str(sym)
        if not _safe(base):
            base = re.sub(r"\W", "_", base) or "x"
            if not base[0].isalpha():
                base = "x_" + base
            if not _safe(base):
                base += "_"
        name, k = base, 2
        while name in self.taken:
            name, k = f"{base}_{k}", k + 1
        self.map[sym] = name
        self.taken.add(name)
        return name


def render_json(doc, notation) -> str:
    data = doc.data
    robot = notation.robot
    names = _Names()
    symbols = {}
    for k, jn in enumerate(notation.joints):
        for sym, kind in ((robot.q[k], "joint position"), (robot.qd[k], "joint velocity"),
                          (robot.qdd[k], "joint acceleration")):
            symbols[names.name(sym)] = {"kind": kind, "joint": jn.spec_name, "index": k + 1}
    params = data.get("parameters", {})
    for s in sorted(robot.parameters, key=str):
        entry = {"kind": "parameter"}
        if s in params:
            entry["value"] = float(params[s])
        symbols[names.name(s)] = entry
    constants = data.get("constants", [])
    for sym, _, value in constants:
        symbols[names.name(sym)] = {"kind": "named constant"} | ({} if value is None else {"value": float(value)})

    printed = Memo(namespaces=None)

    def s(expr):
        """``expr`` as SymPy's ``str`` in its JSON names; each expression printed once (the equations
        repeat the quantities' elements). A symbol that keeps its name is not replaced: it prints the
        same, and the expression is not rebuilt."""
        expr = sp.sympify(expr)

        def compute():
            reps = {}
            for x in expr.free_symbols:
                name = names.name(x)
                if not (type(x) is sp.Symbol and name == x.name):
                    reps[x] = sp.Symbol(name)
            return sp.sstr(expr.xreplace(reps) if reps else expr, order="lex")
        return printed.get(expr, compute)

    def value(v):
        if isinstance(v, sp.MatrixBase):
            if v.cols == 1:
                return [s(x) for x in v]
            return [[s(v[i, j]) for j in range(v.cols)] for i in range(v.rows)]
        if isinstance(v, dict):
            return {k: s(x) for k, x in v.items()}
        return s(v)

    out = {
        "robot": data.get("robot", robot.name),
        "sections": data.get("sections", []),
        "constants": [{"name": names.name(sym), "definition": s(defn)} | ({} if val is None else {"value": float(val)})
                      for sym, defn, val in constants],
        "quantities": {k: value(v) for k, v in data.get("quantities", {}).items()},
        "equations": [{"name": k, "expr": value(v)} for k, v in data.get("equations", [])],
        "skipped": list(data.get("skipped", [])),        # quantities over the size budget, not derived
        "vanished": [s(v) for v in data.get("vanished", [])],   # combinations 0 at the spec's values, left out
    }
    out["symbols"] = {k: symbols.get(k, {"kind": "symbol", "name": str(sym)}) for sym, k in names.map.items()}
    return json.dumps(out, indent=1, ensure_ascii=False) + "\n"
