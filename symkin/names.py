"""The naming rules: one place for every name a user gives symkin (robot, joints, parameters, ``--name``).

* **Robot names** (:data:`ROBOT_NAME`): a letter, then letters, digits and *single* underscores, not
  ending in ``_``, at most :data:`MAX_ROBOT_NAME` characters -- ``ur5``, ``panda_arm``. Every backend
  takes them and the names built from them: CasADi (``NAME_fk``: no leading, doubled or trailing
  underscore), C (``NAME_fk``, ``SYMKIN_NAME_H``: no reserved ``_X`` / ``__`` identifier) and Python
  (``import NAME``). A spec's ``name`` must follow the rule; a URDF's ``<robot name>`` is turned into
  such a name by :func:`sanitize_robot_name` (``2dof_planar`` -> ``robot_2dof_planar``).
* **Exported names** (:func:`check_export_name`): a robot name that is also not a Python keyword,
  not a C keyword or C standard-library name, not the name of a system library (``m`` would build
  ``libm.so``), and not -- ignoring case -- the name of a Python module of the standard library or
  installed (``numpy``, ``sys``, ``casadi``, ...), which ``import NAME`` would shadow or be shadowed by.
* **Joint and parameter names** (:func:`check_model_names`): none may be a reserved name
  (:data:`RESERVED`: what spec expressions and printed equations already use), a parameter may not
  share a name with a joint, nor print like the trig shorthand (``c_1``, ``s12``: :func:`shorthand_clash`),
  and no two joints may print alike (:func:`printable`).

Symbols are never looked up by these names (see :mod:`symkin.symbols`); the rules keep the printed
equations and the generated code unambiguous.
"""
from __future__ import annotations

import keyword
import os
import re
import sys
import unicodedata

from .errors import SpecError, UserError

ROBOT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z0-9]+)*\Z")
MAX_ROBOT_NAME = 64
ROBOT_NAME_RULE = ("a letter, then letters, digits and single underscores, not ending in '_', "
                   f"at most {MAX_ROBOT_NAME} characters")

#: names with a fixed meaning in spec expressions and in the printed equations
RESERVED = {
    "pi": "the constant π of spec expressions",
    "sqrt": "a function of spec expressions", "sin": "a function of spec expressions",
    "cos": "a function of spec expressions", "tan": "a function of spec expressions",
    "g": "the gravity vector g(q) of the equations of motion",
    "t": "time, in the printed equations",
}

C_KEYWORDS = frozenset("""auto break case char const continue default do double else enum extern float for goto
if inline int long register restrict return short signed sizeof static struct switch typedef union unsigned
void volatile while bool true false alignas alignof constexpr nullptr static_assert thread_local typeof
asm fortran""".split())

#: the C standard headers (without ``.h``) and the identifiers of the C standard library a program is
#: likely to meet next to the generated code (functions, macros and types of libc and libm)
C_STDLIB = frozenset("""assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal
stdalign stdarg stdatomic stdbool stddef stdint stdio stdlib stdnoreturn string tgmath threads time uchar wchar
wctype abort abs acos acosh asin asinh atan atan2 atanh atexit atof atoi atol bsearch calloc cbrt ceil clock
copysign cos cosh div erf erfc exit exp exp2 expm1 fabs fclose fdim feof ferror fflush fgetc fgets floor fma
fmax fmin fmod fopen fprintf fputc fputs fread free frexp fscanf fseek ftell fwrite getc getchar getenv gets
hypot ilogb isalnum isalpha isdigit isinf isnan isspace labs ldexp lgamma llabs llrint llround log log10 log1p
log2 logb longjmp lrint lround main malloc memchr memcmp memcpy memmove memset modf nan nearbyint nextafter
perror pow printf putc putchar puts qsort raise rand realloc remainder remove rename rewind rint round scanf
setbuf setlocale signbit sin sinh snprintf sprintf sqrt srand sscanf strcat strchr strcmp strcpy strerror
strlen strncat strncmp strncpy strrchr strstr strtod strtok strtol strtoul system tan tanh tgamma tmpfile
trunc ungetc vprintf va_list size_t ptrdiff_t wchar_t FILE NULL EOF errno_t jmp_buf div_t clock_t time_t
EXIT_SUCCESS EXIT_FAILURE INFINITY NAN HUGE_VAL""".split())

