"""``symkin.load``: a built-in name, a YAML spec or a URDF file -> Robot."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from .expr import SpecError

ROBOTS_PACKAGE = "symkin.robots"


def builtin_names() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files(ROBOTS_PACKAGE).iterdir() if p.name.endswith(".yaml"))


def builtin_text(name: str) -> str:
    return resources.files(ROBOTS_PACKAGE).joinpath(f"{name}.yaml").read_text(encoding="utf-8")


def load(robot, base: str | None = None, tip: str | None = None):
    """Load a robot: a built-in name (``symkin robots``), a ``.yaml``/``.yml`` spec, or a ``.urdf``.

    ``base``/``tip`` pick the serial chain of a URDF (default: the root link and the single leaf).
    """
    from .spec import load_spec_text
    text = str(robot)
    path = Path(text)
    suffix = path.suffix.lower()
    if suffix == ".urdf" or suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise SpecError(f"{text}: no such file")
        try:
            content = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise SpecError(f"{text}: cannot read: {exc}") from None
        if suffix == ".urdf":
            from .urdf import load_urdf_text
            return load_urdf_text(content, origin=text, base=base, tip=tip)
        _no_chain_options(base, tip)
        return load_spec_text(content, origin=text)
    if text in builtin_names():
        _no_chain_options(base, tip)
        return load_spec_text(builtin_text(text), origin=f"{text}.yaml")
    if path.exists():
        raise SpecError(f"{text}: unknown file type; a robot is a .yaml/.yml spec or a .urdf file")
    raise SpecError(f"unknown robot {text!r}: not a file, and not a built-in "
                    f"(built-ins: {', '.join(builtin_names())})")


def _no_chain_options(base, tip):
    if base is not None or tip is not None:
        raise SpecError("--base and --tip choose a chain in a URDF; this robot is not a URDF")
