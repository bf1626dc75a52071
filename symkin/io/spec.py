"""The YAML robot spec (docs/spec.md) -> :class:`symkin.robot.Robot`.

Validation happens here, once, with messages that name the field
(``joints[1].a: unknown name 'os'``). Conventions:

* ``dh``  (standard, Spong): ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``;
* ``mdh`` (modified, Craig): ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``, the row of
  joint i holding ``alpha_{i-1}`` and ``a_{i-1}``;
* ``poe`` (Lynch & Park): screws and the home pose ``M`` of the tool; the screws are in the
  base frame (``screw_frame: space``, the default) or in the tool frame at home
  (``screw_frame: body``, ``T = M exp([B_1] q_1) ... exp([B_n] q_n)``).

The joint variable is added to ``theta`` (revolute) or ``d`` (prismatic).
"""
from __future__ import annotations

from ..floating import float_base

import math
import re
import warnings
from pathlib import Path

import sympy as sp

from .. import lie
from .. import limits
from .. import names as naming
from ..engines import SYMPY
from ..errors import SpecWarning, brief
from ..physical import check_inertia_values, check_physical, numeric_value
from ..symbols import parameter_symbol
from ..model import Convention, Inertial, Joint, JointType
from ..robot import Robot
from . import small_matrices as sm
from .constraint_sources import spec_constraints
from .yamlsafe import load_yaml
from .expr import SpecError, parse_value
from ..suggest import did_you_mean

IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
RESERVED = set(naming.RESERVED)
TOP_KEYS = {"name", "convention", "parameters", "gravity", "base", "tool", "joints", "home",
            "screw_frame", "description", "version", "constraints", "actuated"}
JOINT_KEYS = {"name", "type", "a", "alpha", "d", "theta", "limits", "velocity_limit", "effort_limit",
              "link", "motor", "friction", "axis", "point", "pitch", "description", "parent"}
DH_FIELDS = ("a", "alpha", "d", "theta")




# ----------------------------------------------------------------------------
# helpers


def _mapping(value, field):
    if not isinstance(value, dict):
        raise SpecError(f"{field}: expected a mapping, got {type(value).__name__}")
    return value


def _keys(d, allowed, field):
    for k in d:
        if k not in allowed:
            raise SpecError(f"{field}: unknown field {k!r}{did_you_mean(k, sorted(allowed))} "
                            f"(allowed: {', '.join(sorted(allowed))})")


def _vector(value, n, field, symbols):
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise SpecError(f"{field}: expected a list of {n} values")
    return sp.Matrix([parse_value(v, f"{field}[{i}]", symbols) for i, v in enumerate(value)])


def _number(value, field, symbols):
    e = parse_value(value, field, symbols)
    if e.free_symbols:
        raise SpecError(f"{field}: must be a number, not an expression of parameters")
    x = float(e)
    if not math.isfinite(x):
        raise SpecError(f"{field}: must be finite")
    return x


def _pose(value, field, symbols):
    """``{xyz, rpy}`` or ``{matrix: 4x4}`` -> 4x4 SymPy matrix."""
    value = _mapping(value, field)
    _keys(value, {"xyz", "rpy", "matrix"}, field)
    if "matrix" in value:
        if "xyz" in value or "rpy" in value:
            raise SpecError(f"{field}: give either matrix or xyz/rpy, not both")
        m = value["matrix"]
        if not isinstance(m, list) or len(m) not in (3, 4) or any(not isinstance(r, list) or len(r) != 4 for r in m):
            raise SpecError(f"{field}.matrix: expected a 4x4 (or 3x4) list of rows")
        rows = [[parse_value(x, f"{field}.matrix[{i}][{j}]", symbols) for j, x in enumerate(r)]
                for i, r in enumerate(m)]
        if len(rows) == 3:
            rows.append([0, 0, 0, 1])
        T = sp.Matrix(rows)
        if list(T[3, :]) != [0, 0, 0, 1]:
            raise SpecError(f"{field}.matrix: the last row must be [0, 0, 0, 1]")
        if not T[0:3, 0:3].free_symbols and not lie.is_rotation(T[0:3, 0:3], tol=1e-6):
            raise SpecError(f"{field}.matrix: the 3x3 block is not a rotation matrix")
        return T
    xyz = _vector(value.get("xyz", [0, 0, 0]), 3, f"{field}.xyz", symbols)
    rpy = _vector(value.get("rpy", [0, 0, 0]), 3, f"{field}.rpy", symbols)
    return lie.xyz_rpy(list(xyz), list(rpy), SYMPY)


