"""Safe parsing of spec values into SymPy expressions, without ``eval``.

A value is a number or a string over the declared parameters, ``pi``, ``sqrt``, ``sin``,
``cos``, ``tan``, with ``+ - * / **`` and parentheses. The string is parsed by
:func:`ast.parse` and only a whitelist of node types is turned into SymPy objects;
anything else raises :class:`SpecError` naming the field.

Bounded before SymPy sees it, so that no spec value can hang the loader or exhaust memory
(each violation is one ``SpecError``, found in microseconds): at most :data:`MAX_TEXT`
characters, :data:`MAX_DIGITS` digits per number, :data:`MAX_NODES` operations and operands,
:data:`MAX_DEPTH` levels of nesting, exponents up to :data:`MAX_EXPONENT`, every intermediate
number within the range of a double, and at most :data:`MAX_TERMS` terms once expanded.
"""
from __future__ import annotations

import ast
import math
import re

import sympy as sp


from ..errors import SpecError  # noqa: F401  (re-exported: symkin.io.expr.SpecError)
from ..sympy_helpers import as_expr, number  # noqa: F401  (re-exported)


_FUNCTIONS = {"sqrt": sp.sqrt, "sin": sp.sin, "cos": sp.cos, "tan": sp.tan}
_CONSTANTS = {"pi": sp.pi}
_BINOPS = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a ** b,
}


MAX_TEXT = 2000
MAX_DIGITS = 400          # a double has 17 significant digits and exponents up to 308
MAX_NODES = 500
MAX_DEPTH = 60
MAX_EXPONENT = 100
MAX_TERMS = 10_000
DOUBLE_MAX = 1.7976931348623157e308
_DOUBLE_MAX_INT = int(DOUBLE_MAX)
_MAX_BITS = math.ceil(MAX_DIGITS * math.log2(10))
#: a number as written in a spec value or on the command line: decimal, optional fraction and exponent
DECIMAL = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_LONG_NUMBER = re.compile(r"[0-9_]{%d,}" % (MAX_DIGITS + 1))
#: leading zeros of a number in an expression (YAML 1.2 and urdfdom read ``010`` as 10; Python refuses it)
_LEADING_ZEROS = re.compile(r"(?<![\w.])0+(?=[0-9])")
#: YAML 1.1 forms that are not numbers in YAML 1.2 (symkin's YAML): sexagesimal, hexadecimal, octal, binary
_YAML11_NUMBER = re.compile(r"[-+]?(?:[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?|0[xob][0-9a-fA-F_]+"
                            r"|[0-9]+(?:_[0-9]+)+(?:\.[0-9_]*)?)", re.ASCII)


#: a number in a URDF or MJCF attribute: urdfdom's grammar (``std::istream >> double``, classic locale)
SIGNED_DECIMAL = re.compile(r"[-+]?" + DECIMAL.pattern)


def read_decimal(text: str, what: str) -> float:
    """The float an attribute's token means, read as urdfdom does (ASCII digits, an optional ``.``
    and exponent, an optional sign): ``1_0``, ``0x1``, ``inf``, ``nan``, ``１`` (fullwidth) and ``١``
    (Arabic-Indic), which Python's ``float()`` accepts, are one :class:`SpecError` naming ``what``."""
    if isinstance(text, str) and text.lstrip("+-").lower() in ("inf", "infinity", "nan"):
        raise SpecError(f"{what}: {_brief(text)} is not a finite number")
    if not isinstance(text, str) or not SIGNED_DECIMAL.fullmatch(text):
        raise SpecError(f"{what}: {_brief(text)} is not a number (ASCII digits, an optional '.' and "
                        f"exponent, as urdfdom reads them)")
    x = float(text)
    if not math.isfinite(x):
        raise SpecError(f"{what}: {_brief(text)} is not a finite number (out of the range of a double)")
    return x


def check_magnitude(value, field: str):
    """A numeric SymPy value must lie within the range of a double (``1e400`` is refused), and an exact
    rational's numerator and denominator have at most :data:`MAX_DIGITS` digits each
    (``((1+1/10**100)**100)**100`` is refused at its first power, before its digits explode)."""
    if not value.is_number or value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        return value
    for r in value.atoms(sp.Rational):
        if max(abs(r.p).bit_length(), r.q.bit_length()) > _MAX_BITS:
            raise SpecError(f"{field}: an exact number with more than {MAX_DIGITS} digits in its numerator or "
                            f"denominator")
    if value.is_Rational:           # integers compared exactly: no float overflow for 1/7**400
        big = abs(value.p) > _DOUBLE_MAX_INT * value.q
    else:
        try:
            z = complex(value)
        except (TypeError, ValueError, OverflowError):
            raise SpecError(f"{field}: a value out of the range of a double") from None
        big = not (math.isfinite(z.real) and math.isfinite(z.imag))
    if big:
        raise SpecError(f"{field}: a value out of the range of a double (about 1.8e308)")
    return value


