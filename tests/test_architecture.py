"""The layout the project promises, checked over the source itself (docs/architecture.md).

* no import cycle between packages: every import, at module level or inside a function, read from
  the syntax trees; a node is a subpackage of ``symkin`` (``symkin.codegen``, with everything below
  it) or one module at the top (``symkin.model``); ``symkin`` itself is the public facade;
* CasADi is imported only by the engines, the builders of CasADi functions and NLPs, and code
  generation (the list below: a new importer must be added here, on purpose);
* the export CLI's walk from ``commands/export.py`` to the written files never climbs back into a
  package it has called down from (traced call by call);
* one compile-and-cache step (``toolchain.cached_build``, its one-file form ``build_cached``) in one
  cache folder, used by the exports too;
* the root holds the entry points (:data:`ENTRY_POINTS`) and leaves only: every other top-level
  module imports nothing from symkin but other leaves (and the engine interface), and is shared by
  at least two users (a helper with one user lives in that user's package);
* the README's layout names every package and folder there is, and nothing that is not; a dotted
  ``symkin.x.y`` in the code or the docs names something that exists.
"""
from __future__ import annotations

import ast
import functools
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "symkin"

#: imports the syntax tree cannot see: ``cli.build_parser`` loads each subcommand by name
DYNAMIC = {"symkin.cli": ["symkin.commands"]}

#: the modules outside ``symkin/engines/`` that may import casadi, and why
CASADI_IMPORTERS = {
    # the builders of the quantities' CasADi Functions (declared in symkin.quantities)
    "symkin.functions", "symkin.kinematics.builders", "symkin.kinematics.sx", "symkin.dynamics.builders",
    "symkin.dynamics.derivative_builders", "symkin.dynamics.centroidal", "symkin.constraints.builders",
    "symkin.identification.regressor",
    "symkin.identification.base_parameters",
    # builders of solvers: the IK step and NLPs, the planner's NLP, identification's programs
    "symkin.inverse_kinematics.compiled", "symkin.inverse_kinematics.nlp", "symkin.inverse_kinematics.solver",
    "symkin.inverse_kinematics.multi", "symkin.inverse_kinematics.multi_step",
    "symkin.optimal_control.dynamics", "symkin.optimal_control.planner",
    "symkin.identification.excitation",
    # the model checks build their identities (M-dot - 2C skew, ...) as CasADi Functions
    "symkin.checks",
    # CasADi externals (toolchain.compiled_functions) and their block evaluation over a log
    "symkin.toolchain", "symkin.batch",
}


def _modules() -> dict:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


@functools.lru_cache(maxsize=None)
def _tree(path: Path) -> ast.Module:
    """The syntax tree of one file (parsed once for all the checks)."""
    return ast.parse(path.read_text(encoding="utf-8"))


@functools.lru_cache(maxsize=None)
def _imports(name: str, path: Path) -> tuple:
    """``(imported module, line)`` for every import in the file, module and function level."""
    return tuple(_scan(name, path))


