"""Safe parsing of spec values into SymPy expressions, without ``eval``.

A value is a number or a string over the declared parameters, ``pi``, ``sqrt``, ``sin``,
``cos``, ``tan``, with ``+ - * / **`` and parentheses. The string is parsed by
:func:`ast.parse` and only a whitelist of node types is turned into SymPy objects;
anything else raises :class:`SpecError` naming the field.
"""
from __future__ import annotations

import ast
import math

import sympy as sp


from ..errors import SpecError  # noqa: F401  (re-exported: symkin.io.expr.SpecError)
from ..symbolic import as_expr, number  # noqa: F401  (re-exported)


_FUNCTIONS = {"sqrt": sp.sqrt, "sin": sp.sin, "cos": sp.cos, "tan": sp.tan}
_CONSTANTS = {"pi": sp.pi}
_BINOPS = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a ** b,
}


_ALLOWED_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Load, ast.Call,
                  ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)


def parse_value(value, field: str, symbols: dict) -> sp.Expr:
    """Parse one spec value.

    ``symbols`` maps the declared parameter names to SymPy symbols.
    """
    if isinstance(value, bool) or value is None:
        raise SpecError(f"{field}: expected a number or an expression, got {value!r}")
    if isinstance(value, (int, float)):
        try:
            return number(value)
        except ValueError as exc:
            raise SpecError(f"{field}: {exc}") from None
    if not isinstance(value, str):
        raise SpecError(f"{field}: expected a number or an expression, got {type(value).__name__}")
    text = value.strip()
    if not text:
        raise SpecError(f"{field}: empty expression")
    if len(text) > 2000:
        raise SpecError(f"{field}: expression too long")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise SpecError(f"{field}: cannot parse expression {value!r}") from None
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id not in symbols and node.id not in _CONSTANTS \
                and node.id not in _FUNCTIONS:
            raise SpecError(f"{field}: unknown name {node.id!r}")
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            raise SpecError(f"{field}: attribute access is not allowed")
        if not isinstance(node, _ALLOWED_NODES):
            raise SpecError(f"{field}: {type(node).__name__.lower()} is not allowed in an expression")
    result = _build(tree.body, field, symbols)
    if result.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise SpecError(f"{field}: division by zero or an infinite value")
    if result.has(sp.I) or (result.is_number and result.is_real is False):
        raise SpecError(f"{field}: {value!r} is not a real number")
    if result.is_number and not math.isfinite(float(result)):
        raise SpecError(f"{field}: {value!r} is out of the range of a double")   # 1e308*10
    return result


def _build(node, field, symbols):
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise SpecError(f"{field}: only numbers are allowed as constants, got {node.value!r}")
        try:
            return number(node.value)
        except ValueError as exc:           # 1e400 parses to inf
            raise SpecError(f"{field}: {exc}") from None
    if isinstance(node, ast.Name):
        if node.id in symbols:
            return symbols[node.id]
        if node.id in _CONSTANTS:
            return _CONSTANTS[node.id]
        raise SpecError(f"{field}: unknown name {node.id!r}")
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        left = _build(node.left, field, symbols)
        right = _build(node.right, field, symbols)
        if isinstance(node.op, ast.Pow) and right.is_number and abs(float(right)) > 100:
            raise SpecError(f"{field}: exponent too large")
        try:
            return _BINOPS[type(node.op)](left, right)
        except ZeroDivisionError:
            raise SpecError(f"{field}: division by zero") from None
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        operand = _build(node.operand, field, symbols)
        return -operand if isinstance(node.op, ast.USub) else operand
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            raise SpecError(f"{field}: only calls of {', '.join(sorted(_FUNCTIONS))} are allowed")
        name = node.func.id
        if name not in _FUNCTIONS:
            raise SpecError(f"{field}: unknown name {name!r}")
        if node.keywords or len(node.args) != 1:
            raise SpecError(f"{field}: {name}() takes exactly one argument")
        return _FUNCTIONS[name](_build(node.args[0], field, symbols))
    if isinstance(node, ast.Attribute):
        raise SpecError(f"{field}: attribute access is not allowed")
    raise SpecError(f"{field}: {type(node).__name__.lower()} is not allowed in an expression")