def _unit_axis(value, field, symbols, values=None):
    """A unit axis: normalised (with a warning) and checked for zero -- literal or through parameters.

    An axis over parameters is normalised symbolically (``[0, 0, k] -> [0, 0, k/|k|]``); with the
    parameters' values known the same warning and zero check as for a literal apply now, else when
    the values are given (:func:`symkin.physical.check_physical`)."""
    ax = _vector(value, 3, field, symbols)
    comps = [numeric_value(x, values or {}) for x in ax]
    if any(c is None for c in comps):          # a parameter without a value
        return ax / sp.sqrt(sum(x ** 2 for x in ax))
    norm = math.sqrt(sum(c ** 2 for c in comps))
    if not math.isfinite(norm):
        raise SpecError(f"{field}: the axis is not finite")
    if norm < 1e-12:
        raise SpecError(f"{field}: zero axis" + (" (with the parameters' values)" if ax.free_symbols else ""))
    if abs(norm - 1) > 1e-9:
        warnings.warn(f"{field}: axis {[float(f'{c:.12g}') for c in comps]} is not unit length; normalised",
                      SpecWarning)
        if ax.free_symbols:
            return ax / sp.sqrt(sum(x ** 2 for x in ax))
        ax = ax / sp.Float(norm) if any(isinstance(x, sp.Float) for x in ax) else ax / sp.sqrt(sum(x ** 2 for x in ax))
    return ax


def inertia_matrix(value, field, symbols):
    """``[ixx, iyy, izz, ixy, ixz, iyz]`` or a 3x3 list -> symmetric 3x3."""
    if isinstance(value, list) and len(value) == 3 and all(isinstance(r, list) for r in value):
        rows = [[parse_value(x, f"{field}[{i}][{j}]", symbols) for j, x in enumerate(r)] for i, r in enumerate(value)]
        if any(len(r) != 3 for r in rows):
            raise SpecError(f"{field}: expected a 3x3 list")
        I = sp.Matrix(rows)
        if I != I.T:
            raise SpecError(f"{field}: the inertia matrix must be symmetric")
        return check_inertia(I, field)
    v = _vector(value, 6, field, symbols)
    ixx, iyy, izz, ixy, ixz, iyz = v
    return check_inertia(sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]), field)


def check_inertia(I, field):
    """A numeric inertia matrix must be finite and positive semi-definite (symbolic ones pass unchecked
    here; :func:`symkin.physical.check_physical` checks them once their parameters have values)."""
    check_inertia_values(I, field)
    return I


def combine_inertials(a: Inertial, b: Inertial, T_a_b) -> Inertial:
    """The inertial of two rigidly joined bodies, in frame a (b is given in frame b, ``T_a_b``): the parallel-axis
    formula, on numeric entries through :mod:`symkin.io.small_matrices` (the same operations and SymPy numbers
    as SymPy's matrices, without their bookkeeping), on symbolic ones through SymPy's matrices."""
    ops = sm if sm.numeric(a.mass, a.com, a.inertia, b.mass, b.com, b.inertia, T_a_b) else sm.SympyMatrices
    T = ops.rows(T_a_b)
    R, p = ops.block(T, 0, 3, 0, 3), ops.block(T, 0, 3, 3, 4)
    cb = ops.add(ops.mul(R, ops.rows(b.com)), p)
    Ib = ops.mul(ops.mul(R, ops.rows(b.inertia)), ops.transpose(R))
    m = a.mass + b.mass
    if m == 0:                      # massless bodies keep their rotational inertia (as in Pinocchio)
        return Inertial(sp.Integer(0), sp.zeros(3, 1), ops.matrix(ops.add(ops.rows(a.inertia), Ib)))
    a_com = ops.rows(a.com)
    c = ops.scale(ops.add(ops.rscale(a.mass, a_com), ops.rscale(b.mass, cb)), sp.S.One / m)   # SymPy's M / m

    def shift(mass, d):             # mass ((d . d) 1 - d d^T)
        dT = ops.transpose(d)
        return ops.rscale(mass, ops.sub(ops.rscale(ops.entry(ops.mul(dT, d), 0, 0), ops.eye(3)), ops.mul(d, dT)))

    I = ops.add(ops.add(ops.add(ops.rows(a.inertia), shift(a.mass, ops.sub(a_com, c))), Ib), shift(b.mass, ops.sub(cb, c)))
    return Inertial(m, ops.matrix(c), ops.matrix(I))


