"""``symkin.load``: a built-in name, a YAML spec, or a description file (URDF, xacro, MJCF) -> Robot."""
from __future__ import annotations


from importlib import resources
from pathlib import Path

from ..errors import SpecError
from ..suggest import did_you_mean

ROBOTS_PACKAGE = "symkin.robots"
DESCRIPTIONS = "a .yaml/.yml spec, a .urdf, a .xacro/.urdf.xacro, or an MJCF .xml file"


def builtin_names() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files(ROBOTS_PACKAGE).iterdir() if p.name.endswith(".yaml"))


def builtin_summary(name: str) -> dict:
    """``{"name", "convention", "dof"}`` of a built-in, read from its YAML alone (no SymPy): what
    ``symkin robots`` lists. ``dof`` counts the joints that are coordinates (not fixed, no mimic);
    tests/test_builtin_robots.py checks it against the loaded model."""
    import yaml
    spec = yaml.load(builtin_text(name), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    joints = [j for j in spec.get("joints", []) if str(j.get("type", "revolute")) != "fixed" and not j.get("mimic")]
    return {"name": name, "convention": str(spec.get("convention", "dh")), "dof": len(joints)}


def builtin_text(name: str) -> str:
    return resources.files(ROBOTS_PACKAGE).joinpath(f"{name}.yaml").read_text(encoding="utf-8")


def load(robot, base: str | None = None, tip=None, lock: dict | None = None, drop_below_tip: bool = False,
         xacro_args: dict | None = None, xacro_env=(), xacro_packages: dict | None = None,
         trust_xacro: bool = False, floating_base: bool = False, contacts=None, actuated=None,
         ignore_constraints: bool = False, symbolic_inertia: bool = False, srdf=None):
    """Load a robot: a built-in name (``symkin robots``), a ``.yaml``/``.yml`` spec, or a description
    file: ``.urdf``, ``.xacro``/``.urdf.xacro`` (through the ``xacro`` package) or MJCF ``.xml``.

    For description files (see docs/spec.md, "Description files: the whole robot"): ``base`` is the
    link the world frame is fixed to (default: the root), ``tip`` the tool frame(s) (a name, ``"a,b"``
    or a list; default: every leaf), ``lock`` ``{joint: value}`` for joints off the chains to the tips
    (default 0 clipped into the limits), ``drop_below_tip`` leaves out what hangs below the tips,
    ``xacro_args`` ``{name: value}`` for ``<xacro:arg>``; a xacro is expanded in a sandbox process
    (docs/spec.md, "xacro files") that sees only the environment variables ``xacro_env`` names, reads
    only its own folder and the ``xacro_packages`` ``{name: folder}`` (``$(find name)``), and
    evaluates only plain expressions unless ``trust_xacro``. ``floating_base=True`` puts any robot on a
    free-flyer joint (``q = [x, y, z, qx, qy, qz, qw, joints...]``, docs/conventions.md); for a
    description file the ``base`` link is the floating body.

    Closed loops and contacts (docs/constraints.md): ``contacts=["foot", "hand:pose"]`` holds those
    frames on the world (point or pose contacts, at where they are at q = 0, or ``{"foot": [x, y, z]}``);
    ``actuated=["q1", ...]`` names the independent coordinates; ``ignore_constraints=True`` keeps the
    open tree (the spec's ``constraints:`` and MJCF ``<equality>`` left out, said in ``robot.notes``).
    ``symbolic_inertia=True``: every link's mass, centre of mass and inertia as symbols
    (:meth:`~symkin.robot.Robot.with_symbolic_inertia`). ``srdf``: the SRDF file whose group states
    become ``robot.configurations`` (default: ``STEM.srdf`` beside a description file, or
    ``../srdf/STEM.srdf``; :mod:`symkin.io.srdf`).
    """
    from .constraint_sources import closing
    from ..floating import float_base
    xacro = dict(env=xacro_env, packages=xacro_packages, trust=trust_xacro)
    robot_arg = robot
    robot = _load(robot, base, tip, lock, drop_below_tip, xacro_args, floating_base, ignore_constraints, xacro)
    if floating_base and not robot.floating:
        robot = float_base(robot)
    robot = closing(robot, contacts=contacts, actuated=actuated, ignore=ignore_constraints)
    from .srdf import attach
    text = str(robot_arg)
    description = Path(text).suffix.lower() in (".urdf", ".xml", ".xacro") or text.lower().endswith(".urdf.xacro")
    robot = attach(robot, srdf, origin=text if description and Path(text).is_file() else None)
    return robot.with_symbolic_inertia() if symbolic_inertia else robot


def _load(robot, base, tip, lock, drop_below_tip, xacro_args, floating_base, ignore_constraints, xacro):
    xacro_env, xacro_packages, trust_xacro = xacro["env"], xacro["packages"], xacro["trust"]
    from .spec import load_spec_text
    from .xacro_files import is_xacro, xacro_to_urdf
    text = str(robot)
    path = Path(text)
    suffix = path.suffix.lower()
    model_options = dict(base=base, tip=tip, lock=lock, drop_below_tip=drop_below_tip)
    if suffix in (".urdf", ".yaml", ".yml", ".xml") or is_xacro(text):
        if not path.is_file():
            raise SpecError(f"{text}: no such file{_near_file(path)}")
        if is_xacro(text):
            from .urdf import load_urdf_text
            urdf = xacro_to_urdf(text, xacro_args, env=xacro_env, packages=xacro_packages, trust=trust_xacro)
            return load_urdf_text(urdf, origin=text, floating_base=floating_base, **model_options)
        _no_options(xacro_args=xacro_args, xacro_env=xacro_env, xacro_packages=xacro_packages,
                    trust_xacro=trust_xacro)
        try:
            content = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise SpecError(f"{text}: cannot read: {exc}") from None
        if suffix == ".urdf" or (suffix == ".xml" and _root_tag(content) == "robot"):
            from .urdf import load_urdf_text
            return load_urdf_text(content, origin=text, floating_base=floating_base, **model_options)
        if suffix == ".xml":
            from .mjcf import load_mjcf
            return load_mjcf(text, content, floating_base=floating_base, ignore_constraints=ignore_constraints,
                             **model_options)
        _no_options(**model_options)
        return load_spec_text(content, origin=text)
    if text in builtin_names():
        _no_options(xacro_args=xacro_args, xacro_env=xacro_env, xacro_packages=xacro_packages,
                    trust_xacro=trust_xacro, **model_options)
        return load_spec_text(builtin_text(text), origin=f"{text}.yaml")
    if path.exists():
        raise SpecError(f"{text}: unknown file type; a robot is {DESCRIPTIONS}")
    raise SpecError(f"unknown robot {text!r}{did_you_mean(text, builtin_names())} (not a file, and not a "
                    f"built-in; built-ins: {', '.join(builtin_names())})")


def _near_file(path: Path) -> str:
    """``"; did you mean 'arm.yaml'?"`` for a file name close to one in the same folder."""
    try:
        folder = path.parent if str(path.parent) else Path(".")
        names = [p.name for p in folder.iterdir() if p.is_file()][:500]
    except OSError:
        return ""
    return did_you_mean(path.name, names)


def _root_tag(text: str) -> str | None:
    """The first element's tag of an XML text (cheap: no parse), e.g. ``robot`` or ``mujoco``."""
    import re
    body = re.sub(r"<\?.*?\?>|<!--.*?-->", "", text, flags=re.S)
    m = re.search(r"<\s*([A-Za-z_][\w.:-]*)", body)
    return m.group(1).split(":")[-1] if m else None


_OPTION_NAMES = {"base": "--base", "tip": "--tip", "lock": "--lock", "drop_below_tip": "--drop-below-tip",
                 "xacro_args": "--xacro-arg", "xacro_env": "--xacro-env", "xacro_packages": "--xacro-package",
                 "trust_xacro": "--trust-xacro"}


def _no_options(**given):
    used = [_OPTION_NAMES[k] for k, v in given.items() if v]
    if used:
        xacro_only = [u for u in used if u.startswith(("--xacro", "--trust-xacro"))]
        what = f"{', '.join(used)} appl{'ies' if len(used) == 1 else 'y'} to .xacro files" if xacro_only == used else \
            f"{', '.join(used)} choose{'s' if len(used) == 1 else ''} the model of a description file (URDF, xacro, MJCF)"
        raise SpecError(f"{what}; this robot is not one")
