#!/usr/bin/env python
"""Generate the link inertials of the built-ins ``ur5``, ``panda`` and ``panda_hand`` from example-robot-data URDFs.

A development tool, never needed at runtime: it writes numbers into
``symkin/robots/{ur5,panda,panda_hand}.yaml``, which are then committed.

For ``ur5`` and ``panda`` (bare flange), the URDF is cut down to the serial chain from the root to
the tip link (links hanging off the chain beyond the tip, such as the Panda's hand and fingers, are
dropped, so they are not merged into the last body); for ``panda_hand`` the whole URDF is loaded and
the joints off the chain to the TCP (the fingers) are locked at 0 by ``buildReducedModel``, so the
hand and fingers are merged into link 7. The model is loaded with Pinocchio, and every
body's inertia (``model.inertias[i]``: mass, COM and inertia about the COM in joint frame i,
fixed child links such as ``panda_link8`` and ``tool0`` already merged) is re-expressed in
the DH link frame i of the built-in spec::

    C_i = inv(oMi[i]) * B * T_dh_i(q)        (constant: DH frame i seen from URDF joint frame i)
    com_dh = R_C^T (c - p_C),   I_dh = R_C^T I_c R_C .

``B`` maps the DH base frame into the URDF root frame (UR5: ``Rz(pi)``, the URDF's ``base``
link; Panda: identity). ``C_i`` is checked to be the same at several random configurations,
and its rotation is snapped to the exact signed permutation it is meant to be (the UR5 URDF
writes pi/2 as 1.57079632679, an error of 5e-12 rad; the COMs are rounded to 1e-10 m for
the same reason).

Usage::

    python bench/tools/make_inertials.py            # rewrite the YAML files in place
    python bench/tools/make_inertials.py --check    # exit 1 if a committed file is stale
"""
from __future__ import annotations

import argparse
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "symkin" / "robots"

# robot name -> (URDF path inside example-robot-data's robots/ folder, tip link, B = T_urdfroot_dh0)
TARGETS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", "rz_pi"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_link8", "identity"),
    "panda_hand": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", "identity"),
}
#: the built-ins whose URDF keeps every body, joints off the chain locked at 0
WHOLE = {"panda_hand"}


def robots_dir() -> Path:
    from importlib import metadata
    for f in metadata.files("example-robot-data") or []:
        if str(f).endswith("panda_description/urdf/panda.urdf"):
            return Path(f.locate()).parents[2]
    sys.exit("example-robot-data is not installed (pip install example-robot-data)")


def chain_only_urdf(text: str, tip: str) -> str:
    """The URDF text with every link and joint that is not an ancestor of ``tip`` removed."""
    root = ET.fromstring(text)
    parent_of = {}
    for j in root.findall("joint"):
        parent_of[j.find("child").get("link")] = (j.find("parent").get("link"), j)
    keep_links, keep_joints = {tip}, set()
    link = tip
    while link in parent_of:
        parent, joint = parent_of[link]
        keep_joints.add(id(joint))
        keep_links.add(parent)
        link = parent
    for el in list(root):
        if el.tag == "link" and el.get("name") not in keep_links:
            root.remove(el)
        elif el.tag == "joint" and id(el) not in keep_joints:
            root.remove(el)
        elif el.tag in ("transmission", "gazebo"):
            root.remove(el)
    return ET.tostring(root, encoding="unicode")


def locked_model(text: str, tip: str):
    """Pinocchio's full model reduced with every joint that is not an ancestor of ``tip`` locked at 0."""
    import pinocchio as pin
    root = ET.fromstring(text)
    parent_of = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain, link = set(), tip
    while link in parent_of:
        chain.add(parent_of[link].get("name"))
        link = parent_of[link].find("parent").get("link")
    model = pin.buildModelFromXML(text)
    locked = [i for i in range(1, model.njoints) if model.names[i] not in chain]
    return pin.buildReducedModel(model, locked, pin.neutral(model))


def base_transform(kind: str) -> np.ndarray:
    B = np.eye(4)
    if kind == "rz_pi":
        B[:2, :2] = [[-1, 0], [0, -1]]
    return B


