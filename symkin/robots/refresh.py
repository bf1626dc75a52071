"""Keep ``generated/`` current: the exports of the built-in robots, sources only (here, beside the
robots, because it loads them: code generation itself never imports the loaders); and the templates
compiled ahead of time, ``symkin/codegen/precompiled/`` (:mod:`symkin.codegen.template_modules`).

    python -m symkin.robots.refresh [--update] # rewrite generated/<robot>/ and the compiled templates
    python -m symkin.robots.refresh --check    # exit 1 with a diff when one of them is stale

``tests/test_codegen_generated.py`` runs the check.
"""
from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

ROBOTS = ("planar2r", "puma560", "ur5", "panda")
COMMAND = "python -m symkin.robots.refresh"
ROOT = Path(__file__).resolve().parents[2] / "generated"
#: the templates compiled ahead of time
PRECOMPILED = Path(__file__).resolve().parents[1] / "codegen" / "precompiled"


def expected_modules() -> dict:
    """``{filename: text}`` of ``symkin/codegen/precompiled/``."""
    from ..codegen import template_modules
    from ..codegen.render import environment, template_root
    return template_modules.expected(environment(), Path(str(template_root())))


def module_differences(folder: Path = PRECOMPILED) -> list[str]:
    """The stale, missing and extra modules of ``folder`` (no diffs: the text is jinja2's code)."""
    want = expected_modules()
    have = {p.name for p in folder.glob("*.py")} if folder.is_dir() else set()
    out = [f"missing: {folder / f}" for f in sorted(set(want) - have)]
    out += [f"stale: {folder / f}" for f in sorted(set(want) & have)
            if (folder / f).read_text(encoding="utf-8") != want[f]]
    out += [f"no template any more: {folder / f}" for f in sorted(have - set(want))]
    return out


def update_modules(folder: Path = PRECOMPILED) -> list[Path]:
    want = expected_modules()
    folder.mkdir(parents=True, exist_ok=True)
    for p in folder.glob("*.py"):
        if p.name not in want:
            p.unlink()
    return _write_changed(folder, want)


def _write_changed(folder: Path, want: dict) -> list[Path]:
    """Write each ``{filename: text}`` of ``want`` into ``folder`` whose file differs (atomically: a
    temporary file renamed over it); the paths written."""
    written = []
    for fname, text in want.items():
        path = folder / fname
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            tmp = path.with_name(f".{fname}.tmp")
            tmp.write_text(text, encoding="utf-8", newline="\n")
            tmp.replace(path)
            written.append(path)
    return written


def expected(name: str) -> dict:
    """``{filename: text}`` of ``generated/<name>/`` (every target, the default functions)."""
    from ..codegen.export import render_files
    from ..io import load
    return render_files(load(name))


def differences(root: Path = ROOT, robots=ROBOTS) -> list[str]:
    """Unified diffs (and missing/extra file notes) between ``root`` and a fresh export."""
    out = []
    for name in robots:
        want = expected(name)
        folder = root / name
        have = {p.name for p in folder.iterdir() if p.is_file()} if folder.is_dir() else set()
        for fname in sorted(want):
            path = folder / fname
            if not path.is_file():
                out.append(f"missing: {path}")
                continue
            old = path.read_text(encoding="utf-8")
            if old != want[fname]:
                diff = difflib.unified_diff(old.splitlines(True), want[fname].splitlines(True),
                                            f"{path} (committed)", f"{path} (regenerated)", n=2)
                out.append("".join(list(diff)[:80]))
        for fname in sorted(have - set(want) - {".gitignore"}):
            out.append(f"not produced by the export any more: {folder / fname}")
    return out


def update(root: Path = ROOT, robots=ROBOTS) -> list[Path]:
    from ..codegen.render import is_own
    written = []
    for name in robots:
        want = expected(name)
        folder = root / name
        folder.mkdir(parents=True, exist_ok=True)
        for p in folder.iterdir():
            if p.is_file() and p.name not in want:
                try:
                    own = is_own(p.read_text(encoding="utf-8")) or p.suffix == ".casadi"
                except UnicodeDecodeError:
                    own = False
                if own:
                    p.unlink()
        written += _write_changed(folder, want)
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="compare only; exit 1 and show a diff if stale")
    p.add_argument("--update", action="store_true", help="rewrite the stale files (the default)")
    p.add_argument("--root", type=Path, default=ROOT, help=f"the generated/ folder (default {ROOT})")
    p.add_argument("robots", nargs="*", default=list(ROBOTS), help=f"default: {' '.join(ROBOTS)}")
    args = p.parse_args(argv)
    if args.check:
        diffs = differences(args.root, args.robots)
        stale = module_differences()
        if diffs or stale:
            print("\n".join(diffs + stale))
            print(f"{'generated/' if diffs else 'symkin/codegen/precompiled/'}"
                  f"{' and symkin/codegen/precompiled/' if diffs and stale else ''} "
                  f"{'are' if diffs and stale else 'is'} stale; refresh with `{COMMAND}`", file=sys.stderr)
            return 1
        print("generated/ and the compiled templates are current")
        return 0
    written = update(args.root, args.robots)
    modules = update_modules()
    print(f"updated {len(written)} files under {args.root} and {len(modules)} compiled templates")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