# ----------------------------------------------------------------------------
# the loader


def load_spec_text(text: str, origin: str = "<spec>") -> Robot:
    if len(text) > limits.MAX_SPEC_BYTES:
        raise SpecError(f"{origin}: {len(text)} characters; a robot spec has at most {limits.MAX_SPEC_BYTES} "
                        f"(see 'Limits' in docs/spec.md)")
    data = load_yaml(text, origin)
    if not isinstance(data, dict):
        raise SpecError(f"{origin}: a robot spec is a YAML mapping with 'name', 'convention' and 'joints'")
    robot = build_robot(data, origin)
    robot.source = text
    return robot


def build_robot(data: dict, origin: str = "<spec>") -> Robot:
    _keys(data, TOP_KEYS, "spec")
    name = data.get("name")
    if name is None:
        stem = Path(origin).stem
        name = stem if naming.robot_name_problem(stem) is None else None
        if name is None:
            raise SpecError("name: missing")
    if not isinstance(name, str) or not IDENTIFIER.match(name):
        raise SpecError(f"name: {brief(name)} is not an identifier ([A-Za-z_][A-Za-z0-9_]*)")
    naming.check_robot_name(name)
    conv = data.get("convention")
    try:
        convention = Convention(conv)
        if convention is Convention.URDF:
            raise ValueError
    except (ValueError, TypeError):
        raise SpecError(f"convention: {brief(conv)} is not one of dh, mdh, poe"
                        f"{did_you_mean(conv, ('dh', 'mdh', 'poe'))}") from None

    # parameters ----------------------------------------------------------
    params = data.get("parameters") or {}
    _mapping(params, "parameters")
    symbols, values = {}, {}
    for pname, pval in params.items():
        if not isinstance(pname, str) or not IDENTIFIER.match(pname):
            raise SpecError(f"parameters: {brief(pname)} is not a usable parameter name (an identifier)")
        naming.check_model_names([], [(f"parameters.{pname}", pname)])
        sym = parameter_symbol(pname)
        symbols[pname] = sym
        if pval is None:
            values[sym] = None
        else:
            values[sym] = _number(pval, f"parameters.{pname}", {})
    gravity = _vector(data.get("gravity", [0, 0, -9.81]), 3, "gravity", symbols)
    base, floating, base_link = _base(data.get("base"), symbols)
    tool = _pose(data["tool"], "tool", symbols) if "tool" in data else sp.eye(4)

    joints_data = data.get("joints")
    if not isinstance(joints_data, list) or not joints_data:
        raise SpecError("joints: expected a non-empty list of joints")
    if len(joints_data) > limits.MAX_ROWS:
        raise SpecError(f"joints: {len(joints_data)} rows; a spec has at most {limits.MAX_ROWS}")
    limits.check_joint_count(sum(1 for jd in joints_data if not (isinstance(jd, dict) and jd.get("type") == "fixed")),
                             "joints")

    home = None
    if convention is Convention.POE:
        if "home" not in data:
            raise SpecError("home: a poe spec needs the home pose of the tool (home: {xyz, rpy} or {matrix})")
        home = _pose(data["home"], "home", symbols)
        tool = home * tool
    else:
        for k in ("home", "screw_frame"):
            if k in data:
                raise SpecError(f"{k}: only a poe spec has {k!r}")
    screw_frame = data.get("screw_frame", "space")
    if screw_frame not in ("space", "body"):
        raise SpecError(f"screw_frame: {brief(screw_frame)} is not one of space, body")

    joints: list[Joint] = []
    pending = sp.eye(4)      # constant transform of fixed rows not yet folded
    names = {}
    for i, jd in enumerate(joints_data):
        f = f"joints[{i}]"
        jd = _mapping(jd, f)
        _keys(jd, JOINT_KEYS, f)
        jname = jd.get("name", f"q{i + 1}")
        if not isinstance(jname, str) or not IDENTIFIER.match(jname):
            raise SpecError(f"{f}.name: {brief(jname)} is not an identifier")
        if jname in names:
            raise SpecError(f"{f}.name: {jname!r} is used twice: {names[jname]}.name has it too")
        if jname in symbols:
            raise SpecError(f"{f}.name: joint {jname!r} has the name of parameter {jname!r} "
                            f"(parameters.{jname}); rename one of them")
        naming.check_model_names([(f"{f}.name", jname)])
        names[jname] = f
        jtype = jd.get("type", "revolute")
        allowed = ("revolute", "prismatic", "fixed", "screw", "spherical") if convention is Convention.POE else \
            ("revolute", "prismatic", "fixed", "spherical", "planar")
        if jtype not in allowed:
            raise SpecError(f"{f}.type: unknown joint type {brief(jtype)}{did_you_mean(jtype, allowed)} "
                            f"(allowed: {', '.join(allowed)})")
        link = _link(jd.get("link"), f"{f}.link", symbols)

        if convention is Convention.POE:
            joint, fixed_T = _poe_joint(jd, jtype, f, symbols, values)
            if screw_frame == "body":     # B_i in the home tool frame: S_i = Ad(M) B_i
                joint.twist = lie.adjoint(home, SYMPY) * joint.twist
        else:
            joint, fixed_T = _dh_joint(jd, jtype, convention, f, symbols)
        if joint is None:                       # a fixed row: fold it
            if link is not None:
                if not joints:
                    raise SpecError(f"{f}.link: a fixed row before the first joint cannot carry a link")
                prev = joints[-1]
                # the fixed link's frame in the previous link frame is pending * fixed_T
                prev.link = combine_inertials(prev.link, link, pending * fixed_T)
            for k in ("limits", "motor", "friction", "velocity_limit", "effort_limit"):
                if k in jd:
                    raise SpecError(f"{f}.{k}: a fixed joint has no {k}")
            pending = pending * fixed_T
            continue
        joint.name = jname
        if "parent" in jd:                      # a tree: the joint hangs from an earlier joint's link (or the base)
            joint.parent = _parent(jd["parent"], f, [j.name for j in joints], pending)
        joint.pre = pending * joint.pre
        pending = sp.eye(4)
        if link is not None:
            joint.link = link
        if joint.multi_dof:
            for k in ("limits", "motor", "friction", "velocity_limit", "effort_limit"):
                if k in jd:
                    raise SpecError(f"{f}.{k}: a {jtype} joint has no {k} (its configuration is a rotation, "
                                    f"unbounded; symkin reads 1-DoF limits only)")
        _limits(joint, jd, f, symbols)
        _motor_friction(joint, jd, f, symbols)
        joints.append(joint)
    if not joints:
        raise SpecError("joints: no actuated joint (all rows are fixed)")
    tool = pending * tool if convention is not Convention.POE else tool

    robot = Robot(name=name, convention=convention, joints=joints, base=base, tool=tool,
                  gravity=gravity, parameters=values)
    if floating:
        robot = float_base(robot, base_link)
    robot = check_physical(robot)
    if "constraints" in data or "actuated" in data:      # closed loops (symkin.constraints)
        spec_constraints(robot, data.get("constraints") or [], data.get("actuated"), symbols)
    return robot


