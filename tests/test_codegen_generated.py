"""``generated/`` is current, and an export works from a wheel (non-editable) install and an editable one.

``generated/<robot>/`` holds the committed exports of the built-in robots; regenerating them
must give the same bytes. When this fails, the message shows the diff and the command that
refreshes them: ``python -m symkin.robots.refresh``.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import jinja2
import pytest

from symkin.robots import refresh

ROOT = Path(__file__).resolve().parents[1]


def test_generated_folder_is_current():
    diffs = refresh.differences(ROOT / "generated")
    assert not diffs, ("generated/ is stale; refresh it with `%s`\n\n%s" % (refresh.COMMAND, "\n".join(diffs)))


def test_the_templates_compiled_ahead_of_time_are_current():
    """``symkin/codegen/precompiled/`` holds jinja2's own compile of every template (refresh rewrites it)."""
    stale = refresh.module_differences()
    assert not stale, f"refresh them with `{refresh.COMMAND}`:\n" + "\n".join(stale)


def test_a_template_comes_from_its_module_only_when_made_from_the_same_text(monkeypatch, tmp_path):
    """The module of an unchanged template is used (no compile); an edited template is compiled from its
    new text, never rendered from the stale module; both render what compiling the text renders."""
    from symkin.codegen import render, template_modules
    # an empty cache folder: an earlier run's compiled copy of the edited text (jinja2's bytecode cache)
    # must not stand in for the compile this test watches for
    monkeypatch.setenv("SYMKIN_CACHE", str(tmp_path / "cache"))
    env = render.environment()
    source = (Path(str(render.template_root())) / "c_bench.c.j2").read_text(encoding="utf-8")
    fresh = render.environment.__wrapped__()          # a second environment: nothing cached yet
    compiled, original = [], jinja2.Environment.compile
    monkeypatch.setattr(jinja2.Environment, "compile", lambda self, *a, **k: compiled.append(a[1:2]) or original(self, *a, **k))
    t = fresh.get_template("c_bench.c.j2")
    assert compiled == [] and t.filename.endswith("t_c_bench_c.py")
    assert template_modules.load(env, "c_bench.c.j2", source + "x") is None
    edited = source.replace("{{ header }}", "{{ header }}\n/* edited */", 1)
    assert edited != source
    monkeypatch.setattr(render, "_load", lambda root, name: (edited, None, lambda: True) if name == "c_bench.c.j2"
                        else None)
    fresh2 = render.environment.__wrapped__()
    t2 = fresh2.get_template("c_bench.c.j2")
    assert compiled and not t2.filename.endswith(".py")
    ctx = dict(header="/* h */", name="r", macro="R", functions=[], n=2, nq=2, real="double", pool=64, param_names=[],
               max_out=4)
    assert "/* edited */" in t2.render(**ctx) and "/* edited */" not in t.render(**ctx)
    assert t.render(**ctx) == fresh.template_class.from_code(fresh, original(fresh, source, "c_bench.c.j2"),
                                                             fresh.make_globals(None)).render(**ctx)


def test_generated_folder_holds_sources_only():
    ignore = (ROOT / "generated" / ".gitignore").read_text()
    for pattern in ("*.so", "*.o"):
        assert pattern in ignore.split()
    tracked = subprocess.run(["git", "ls-files", "generated"], cwd=ROOT, capture_output=True, text=True)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    assert not [f for f in tracked.stdout.split() if f.endswith((".so", ".o"))]


def _source_copy(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        if (ROOT / name).exists():
            shutil.copy(ROOT / name, src / name)
    for name in ("symkin", "templates"):
        shutil.copytree(ROOT / name, src / name, symlinks=True, ignore=shutil.ignore_patterns("__pycache__"))
    return src


def _venv(root: Path) -> Path:
    """A venv that sees the packages installed here (sympy, casadi, setuptools) but not symkin's own
    editable install: its site-packages comes first on sys.path, so the symkin installed into it wins."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", "--system-site-packages", str(root)], check=True)
    return root / "bin" / "python"


def _pip_install(py: Path, *args) -> None:
    run = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps",
                          "--no-index", "--no-build-isolation", *args], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, (run.stdout + run.stderr)[-3000:]


WHERE = ("import sys, symkin; from symkin.codegen.render import template_root; "
         "print(symkin.__file__); print(template_root())")


def test_export_from_a_wheel_installed_in_a_venv(tmp_path):
    """Build the wheel from a copy of the sources (offline: the setuptools installed here), install it
    in a venv, and export from there: the top-level templates/ ships inside the package as
    symkin/_templates/, and the files equal generated/ byte for byte."""
    src = _source_copy(tmp_path)
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-index", "--no-build-isolation",
                            "-q", "-w", str(tmp_path / "w"), str(src)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, (build.stdout + build.stderr)[-3000:]
    wheel = next((tmp_path / "w").glob("symkin-*.whl"))
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    templates = sorted(p.name for p in (ROOT / "templates").glob("*.j2"))
    assert templates
    assert sorted(n.split("/")[-1] for n in names if n.startswith("symkin/_templates/")) == templates
    assert not [n for n in names if n.startswith("templates/")]
    py = _venv(tmp_path / "env")
    _pip_install(py, str(wheel))
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          check=True, capture_output=True, text=True).stdout.strip()
    where = subprocess.run([str(py), "-I", "-c", WHERE], cwd=tmp_path, capture_output=True, text=True)
    assert where.returncode == 0, where.stderr
    module, root = where.stdout.split()
    assert module.startswith(site) and root == str(Path(site) / "symkin" / "_templates")
    run = subprocess.run([str(py), "-I", "-m", "symkin", "export", "planar2r", "--out", str(tmp_path / "out"),
                          "--no-build"], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    for f in (ROOT / "generated" / "planar2r").iterdir():
        if f.name != ".gitignore":
            assert (tmp_path / "out" / f.name).read_bytes() == f.read_bytes(), f.name


def test_an_editable_install_reads_the_top_level_templates(tmp_path):
    """``pip install -e .``: symkin runs from the source tree and renders from its templates/ folder."""
    src = _source_copy(tmp_path)
    py = _venv(tmp_path / "env")
    _pip_install(py, "-e", str(src))
    where = subprocess.run([str(py), "-I", "-c", WHERE], cwd=tmp_path, capture_output=True, text=True)
    assert where.returncode == 0, where.stderr
    module, root = where.stdout.split()
    assert module == str(src / "symkin" / "__init__.py") and root == str(src / "templates")