def _scan(name: str, path: Path):
    tree = _tree(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            for a in node.names:
                full = f"{mod}.{a.name}"
                yield (full if full in MODULES else mod), node.lineno
    for target in DYNAMIC.get(name, ()):
        yield target, 0


def _node(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "symkin"
    if (PACKAGE / parts[1]).is_dir():
        return "symkin." + parts[1]
    return module


def _package_graph():
    """``{package: {package it imports: the first such import}}`` (a fresh copy: callers may edit it)."""
    return {a: dict(b) for a, b in _graph().items()}


@functools.lru_cache(maxsize=None)
def _graph():
    edges = {}
    for name, path in MODULES.items():
        for target, line in _imports(name, path):
            if target.split(".")[0] != "symkin":
                continue
            a, b = _node(name), _node(target)
            if a != b:
                edges.setdefault(a, {}).setdefault(b, f"{name}:{line} imports {target}")
    return edges


def _cycles(edges):
    """The strongly connected components with more than one node (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in list(edges):
        if v not in index:
            visit(v)
    return out


def test_the_import_scan_sees_imports_at_every_level():
    edges = _package_graph()
    assert "symkin.codegen" in edges["symkin.commands"]                     # inside functions (lazy)
    assert "symkin.inverse_kinematics" in edges["symkin.codegen"]             # at module level
    assert _cycles({"a": {"b": ""}, "b": {"c": ""}, "c": {"a": ""}, "d": {"a": ""}}) == [["a", "b", "c"]]


def test_every_import_of_symkin_names_a_module_that_exists():
    """The moved flat paths of 0.1 (``symkin.fileio``, ``symkin.spec``, ...) are gone: nothing imports them."""
    stale = sorted(f"{name}:{line} imports {target}" for name, path in MODULES.items()
                   for target, line in _imports(name, path)
                   if target.split(".")[0] == "symkin" and target not in MODULES)
    assert not stale, "imports of modules that do not exist:\n" + "\n".join(stale)


#: the top-level modules that are not leaves: the entry points, which reach down into the packages
ENTRY_POINTS = {
    "symkin.robot": "Robot: its methods reach every quantity, the report and the exports",
    "symkin.functions": "a quantity's name -> its CasADi Function (imports every builder to register it)",
    "symkin.cli": "the command line (loads commands/)",
    "symkin.__main__": "python -m symkin",
}
#: the one package the leaves may import: the engine interface (it imports leaves only)
LEAF_PACKAGES = {"symkin.engines"}


def _root_modules():
    return sorted(n for n, p in MODULES.items() if n.count(".") == 1 and p.name != "__init__.py")


def test_the_root_holds_entry_points_and_shared_leaves():
    """A top-level module is an entry point or a leaf: it imports from symkin only other leaves (and
    ``engines/``), and at least two others use it -- with one user it moves into that user's package."""
    edges = _package_graph()
    roots = _root_modules()
    assert set(ENTRY_POINTS) <= set(roots), f"entry points that are gone: {sorted(set(ENTRY_POINTS) - set(roots))}"
    leaves = set(roots) - set(ENTRY_POINTS)
    allowed = leaves | LEAF_PACKAGES
    climbing = [f"{leaf} is no leaf: {why}" for leaf in sorted(allowed) for target, why in edges.get(leaf, {}).items()
                if target not in allowed]
    assert climbing == [], "top-level modules that import more than leaves (move them next to their users, " \
        "or split off the part that does):\n" + "\n".join(climbing)
    users = {leaf: sorted(a for a in edges if leaf in edges[a]) for leaf in leaves}
    lonely = [f"{leaf} (used only by {u or 'nobody'})" for leaf, u in sorted(users.items()) if len(u) < 2]
    assert lonely == [], "top-level helpers with one user belong in that user's package: " + ", ".join(lonely)


def test_no_import_cycle_between_packages():
    edges = _package_graph()
    cycles = _cycles(edges)
    detail = ["%s: %s" % (" <-> ".join(c), "; ".join(edges[a][b] for a in c for b in c if b in edges.get(a, {})))
              for c in cycles]
    assert not cycles, "import cycles between packages:\n" + "\n".join(detail)


def test_casadi_is_imported_only_by_engines_builders_and_codegen():
    users = {name for name, path in MODULES.items()
             if any(t.split(".")[0] == "casadi" for t, _ in _imports(name, path))}
    allowed = {n for n in users if n.startswith(("symkin.engines", "symkin.codegen"))} | CASADI_IMPORTERS
    assert users - allowed == set(), f"casadi imported outside engines/builders/codegen: {sorted(users - allowed)}"
    assert "symkin.quantities" not in users                                  # the table is CasADi-free
    assert CASADI_IMPORTERS <= users, f"listed but no longer importing casadi: {sorted(CASADI_IMPORTERS - users)}"


#: packages a walk passes through by design in both directions: the model's memo calls the compute
#: function it is given, and the engines run the callables of lie.py (callbacks, not climbing back)
TRANSPARENT = {"model", "robot", "engines", "lie"}


_PREFIX = str(PACKAGE) + "/"


def _package_of(filename: str, _seen={}):          # noqa: B006 - a cache: called for every call traced
    if filename not in _seen:
        rel = filename[len(_PREFIX):].split("/") if filename.startswith(_PREFIX) else None
        _seen[filename] = None if rel is None else (rel[0][:-3] if len(rel) == 1 else rel[0])
    return _seen[filename]


def test_the_export_walk_never_climbs_back(tmp_path, monkeypatch):
    """``symkin export`` (every target, the core functions and both IK fragments), traced: no call
    enters a package that is already below another one on the call stack."""
    from symkin.cli import main
    import symkin
    symkin.load("planar2r")                       # loading is not the walk
    stack, back = [], set()

    def profile(frame, event, arg):
        pkg = _package_of(frame.f_code.co_filename)
        if pkg is None or pkg in TRANSPARENT:
            return
        if event == "call":
            if pkg in stack and stack[-1] != pkg:
                back.add(" > ".join(stack[stack.index(pkg):] + [pkg]) + f" ({frame.f_code.co_name})")
            stack.append(pkg)
        elif event == "return" and stack and stack[-1] == pkg:
            stack.pop()

    sys.setprofile(profile)
    try:
        rc = main(["export", "planar2r", "--out", str(tmp_path / "out"), "--no-build",
                   "--functions", "fk,jacobian,M,tau,ik,ik_all"])
    finally:
        sys.setprofile(None)
    assert rc == 0
    assert "commands" in str(stack) or not stack                       # the trace ran (and unwound)
    assert not back, "the export walk climbs back:\n" + "\n".join(sorted(back))


def test_one_compile_and_cache_step(tmp_path, monkeypatch):
    from symkin import toolchain
    if toolchain.find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("SYMKIN_CACHE", str(tmp_path))
    assert toolchain.cache_dir() == tmp_path
    src = "double twice(double x) { return 2 * x; }\n"
    lib = toolchain.build_cached(src, "twice", ["-O1", "-fPIC", "-shared"])
    assert lib.parent.parent == tmp_path and lib.parent.name.startswith("twice_") and lib.is_file()
    stamp = lib.stat().st_mtime_ns
    assert toolchain.build_cached(src, "twice", ["-O1", "-fPIC", "-shared"]) == lib     # built once
    assert lib.stat().st_mtime_ns == stamp
    assert toolchain.build_cached(src, "twice", ["-O2", "-fPIC", "-shared"]) != lib     # flags are in the key
    import ctypes
    f = ctypes.CDLL(str(lib)).twice
    f.restype, f.argtypes = ctypes.c_double, [ctypes.c_double]
    assert f(1.25) == 2.5
    with pytest.raises(RuntimeError, match="compiling broken failed"):
        toolchain.build_cached("this is not C", "broken", ["-fPIC", "-shared"])
    built = [p.name for p in tmp_path.iterdir() if not p.name.endswith(".lock")]    # the builds' locks stay
    assert sorted(n.split("_")[0] for n in built) == ["twice", "twice"]   # no half-built file
    users = [n for n, p in MODULES.items() if n != "symkin.toolchain"
             and re.search(r"\bsubprocess\.run\(\[cc\b|\[cc, \*", p.read_text(encoding="utf-8"))]
    users += [n for n, p in MODULES.items() if n.startswith("symkin.codegen")
              and any(t == "subprocess" for t, _ in _imports(n, p))]               # make runs in the toolchain too
    assert users == [], f"compiling outside toolchain.cached_build: {users}"
    cache = [n for n, p in MODULES.items() if re.search(r"environ[^\n]*SYMKIN_CACHE", p.read_text(encoding="utf-8"))]
    assert cache == ["symkin.toolchain"], cache


def _layout_block() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"^## Layout\n+```\n(.*?)^```", text, re.S | re.M)
    assert m, "README.md lost its ## Layout block"
    return m.group(1)


def test_the_readme_layout_is_the_tree():
    block = _layout_block()
    # the first column of each entry (continuation lines are indented under the description)
    heads = [re.split(r"\s{2,}", line.strip())[0] for line in block.splitlines()
             if line.strip() and len(line) - len(line.lstrip()) < 8]
    folders = {t[:-1] for h in heads for t in h.split() if t.endswith("/")}
    packages = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    top = {p.name for p in ROOT.iterdir() if p.is_dir() and not p.name.startswith((".", "_"))
           and p.name not in ("build",) and not p.name.endswith(".egg-info")}
    assert packages - folders == set(), f"packages missing from the README layout: {sorted(packages - folders)}"
    assert top - folders == set(), f"folders missing from the README layout: {sorted(top - folders)}"
    assert folders - packages - top == set(), f"the layout names folders that do not exist: {sorted(folders - packages - top)}"
    roots = {p.stem for p in PACKAGE.glob("*.py") if not p.name.startswith("_")}
    named = {t[:-3] for h in heads for t in h.split() if t.endswith(".py")}
    assert roots - named == set(), f"top-level modules missing from the README layout: {sorted(roots - named)}"
    anywhere = {p.stem for p in PACKAGE.rglob("*.py")}
    assert named - anywhere == set(), f"the layout names modules that do not exist: {sorted(named - anywhere)}"


def test_no_private_name_is_imported_across_packages():
    """``from .x import _helper`` only inside one package (or one top-level module): a name another
    package needs is public."""
    found = []
    for name, path in MODULES.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("symkin")):
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module
                for a in node.names:
                    private = a.name.startswith("_") and not a.name.startswith("__")
                    if private and _node(mod) != _node(name):
                        found.append(f"{name} imports {mod}.{a.name}")
    assert found == [], "private names imported across packages:\n" + "\n".join(sorted(set(found)))