def _parent(value, f, earlier, pending):
    """``parent: NAME`` (an earlier moving joint, whose link carries this one) or ``parent: base``."""
    if pending != sp.eye(4):
        raise SpecError(f"{f}.parent: a joint with a parent cannot follow a fixed row (put the offset in the "
                        f"parent's rows or in this row)")
    if value == "base":
        return -1
    if not isinstance(value, str) or value not in earlier:
        raise SpecError(f"{f}.parent: {brief(value)} is not an earlier joint (joints so far: "
                        f"{', '.join(earlier) or 'none'}) or base")
    return earlier.index(value)


def _base(value, symbols):
    """``base``: a pose (``{xyz, rpy}`` / ``{matrix}``), ``floating`` (a free-flyer base), or
    ``{floating: true, xyz, rpy, link: {mass, com, inertia}}`` (placed at the pose at the neutral
    configuration; the floating body's inertial in the base frame). Returns ``(pose, floating, inertial)``."""
    if value is None:
        return sp.eye(4), False, None
    if value == "floating":
        return sp.eye(4), True, None
    if isinstance(value, dict) and "floating" in value:
        rest = dict(value)
        fl = rest.pop("floating")
        if not isinstance(fl, bool):
            raise SpecError(f"base.floating: {brief(fl)} is not true or false")
        link = _link(rest.pop("link", None), "base.link", symbols) if fl else None
        if "link" in rest:
            raise SpecError("base.link: only a floating base has a link")
        pose = _pose(rest, "base", symbols) if rest else sp.eye(4)
        return pose, fl, link
    if isinstance(value, str):
        raise SpecError(f"base: {brief(value)} is not a pose ({{xyz, rpy}} or {{matrix}}) or 'floating'")
    return _pose(value, "base", symbols), False, None


