"""``generated/`` is current, and an export works from a wheel (non-editable) install.

``generated/<robot>/`` holds the committed exports of the built-in robots; regenerating them
must give the same bytes. When this fails, the message shows the diff and the command that
refreshes them: ``python -m symkin.codegen.refresh``.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from symkin.codegen import refresh

ROOT = Path(__file__).resolve().parents[1]


def test_generated_folder_is_current():
    diffs = refresh.differences(ROOT / "generated")
    assert not diffs, ("generated/ is stale; refresh it with `%s`\n\n%s" % (refresh.COMMAND, "\n".join(diffs)))


def test_generated_folder_holds_sources_only():
    ignore = (ROOT / "generated" / ".gitignore").read_text()
    for pattern in ("*.so", "*.o"):
        assert pattern in ignore.split()
    tracked = subprocess.run(["git", "ls-files", "generated"], cwd=ROOT, capture_output=True, text=True)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    assert not [f for f in tracked.stdout.split() if f.endswith((".so", ".o"))]


def test_export_from_a_wheel_install(tmp_path):
    """Build the wheel from a copy of the sources, import symkin from the unpacked wheel only,
    and export: the templates must ship inside the package."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        if (ROOT / name).exists():
            shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "symkin", src / "symkin", symlinks=True,
                    ignore=shutil.ignore_patterns("__pycache__"))
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "w"),
                            str(src)], capture_output=True, text=True, timeout=300)
    if build.returncode != 0:
        text = build.stdout + build.stderr
        if any(s in text for s in ("No matching distribution", "Could not find a version", "connection",
                                   "Network is unreachable", "Temporary failure")):
            pytest.skip("cannot fetch the build backend (offline)")
        pytest.fail(text[-3000:])
    wheel = next((tmp_path / "w").glob("symkin-*.whl"))
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        z.extractall(tmp_path / "site")
    templates = sorted(p.name for p in (ROOT / "symkin" / "codegen" / "templates").glob("*.j2"))
    assert templates
    for t in templates:
        assert f"symkin/codegen/templates/{t}" in names
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import symkin; "
            "assert symkin.__file__.startswith(sys.argv[1]), symkin.__file__; "
            "from symkin.cli import main; sys.exit(main(['export', 'planar2r', '--out', sys.argv[2], '--no-build']))")
    run = subprocess.run([sys.executable, "-c", code, str(tmp_path / "site"), str(tmp_path / "out")],
                         cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    for f in (ROOT / "generated" / "planar2r").iterdir():
        if f.name != ".gitignore":
            assert (tmp_path / "out" / f.name).read_bytes() == f.read_bytes(), f.name