def expanded_terms(e) -> int:
    """How many terms ``sympy.expand(e)`` would have, at most (sums, products, integer powers)."""
    if e.is_Add:
        return sum(expanded_terms(a) for a in e.args)
    if e.is_Mul:
        out = 1
        for a in e.args:
            out *= expanded_terms(a)
            if out > MAX_TERMS:
                return out
        return out
    if e.is_Pow and e.exp.is_Integer and int(e.exp) > 1:
        k = expanded_terms(e.base)
        return math.comb(int(e.exp) + k - 1, k - 1) if k > 1 else 1
    return 1


def _check_tree(tree, field):
    """Bound the size and the nesting of the parsed expression, without recursion."""
    count, stack = 0, [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise SpecError(f"{field}: expression too large (more than {MAX_NODES} operations and operands)")
        if depth > MAX_DEPTH:
            raise SpecError(f"{field}: expression nested too deeply (more than {MAX_DEPTH} levels)")
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))


_ALLOWED_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Load, ast.Call,
                  ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)


def parse_value(value, field: str, symbols: dict) -> sp.Expr:
    """Parse one spec value.

    ``symbols`` maps the declared parameter names to SymPy symbols.
    """
    if isinstance(value, bool) or value is None:
        raise SpecError(f"{field}: expected a number or an expression, got {value!r}")
    if isinstance(value, (int, float)):
        if isinstance(value, int) and abs(value) > DOUBLE_MAX:
            raise SpecError(f"{field}: a value out of the range of a double (about 1.8e308)")
        try:
            return number(value)
        except ValueError as exc:
            raise SpecError(f"{field}: {exc}") from None
    if not isinstance(value, str):
        raise SpecError(f"{field}: expected a number or an expression, got {type(value).__name__}")
    text = value.strip()
    if not text:
        raise SpecError(f"{field}: empty expression")
    if len(text) > MAX_TEXT:
        raise SpecError(f"{field}: expression too long (more than {MAX_TEXT} characters)")
    if _LONG_NUMBER.search(text):
        raise SpecError(f"{field}: a number with more than {MAX_DIGITS} digits")
    if _YAML11_NUMBER.fullmatch(text):
        raise SpecError(f"{field}: {_brief(value)} is not a decimal number (symkin reads YAML 1.2: no "
                        f"sexagesimal 1:30, no 1_0, 0x1F, 0o17, 0b11)")
    text = _LEADING_ZEROS.sub("", text)
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError):
        raise SpecError(f"{field}: cannot parse expression {_brief(value)}") from None
    except (RecursionError, MemoryError):
        raise SpecError(f"{field}: expression nested too deeply") from None
    _check_tree(tree, field)
    for node in ast.walk(tree):      # numbers as written in decimal: no 1_0, 0x10, 1j (Python-only syntax)
        if isinstance(node, ast.Constant) and type(node.value) in (int, float, complex):
            literal = ast.get_source_segment(text, node) or ""
            if not DECIMAL.fullmatch(literal):
                raise SpecError(f"{field}: {_brief(literal)} is not a decimal number (digits, '.', 'e')")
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
    if expanded_terms(result) > MAX_TERMS:
        raise SpecError(f"{field}: the expression expands to more than {MAX_TERMS} terms")
    if result.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise SpecError(f"{field}: division by zero or an infinite value")
    if result.has(sp.I) or (result.is_number and result.is_real is False):
        raise SpecError(f"{field}: {_brief(value)} is not a real number")
    if result.is_number and not math.isfinite(float(result)):
        raise SpecError(f"{field}: {_brief(value)} is out of the range of a double")   # 1e308*10
    return result


def _brief(value):
    text = repr(value)
    return text if len(text) <= 60 else text[:56] + " ..."


def _build(node, field, symbols):
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise SpecError(f"{field}: only numbers are allowed as constants, got {node.value!r}")
        if isinstance(node.value, int) and abs(node.value) > DOUBLE_MAX:
            raise SpecError(f"{field}: a value out of the range of a double (about 1.8e308)")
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
        if isinstance(node.op, ast.Pow) and right.is_number and abs(float(right)) > MAX_EXPONENT:
            raise SpecError(f"{field}: exponent too large (at most {MAX_EXPONENT})")
        try:
            out = _BINOPS[type(node.op)](left, right)
        except ZeroDivisionError:
            raise SpecError(f"{field}: division by zero") from None
        if isinstance(node.op, ast.Pow) and any(p.exp.is_number and abs(p.exp) > MAX_EXPONENT
                                                for p in out.atoms(sp.Pow)):
            raise SpecError(f"{field}: exponent too large (at most {MAX_EXPONENT}, powers of powers included)")
        return check_magnitude(out, field)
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
        return check_magnitude(_FUNCTIONS[name](_build(node.args[0], field, symbols)), field)
    if isinstance(node, ast.Attribute):
        raise SpecError(f"{field}: attribute access is not allowed")
    raise SpecError(f"{field}: {type(node).__name__.lower()} is not allowed in an expression")