def _dh_joint(jd, jtype, convention, f, symbols):
    for k in DH_FIELDS:
        if k not in jd:
            raise SpecError(f"{f}: missing DH field {k!r}")
    for k in ("axis", "point", "pitch"):
        if k in jd:
            raise SpecError(f"{f}.{k}: only poe joints have {k!r}; a {convention.value} row has a, alpha, d, theta")
    a, alpha, d, theta = (parse_value(jd[k], f"{f}.{k}", symbols) for k in DH_FIELDS)
    E = SYMPY
    z = lie.rot4(lie.Rz(theta, E), E) * lie.Tz(d, E)          # Rz(theta) Tz(d)
    x = lie.Tx(a, E) * lie.rot4(lie.Rx(alpha, E), E)          # Tx(a) Rx(alpha)
    table = {"a": a, "alpha": alpha, "d": d, "theta": theta}
    if jtype == "fixed":
        return None, (z * x if convention is Convention.DH else x * z)
    twist = sp.Matrix([0, 0, 0, 0, 0, 1]) if jtype == "revolute" else sp.Matrix([0, 0, 1, 0, 0, 0])
    if jtype in ("spherical", "planar"):
        # a ball about the frame's origin, or a planar joint in its x-y plane, before Rz(theta) Tz(d) Tx(a) Rx(alpha)
        twist = sp.zeros(6, 1)
        pre, post = (sp.eye(4), z * x) if convention is Convention.DH else (x, z)
        return Joint(name="", type=JointType(jtype), twist=twist, pre=pre, post=post, table=table), None
    # the joint motion (about / along z) commutes with Rz(theta) Tz(d)
    if convention is Convention.DH:
        pre, post = sp.eye(4), z * x
    else:
        pre, post = x * z, sp.eye(4)
    return Joint(name="", type=JointType(jtype), twist=twist, pre=pre, post=post, table=table), None