def test_an_export_builds_through_the_one_cache(tmp_path, monkeypatch):
    """``symkin export`` runs its ``make`` through ``toolchain.cached_build``: the libraries land in the
    one cache folder (the suite's, tests/conftest.py), an unchanged export copies them back instead of
    compiling, and the exported folder keeps its Makefile and CMake build."""
    from symkin import toolchain
    from symkin.cli import main
    import shutil
    if toolchain.find_compiler() is None or shutil.which("make") is None:
        pytest.skip("no C compiler or make")
    runs = []
    real = toolchain.subprocess.run

    def counting(cmd, *a, **k):
        runs.append(Path(cmd[0]).name)
        return real(cmd, *a, **k)

    monkeypatch.setattr(toolchain.subprocess, "run", counting)
    args = ["export", "planar2r", "--functions", "fk", "--target", "c", "--name", "cache_probe"]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    made = runs.count("make")                          # 1, or 0 when an earlier run of the suite built it
    entries = [p for p in toolchain.cache_dir().iterdir() if p.name.startswith("export_cache_probe_")]
    assert entries and any((p / "libcache_probe.so").is_file() for p in entries)
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    assert runs.count("make") == made                  # reused, not compiled again
    for out in ("a", "b"):
        assert {"Makefile", "CMakeLists.txt", "libcache_probe.so"} <= {p.name for p in (tmp_path / out).iterdir()}
    assert (tmp_path / "a" / "libcache_probe.so").read_bytes() == (tmp_path / "b" / "libcache_probe.so").read_bytes()