def snap_rotation(R: np.ndarray, tol=1e-9) -> np.ndarray:
    S = np.round(R)
    if np.abs(R - S).max() > tol or abs(abs(np.linalg.det(S)) - 1) > tol:
        raise SystemExit(f"frame rotation is not a signed permutation:\n{R}")
    return S


def fmt(x: float, digits: int = 12) -> str:
    """12 significant digits (the URDFs' decimals survive), 17 for merged bodies (exact round trip)."""
    x = float(f"{x:.{digits}g}")
    if x == 0:
        return "0"
    s = repr(x)
    return s[:-2] if s.endswith(".0") else s


def dh_inertials(name: str):
    import pinocchio as pin

    import symkin

    rel, tip, bkind = TARGETS[name]
    text = (robots_dir() / rel).read_text()
    if name in WHOLE:
        model = locked_model(text, tip)
    else:
        model = pin.buildModelFromXML(chain_only_urdf(text, tip))
    data = model.createData()
    robot = symkin.load(name)
    if model.nq != robot.n:
        raise SystemExit(f"{name}: the URDF chain has {model.nq} joints, the spec {robot.n}")
    frames = robot.function("frames")
    B = base_transform(bkind)
    rng = np.random.default_rng(1)
    Cs = []
    for _ in range(3):
        q = rng.uniform(-2.5, 2.5, robot.n)
        pin.forwardKinematics(model, data, q)
        F = np.array(frames(q))
        Cs.append([np.linalg.inv(data.oMi[i + 1].homogeneous) @ B @ F[:, 4 * i:4 * i + 4]
                   for i in range(robot.n)])
    out = []
    for i in range(robot.n):
        spread = max(np.abs(C[i] - Cs[0][i]).max() for C in Cs)
        if spread > 1e-9:
            raise SystemExit(f"{name}: DH frame {i + 1} moves against URDF joint frame {i + 1} ({spread:g})")
        R = snap_rotation(Cs[0][i][:3, :3])
        p = Cs[0][i][:3, 3]
        Y = model.inertias[i + 1]
        # lengths in these URDFs have at most 6 decimals; the 1e-12 m left by the truncated
        # pi/2 of the URDF is rounded away (0.1 nm)
        com = R.T @ (np.asarray(Y.lever) - p)
        if name not in WHOLE:
            com = np.round(com, 10)
        I = R.T @ np.asarray(Y.inertia) @ R
        out.append((float(Y.mass), com, I))
    return out


def link_line(indent: str, mass, com, I, digits: int = 12) -> str:
    ixx, iyy, izz, ixy, ixz, iyz = I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]
    return (f"{indent}link: {{mass: {fmt(mass, digits)}, com: [{', '.join(fmt(c, digits) for c in com)}], "
            f"inertia: [{', '.join(fmt(v, digits) for v in (ixx, iyy, izz, ixy, ixz, iyz))}]}}")


LINK = re.compile(r"^(\s+)link: .*$")


def rewrite(name: str) -> tuple[str, str]:
    path = ROBOTS / f"{name}.yaml"
    old = path.read_text()
    inertials = dh_inertials(name)
    lines = old.splitlines()
    k = 0
    for n, line in enumerate(lines):
        m = LINK.match(line)
        if m:
            if k >= len(inertials):
                raise SystemExit(f"{path}: more link: lines than joints")
            lines[n] = link_line(m.group(1), *inertials[k], digits=17 if name in WHOLE else 12)
            k += 1
    if k != len(inertials):
        raise SystemExit(f"{path}: expected {len(inertials)} link: lines (one per joint), found {k}")
    return old, "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check that the committed files are current")
    ap.add_argument("robots", nargs="*", default=sorted(TARGETS))
    args = ap.parse_args(argv)
    stale = 0
    for name in args.robots:
        old, new = rewrite(name)
        if old == new:
            print(f"{name}: up to date")
        elif args.check:
            print(f"{name}: STALE (run bench/tools/make_inertials.py)")
            stale += 1
        else:
            (ROBOTS / f"{name}.yaml").write_text(new)
            print(f"{name}: rewritten")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