def _poe_joint(jd, jtype, f, symbols, values=None):
    for k in DH_FIELDS:
        if k in jd:
            raise SpecError(f"{f}.{k}: a poe joint gives axis (and point, pitch), not DH parameters")
    if jtype == "fixed":
        raise SpecError(f"{f}.type: a poe chain has no fixed joints; put constant offsets in home")
    if jtype == "spherical":     # a ball about `point` (base coordinates at home)
        for k in ("axis", "pitch"):
            if k in jd:
                raise SpecError(f"{f}.{k}: a spherical joint has only a point (its centre)")
        if "point" not in jd:
            raise SpecError(f"{f}: missing field 'point' (the centre of the spherical joint)")
        p = _vector(jd["point"], 3, f"{f}.point", symbols)
        return Joint(name="", type=JointType.SPHERICAL, twist=sp.zeros(6, 1), pre=lie.translation(*p, SYMPY),
                     post=lie.translation(*(-p), SYMPY), table={"point": p}), None
    if "axis" not in jd:
        raise SpecError(f"{f}: missing field 'axis'")
    w = _unit_axis(jd["axis"], f"{f}.axis", symbols, values)
    table = {"axis": w}
    if jtype == "prismatic":
        if "point" in jd or "pitch" in jd:
            raise SpecError(f"{f}: a prismatic screw has only an axis")
        twist = sp.Matrix.vstack(w, sp.zeros(3, 1))
    else:
        if "point" not in jd:
            raise SpecError(f"{f}: missing field 'point' (a point on the joint axis)")
        p = _vector(jd["point"], 3, f"{f}.point", symbols)
        h = parse_value(jd.get("pitch", 0), f"{f}.pitch", symbols)
        if jtype == "revolute" and "pitch" in jd and h != 0:
            raise SpecError(f"{f}.pitch: a revolute joint has pitch 0; use type: screw")
        if jtype == "screw" and "pitch" not in jd:
            raise SpecError(f"{f}: missing field 'pitch' for a screw joint")
        twist = sp.Matrix.vstack(-w.cross(p) + h * w, w)
        table.update(point=p, pitch=h)
    return Joint(name="", type=JointType(jtype), twist=twist, table=table), None


def _link(value, f, symbols):
    if value is None:
        return None
    value = _mapping(value, f)
    _keys(value, {"mass", "com", "inertia"}, f)
    if "mass" not in value:
        raise SpecError(f"{f}: missing field 'mass'")
    mass = parse_value(value["mass"], f"{f}.mass", symbols)
    if mass.is_number and float(mass) < 0:
        raise SpecError(f"{f}.mass: negative mass")
    com = _vector(value.get("com", [0, 0, 0]), 3, f"{f}.com", symbols)
    inertia = inertia_matrix(value.get("inertia", [0, 0, 0, 0, 0, 0]), f"{f}.inertia", symbols)
    return Inertial(mass, com, inertia)


def _limits(joint, jd, f, symbols):
    if "limits" in jd:
        lim = jd["limits"]
        if not isinstance(lim, list) or len(lim) != 2:
            raise SpecError(f"{f}.limits: expected [lower, upper]")
        lo, hi = (_number(v, f"{f}.limits[{k}]", symbols) for k, v in enumerate(lim))
        if lo > hi:
            raise SpecError(f"{f}.limits: lower {lo} is above upper {hi}")
        joint.lower, joint.upper = lo, hi
    for k in ("velocity_limit", "effort_limit"):
        if k in jd:
            v = _number(jd[k], f"{f}.{k}", symbols)
            if v < 0:
                raise SpecError(f"{f}.{k}: must not be negative")
            setattr(joint, k, v)


def _motor_friction(joint, jd, f, symbols):
    if "motor" in jd:
        m = _mapping(jd["motor"], f"{f}.motor")
        _keys(m, {"inertia", "gear_ratio"}, f"{f}.motor")
        joint.motor_inertia = parse_value(m.get("inertia", 0), f"{f}.motor.inertia", symbols)
        joint.gear_ratio = parse_value(m.get("gear_ratio", 1), f"{f}.motor.gear_ratio", symbols)
    if "friction" in jd:
        fr = _mapping(jd["friction"], f"{f}.friction")
        _keys(fr, {"viscous", "coulomb", "offset"}, f"{f}.friction")
        joint.viscous = parse_value(fr.get("viscous", 0), f"{f}.friction.viscous", symbols)
        coulomb = fr.get("coulomb", 0)
        if isinstance(coulomb, (list, tuple)):      # [negative, positive]: an asymmetric Coulomb friction
            if len(coulomb) != 2:
                raise SpecError(f"{f}.friction.coulomb: a number, or [negative, positive] (two magnitudes)")
            joint.coulomb_negative = parse_value(coulomb[0], f"{f}.friction.coulomb[0]", symbols)
            joint.coulomb = parse_value(coulomb[1], f"{f}.friction.coulomb[1]", symbols)
        else:
            joint.coulomb = parse_value(coulomb, f"{f}.friction.coulomb", symbols)
        joint.friction_offset = parse_value(fr.get("offset", 0), f"{f}.friction.offset", symbols)
