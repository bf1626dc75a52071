"""The README's two set-up commands are what a new user and CI run (issue: the README's test command
passes on a fresh machine).

* CI's command is the README's, word for word (``.ci/run`` reads it from the README);
* every third-party module that symkin or the tests import is installed by ``pip install -e '.[test]'``
  (a core dependency or the ``test`` extra), or the tests that need it skip with the reason shown;
* a fresh venv from a clean copy of the repository installs with the README's install command and
  plain ``pytest`` (no ``python -m``, so the working directory is not on ``sys.path``) collects every
  test of this run;
* the command line and ``import symkin`` start without SymPy, CasADi or matplotlib (the start-up
  time is measured in bench/, never here).
"""
from __future__ import annotations

import ast
import functools
import os
import re
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

import conftest

ROOT = Path(__file__).resolve().parents[1]


def _readme_block(title):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(re.escape(title) + r"[^\n]*\n+```sh\n(.+?)\n```", text, re.S)
    assert m, f"README.md has no sh block under {title!r}"
    return m.group(1).strip()


def test_ci_runs_the_readme_test_command_word_for_word():
    command = _readme_block("Install and run the tests")
    printed = subprocess.run([sys.executable, str(ROOT / ".ci" / "readme_command.py")], capture_output=True,
                             text=True, check=True).stdout.strip()
    assert printed == command == "pip install -e '.[test]' && pytest -q"
    run = (ROOT / ".ci" / "run").read_text()
    code = [line.strip() for line in run.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    assert code[-1] == command                        # the last thing CI does is the README's command
    assert 'readme="$(python3 .ci/readme_command.py)"' in run and f'[ "$readme" != "{command}" ]' in run
    # nothing before it installs symkin or runs the tests (only system packages)
    assert not any("pytest" in line or "pip install" in line for line in code[:-1] if "readme" not in line), code


# ---------------------------------------------------------------------------- dependencies


def _requirement_names(reqs):
    return {re.split(r"[\s<>=!~\[;]", r, maxsplit=1)[0].lower().replace("_", "-") for r in reqs}


def _installed_by_the_readme():
    tomllib = pytest.importorskip("tomllib", reason="reads pyproject.toml with Python 3.11's tomllib")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return _requirement_names(project["dependencies"] + project["optional-dependencies"]["test"])


#: modules the tests use only where installed: each test that needs one skips with the reason shown
#: (pytest.importorskip), and the README's command does not install them (heavy or not on every machine)
OPTIONAL = {"roboticstoolbox", "torch", "jax", "jaxlib", "adam", "dask", "distributed", "pyarrow", "ikpy",
            "spatialmath"}


#: modules installed under another distribution's name, or by a dependency that requires them
ALIASES = {"pinocchio": "pin", "mpmath": "sympy", "PIL": "matplotlib", "yaml": "pyyaml", "markdown_it": "markdown-it-py"}


#: the fields of a node that hold statements (an import is a statement: it sits in one of these lists,
#: never inside an expression), and the except/case clauses that hold them in turn
_BLOCKS = ("body", "orelse", "finalbody", "handlers", "cases")


@functools.lru_cache(maxsize=None)
def _imports(path):
    """Top-level module names imported by ``path``: ``(name, guarded)``, guarded when inside a
    ``try`` or a function (imported only when the code that needs it runs). Parsed once per file
    (two tests read the tests' imports); the walk visits the statement lists alone."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []

    def visit(node, guarded):
        for field in _BLOCKS:
            for child in getattr(node, field, ()):
                g = guarded or isinstance(child, (ast.Try, ast.FunctionDef, ast.AsyncFunctionDef))
                if isinstance(child, ast.Import):
                    found.extend((a.name.split(".")[0], guarded) for a in child.names)
                elif isinstance(child, ast.ImportFrom) and child.level == 0 and child.module:
                    found.append((child.module.split(".")[0], guarded))
                visit(child, g)
    visit(tree, False)
    return tuple(found)


def _third_party(module):
    if module in sys.stdlib_module_names or module in ("symkin", "tests", "helpers", "robot_data", "run_once", "conftest",
                                                        "__future__"):
        return False
    return not (ROOT / "tests" / f"{module}.py").exists()


def test_every_module_the_code_and_tests_import_is_installed_by_the_readme_command():
    installed = _installed_by_the_readme()
    dists = metadata.packages_distributions()
    missing = []
    for path in sorted(list((ROOT / "symkin").rglob("*.py")) + list((ROOT / "tests").glob("*.py"))):
        for module, _guarded in _imports(path):
            if not _third_party(module) or module in OPTIONAL:
                continue
            names = {d.lower().replace("_", "-") for d in dists.get(module, [module])} | {ALIASES.get(module, module)}
            if not names & installed:
                missing.append(f"{path.relative_to(ROOT)}: {module} ({', '.join(sorted(names))})")
    assert not missing, "not installed by pip install -e '.[test]':\n" + "\n".join(sorted(set(missing)))


def test_optional_modules_are_skipped_with_a_reason_not_failed():
    """A test file that imports an optional module does so through pytest.importorskip (or inside a
    guarded block), never at its top level."""
    bad = []
    for path in sorted((ROOT / "tests").glob("*.py")):
        for module, guarded in _imports(path):
            if module in OPTIONAL and not guarded:
                bad.append(f"{path.name}: import {module}")
    assert not bad, bad


# ---------------------------------------------------------------------------- start-up

LIGHT = ("sympy", "casadi", "matplotlib", "scipy", "pinocchio", "mujoco")


@pytest.mark.parametrize("code", [
    "import symkin",
    "from symkin.cli import main; main(['--help'])",
    "from symkin.cli import main; main(['robots'])",
])
def test_the_command_line_and_the_package_start_without_the_heavy_libraries(code):
    probe = (f"import sys\ntry:\n    {code}\nexcept SystemExit:\n    pass\n"
             f"print('LOADED:' + ' '.join(m for m in {LIGHT!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.returncode == 0, out.stderr
    loaded = out.stdout.strip().splitlines()[-1]
    assert loaded == "LOADED:", f"{code}: imported {loaded[7:]}"


def test_the_lazy_names_of_the_package_are_the_documented_ones():
    import symkin
    for name in symkin.__all__:
        assert getattr(symkin, name) is not None, name
    assert symkin.load("planar2r").n == 2
    with pytest.raises(AttributeError):
        symkin.no_such_name  # noqa: B018


# ---------------------------------------------------------------------------- a fresh venv


def _clean_copy(dest):
    """The files git tracks (a fresh clone's content, with this checkout's uncommitted edits)."""
    if shutil.which("git") and (ROOT / ".git").exists():
        files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                               capture_output=True, check=True).stdout.split(b"\0")
        for f in filter(None, files):
            src = ROOT / f.decode()
            if src.is_file():
                (dest / f.decode()).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest / f.decode())
    else:
        shutil.copytree(ROOT, dest, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns(".git", "__pycache__", "*.egg-info", ".pytest_cache", "build"))


@pytest.mark.skipif(sys.version_info < (3, 11), reason="python -P (no working directory on sys.path) needs 3.11")
def test_a_fresh_venv_installs_with_the_readme_command_and_plain_pytest_collects_every_test(tmp_path, request):
    """The README's install command in a new venv that also sees the packages of the environment
    running this test (so the dependencies are reused, and it is quick; the test above checks that
    [test] names them all),
    then the README's test command's collection step, run the way the ``pytest`` script runs it.

    What it leaves out costs CPU and checks nothing here (about 15 CPU-s of the test's 27):
    the venv gets no pip of its own (``--without-pip``: ensurepip unpacks and byte-compiles a
    second copy of pip, 5 CPU-s; ``python -m pip`` in the venv is the environment's pip, which
    installs into the venv all the same); pip does not list the conflicts among the environment's
    170-odd packages after the install (``--no-warn-conflicts``: nothing reads that warning); and
    the collection does not rewrite the asserts of the 100-odd test modules (``--assert=plain``,
    8 CPU-s: which tests exist does not depend on how their asserts report a failure; the run of
    the README's command rewrites them)."""
    copy = tmp_path / "symkin"
    copy.mkdir()
    _clean_copy(copy)
    venv = tmp_path / "venv"
    inside_a_venv = sys.prefix != sys.base_prefix
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", *([] if inside_a_venv else ["--system-site-packages"]),
                    str(venv)], check=True)
    py = venv / "bin" / "python"
    if inside_a_venv:
        # the new venv sees the packages of the venv running this test (their .pth files processed, as
        # in that venv), after its own, not those of the base interpreter: both collect the same tests
        purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                 capture_output=True, text=True, check=True).stdout.strip()
        import site
        lines = [f"import site; site.addsitedir({p!r})\n" for p in site.getsitepackages() if os.path.isdir(p)]
        Path(purelib, "zz_environment_under_test.pth").write_text("".join(lines))
    install = _readme_block("Install and run the tests").split("&&")[0].split()
    assert install[:2] == ["pip", "install"]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(PIP_DISABLE_PIP_VERSION_CHECK="1", PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}")
    proc = subprocess.run([str(py), "-m", *[a.strip("'") for a in install], "-q", "--no-warn-conflicts"],
                          cwd=copy, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    # `pytest` runs as a script: python -P keeps the working directory off sys.path as the script does
    # (-n 0: collected once in this process, not once per pytest-xdist worker: the count is the same)
    proc = subprocess.run([str(py), "-P", "-m", "pytest", "--collect-only", "-q", "-n", "0", "-p", "no:cacheprovider",
                           "--assert=plain"], cwd=copy,
                          env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    m = re.search(r"^(\d+) tests? collected", proc.stdout, re.M)
    assert m, proc.stdout[-2000:]
    found = subprocess.run([str(py), "-P", "-c", "import symkin; print(symkin.__file__)"], cwd=tmp_path, env=env,
                           capture_output=True, text=True).stdout.strip()
    assert found.startswith(str(copy)), found           # the copy's symkin, not this checkout's
    assert int(m.group(1)) == _whole_collection(request, env)


def _whole_collection(request, env):
    """How many tests this checkout has: this run's own collection when it collected them all (the
    default paths, nothing deselected), else a collection of this checkout by the interpreter running
    the tests."""
    config = request.config
    whole = ([str(Path(a)) for a in config.args] in ([], [str(ROOT / "tests")], ["tests"])
             and not config.option.keyword and not config.option.markexpr
             and config.stash.get(conftest.DESELECTED, 0) == 0)
    if whole:
        return len(request.session.items)
    here = subprocess.run([sys.executable, "-P", "-m", "pytest", "--collect-only", "-q", "-n", "0", "-p",
                           "no:cacheprovider", "--assert=plain"],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    n = re.search(r"^(\d+) tests? collected", here.stdout, re.M)
    assert here.returncode == 0 and n, here.stdout[-2000:] + here.stderr[-2000:]
    return int(n.group(1))