#: system libraries that ``libNAME.so`` would collide with
SYSTEM_LIBRARIES = frozenset("c m dl rt pthread util crypt resolv gcc stdc python ffi z ssl".split())


def robot_name_problem(name) -> str | None:
    """What is wrong with ``name`` as a robot name (``None``: nothing)."""
    if not isinstance(name, str):
        return f"{name!r} is not a string"
    if len(name) > MAX_ROBOT_NAME:
        return f"{name[:20]!r}... is longer than {MAX_ROBOT_NAME} characters"
    if not ROBOT_NAME.match(name):
        return f"{name!r} is not a robot name ({ROBOT_NAME_RULE})"
    return None


def check_robot_name(name, field: str = "name"):
    """``name`` unchanged when it follows :data:`ROBOT_NAME`, else :class:`SpecError` naming ``field``."""
    problem = robot_name_problem(name)
    if problem:
        raise SpecError(f"{field}: {problem}")
    return name


def sanitize_robot_name(text, fallback: str = "robot") -> str:
    """Any text as a robot name: runs of other characters become one ``_``, no ``_`` at either end,
    ``robot_`` in front of a leading digit, cut to :data:`MAX_ROBOT_NAME` (``fallback`` when nothing is left).

    ``"2dof_planar"`` -> ``"robot_2dof_planar"``, ``" my  arm "`` -> ``"my_arm"``, ``"_a__b_"`` -> ``"a_b"``.
    """
    def clean(s):
        s = re.sub(r"[^A-Za-z0-9]+", "_", str(s or "")).strip("_")
        if s and s[0].isdigit():
            s = "robot_" + s
        return s[:MAX_ROBOT_NAME].rstrip("_")
    return clean(text) or clean(fallback) or "robot"


#: what generated modules import, always: never a name of an export
_ALWAYS_MODULES = ("numpy", "casadi", "sympy", "symkin", "ctypes")


def _module_search_path() -> list:
    """The folders of ``sys.path`` where an installed top-level module is found (not the current
    directory's: a previous export there is not an installed module)."""
    here = os.path.abspath(os.getcwd())
    return [p for p in sys.path if p and os.path.isdir(p) and os.path.abspath(p) != here]


def _folder_module_names(folder, lower: str) -> set:
    """The top-level modules of ``folder`` whose name is ``lower`` ignoring case, by the rule of
    :func:`pkgutil.iter_modules`: a module file (``NAME.py``, ``NAME.cpython-311-x86_64-linux-gnu.so``,
    ...) or a package folder (one holding an ``__init__``). Only the entries that start like ``lower``
    are examined: listing every installed module cost a small export a fifth of its rendering."""
    import inspect
    try:
        entries = sorted(os.listdir(folder))
    except OSError:
        return set()
    found = set()
    for fn in entries:
        if not fn.lower().startswith(lower):
            continue
        modname = inspect.getmodulename(fn)
        if modname == "__init__":
            continue
        if not modname and "." not in fn and os.path.isdir(os.path.join(folder, fn)):
            try:
                inside = os.listdir(os.path.join(folder, fn))
            except OSError:
                inside = []
            if not any(inspect.getmodulename(f) == "__init__" for f in inside):
                continue                      # not a package
            modname = fn
        if modname and "." not in modname and modname.lower() == lower:
            found.add(modname)
    return found


def is_python_module(name: str) -> bool:
    """Whether ``name``, ignoring case, names a module of the standard library, a built-in one or an
    installed top-level module (a file or package in a folder of ``sys.path``; not the current
    directory's)."""
    lower = str(name).lower()
    if lower in _ALWAYS_MODULES or any(m.lower() == lower for m in sys.stdlib_module_names) \
            or any(m.lower() == lower for m in sys.builtin_module_names):
        return True
    try:
        return any(_folder_module_names(folder, lower) for folder in _module_search_path())
    except OSError:
        return False