def test_one_memo_idiom():
    """Every memo is a ``model.Memo`` read and filled by ``memo.get(key, compute)``: no ``memo[key]``,
    no ``if key not in memo`` (docs/architecture.md)."""
    pattern = re.compile(r"\b_?memo\[|\bif \w+ not in [\w.]*memo\b|\bif \w+ in [\w.]*memo:\n\s*return")
    found = [f"{n}:{text[:m.start()].count(chr(10)) + 1}" for n, p in MODULES.items() if n != "symkin.model"
             for text in [p.read_text(encoding="utf-8")] for m in pattern.finditer(text)]
    assert found == [], "memo read or filled without memo.get(key, compute): " + ", ".join(found)


def _names(body) -> dict:
    """The names a module or class body defines or imports: ``{name: its class body or None}``."""
    out = {}
    for node in body:
        if isinstance(node, ast.ClassDef):
            out[node.name] = node.body
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            out[node.name] = None
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            out.update({(a.asname or a.name).split(".")[0]: None for a in node.names})
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for target in (node.targets if isinstance(node, ast.Assign) else [node.target]):
                out.update({n.id: None for n in ast.walk(target) if isinstance(n, ast.Name)})
        elif isinstance(node, (ast.If, ast.Try)):
            out.update(_names(node.body + getattr(node, "orelse", []) + getattr(node, "finalbody", [])))
    return out


def _listed(tree) -> set:
    """The strings of a module's ``__all__`` and the keys of its ``_LAZY`` table (literals)."""
    out = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") in ("__all__", "_LAZY") for t in node.targets):
            values = node.value.keys if isinstance(node.value, ast.Dict) else getattr(node.value, "elts", [])
            out |= {v.value for v in values if isinstance(v, ast.Constant)}
    return out


def _resolves(ref: str) -> bool:
    parts = ref.split(".")
    i = max(k for k in range(1, len(parts) + 1) if ".".join(parts[:k]) in MODULES)
    scope = _names(_tree(MODULES[".".join(parts[:i])]).body)
    for k, part in enumerate(parts[i:]):
        if part not in scope:                                 # a lazy facade (PEP 562) serves what it lists
            return k == 0 and "__getattr__" in scope and part in _listed(_tree(MODULES[".".join(parts[:i])]))
        if scope[part] is None:
            return True                                       # a function or value: its attributes are not read
        scope = _names(scope[part])
    return True


def test_the_docs_name_modules_and_functions_that_exist():
    """``symkin.x.y`` in a docstring, a comment or the docs names a module, class, function or value
    that exists (a moved function leaves no stale path behind), read from the syntax trees."""
    texts = [(n, p.read_text(encoding="utf-8")) for n, p in MODULES.items()]
    texts += [(str(p.relative_to(ROOT)), p.read_text(encoding="utf-8"))
              for p in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]]
    stale = sorted({f"{where}: {m.group(1)}" for where, text in texts
                    for m in re.finditer(r"`{1,2}~?(symkin(?:\.[A-Za-z_]\w*)+)", text)
                    if not _resolves(m.group(1)) and m.group(1) not in ("symkin.spec", "symkin.fileio")})
    assert stale == [], "names of things that do not exist:\n" + "\n".join(stale)