def export_name_problem(name) -> str | None:
    """What is wrong with ``name`` as the prefix of generated files and symbols (``None``: nothing)."""
    problem = robot_name_problem(name)
    if problem:
        return problem
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        return f"{name!r} is a Python keyword"
    if name in C_KEYWORDS:
        return f"{name!r} is a C keyword"
    if name in C_STDLIB:
        return f"{name!r} is a name of the C standard library"
    if name.lower() in SYSTEM_LIBRARIES:
        return f"lib{name}.so would collide with the system library lib{name.lower()}"
    if is_python_module(name):
        return (f"{name!r} is (ignoring case) the name of a Python module that `import {name}` "
                f"would shadow or be shadowed by")
    return None


def check_export_name(name) -> str:
    """``name`` when it can prefix generated files and symbols, else one :class:`UserError`."""
    problem = export_name_problem(name)
    if problem:
        raise UserError(f"cannot use {name!r} as the name of generated code: {problem}; "
                        f"pass --name (or rename the robot)")
    return name


def printable(name) -> str:
    """A name as one line of printable text, Unicode-normalised (NFKC): two names that give the same
    text would print alike (``'j 1'`` and ``'j\\t1'``, ``'ｊ1'`` and ``'j1'``)."""
    text = unicodedata.normalize("NFKC", str(name))
    return " ".join("".join(ch if ch.isprintable() else " " for ch in text).split())


def shorthand_clash(name):
    """``(printed, meaning)`` when parameter ``name`` would print like the trig shorthand of the
    equations -- ``c_1``, ``c1``, ``s12``, ``c_23``, ``c1_2`` (SymPy prints trailing digits and ``_``
    parts as a subscript) -- else None."""
    from sympy.printing.conventions import split_super_sub
    base, sup, sub = split_super_sub(str(name))
    if base not in ("c", "s") or sup or not sub or not all(x.isdigit() and x.isascii() for x in sub):
        return None
    digits = "".join(sub)
    func = "cos" if base == "c" else "sin"
    angle = " + ".join(f"q_{d}" for d in digits) if len(digits) > 1 else f"q_{digits}"
    meaning = f"{func}({angle})" if len(digits) > 1 else f"{func} q_{digits}"
    if len(digits) > 1:
        meaning += f" (or {func} q_{digits} on a robot of {digits} joints or more)"
    return f"{base}_{digits}", meaning


def check_model_names(joints, parameters=(), where: str = ""):
    """The joint and parameter name rules (module docstring); :class:`SpecError` names both sides.

    ``joints`` and ``parameters`` are ``[(field, name), ...]`` (``field`` as the message should say
    it: ``joints[1].name``, ``joint 'j1'``, ``parameters.a1``).
    """
    prefix = f"{where}: " if where else ""
    for field, name in list(joints) + list(parameters):
        if str(name) in RESERVED:
            raise SpecError(f"{prefix}{field}: {name!r} is reserved ({RESERVED[str(name)]}); rename it")
    seen = {}
    for field, name in joints:
        key = printable(name)
        if not key:
            raise SpecError(f"{prefix}{field}: {name!r} prints as nothing; give the joint a visible name")
        if key in seen:
            other_field, other = seen[key]
            raise SpecError(f"{prefix}{field}: {name!r} prints like {other_field} {other!r}; "
                            f"rename one of them")
        seen[key] = (field, name)
    for field, name in parameters:
        clash = shorthand_clash(name)
        if clash:
            raise SpecError(f"{prefix}{field}: parameter {name!r} prints as {clash[0]}, the shorthand of "
                            f"{clash[1]} in symkin's equations (c_i = cos q_i, s_ij = sin(q_i + q_j)); rename it")
        hit = seen.get(printable(name))
        if hit:
            raise SpecError(f"{prefix}{field}: parameter {name!r} has the name of {hit[0]} {hit[1]!r}; "
                            f"rename one of them")


__all__ = ["ROBOT_NAME", "RESERVED", "check_robot_name", "sanitize_robot_name", "robot_name_problem",
           "check_export_name", "export_name_problem", "check_model_names", "printable",
           "shorthand_clash"]
