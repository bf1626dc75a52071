"""Symbol hygiene (symkin/symbols.py): names a user writes can never change the mathematics.

The reference for every renamed robot is the same robot under its own names: the property test
renames joints and parameters at random (names of the form ``<other>_dot``, ``d<other>``, ``q1``,
``tau_1``, permutations of the original names, Unicode joint names) and requires M, C, g and tau to
be unchanged up to the renaming -- symbolically (structurally, after renaming back, and numerically
at seeded random states to 1e-10), as CasADi functions, and in the generated Python module.
"""
from __future__ import annotations

import dataclasses
import importlib.util
import pickle
import re
import sys

import numpy as np
import pytest
import sympy as sp
import yaml
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import symkin
from symkin.cli import main
from symkin.io import builtin_text
from symkin.io.spec import build_robot, load_spec_text
from symkin.names import RESERVED
from symkin.symbols import RobotSymbol, parameter_symbol

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
REL = 1e-10

XX = """name: xx
convention: dh
joints:
  - {name: x, type: revolute, a: 1, alpha: 0, d: 0, theta: 0,
     link: {mass: 1.3, com: [-0.5, 0.02, 0], inertia: [0.01, 0.02, 0.1, 0, 0, 0]}}
  - {name: x_dot, type: revolute, a: 0.7, alpha: 0, d: 0, theta: 0,
     link: {mass: 0.9, com: [-0.3, 0, 0.01], inertia: [0.01, 0.02, 0.05, 0, 0, 0]}}
"""
AB = XX.replace("name: x_dot,", "name: b,").replace("name: x,", "name: a,").replace("name: xx", "name: ab")


# ----------------------------------------------------------------------------- renaming


def rename_spec(data: dict, joints: dict, params: dict) -> dict:
    """The spec ``data`` with joints and parameters renamed (names inside expressions too)."""
    def expr(v):
        if isinstance(v, str):
            return IDENT.sub(lambda m: params.get(m.group(0), m.group(0)), v)
        if isinstance(v, list):
            return [expr(x) for x in v]
        if isinstance(v, dict):
            return {k: expr(x) for k, x in v.items()}
        return v
    out = {k: expr(v) for k, v in data.items() if k not in ("parameters", "joints")}
    out["parameters"] = {params[p]: v for p, v in (data.get("parameters") or {}).items()}
    out["joints"] = [dict({k: expr(v) for k, v in j.items() if k != "name"}, name=joints[j["name"]])
                     for j in data["joints"]]
    return out


def unicode_joints(robot, names):
    """The robot with its joints renamed on the model (names a spec cannot hold: Unicode)."""
    return symkin.Robot(name=robot.name, convention=robot.convention,
                        joints=[dataclasses.replace(j, name=n) for j, n in zip(robot.joints, names)],
                        base=robot.base, tool=robot.tool, gravity=robot.gravity, parameters=dict(robot.parameters),
                        source=robot.source + "\n# renamed")


def back_map(renamed, original, params: dict) -> dict:
    """Symbols of ``renamed`` -> the corresponding symbols of ``original``."""
    out = {}
    for a, b in zip(list(renamed.q) + list(renamed.qd) + list(renamed.qdd) + list(renamed.tau_symbols),
                    list(original.q) + list(original.qd) + list(original.qdd) + list(original.tau_symbols)):
        out[a] = b
    for s in original.parameters:
        out[renamed.symbol(params[s.name])] = s
    return out


def numeric_state(robot, seed):
    rng = np.random.default_rng(seed)
    syms = list(robot.q) + list(robot.qd) + list(robot.qdd) + list(robot.parameters)
    return {s: sp.Float(x) for s, x in zip(syms, rng.uniform(-1.2, 1.2, len(syms)))}


def close(A, B):
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    return np.abs(A - B).max() <= REL * max(1.0, np.abs(B).max())


QUANTITIES = {"M": lambda r: r.mass_matrix(), "C": lambda r: r.coriolis_matrix(),
              "g": lambda r: r.gravity_vector(), "tau": lambda r: r.inverse_dynamics()}
ORIGINALS = {}


def original(name):
    if name not in ORIGINALS:
        data = yaml.safe_load(builtin_text(name))
        ORIGINALS[name] = (data, build_robot(data, f"{name}.yaml"))
    return ORIGINALS[name]


def shared_xreplace(M, rule):
    """``M.xreplace(rule)``, each distinct subexpression rebuilt once: the recursive dynamics' trees share
    their subtrees (the Puma's C: about 1,000 distinct nodes in a tree of hundreds of thousands), which
    SymPy's xreplace rebuilds at every occurrence (0.5 s against 0.01 s). The same rule applied to the
    same nodes: the same expressions."""
    done = {}

    def walk(e):
        if e in rule:
            return rule[e]
        if not e.args:
            return e
        out = done.get(e)
        if out is None:
            args = tuple(walk(a) for a in e.args)
            out = done[e] = e.func(*args) if args != e.args else e
        return out
    return M.applyfunc(walk)


def shared_free_symbols(M):
    """``M.free_symbols`` of symbols-only expressions (no bound variables), each distinct node visited once."""
    seen, out, stack = set(), set(), list(M)
    while stack:
        e = stack.pop()
        if e not in seen:
            seen.add(e)
            if e.is_Symbol:
                out.add(e)
            stack.extend(e.args)
    return out


def assert_same_symbolic(renamed, robot, params, which):
    back = back_map(renamed, robot, params)
    state = numeric_state(robot, 7)
    for q in which:
        A, B = shared_xreplace(QUANTITIES[q](renamed), back), QUANTITIES[q](robot)
        assert shared_free_symbols(A) <= shared_free_symbols(B) | set(robot.parameters), q
        if A != B:      # structurally different (term order, float rounding): equal in value
            assert close(shared_xreplace(A, state).evalf(), shared_xreplace(B, state).evalf()), q


def assert_same_casadi(renamed, robot, seed=3):
    rng = np.random.default_rng(seed)
    n = robot.n
    for _ in range(3):
        q, qd, qdd = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
        p = rng.uniform(0.5, 1.5, len(robot.free_parameters))
        extra = [p] if len(p) else []
        for quantity, args in (("M", (q,)), ("C", (q, qd)), ("g", (q,)), ("tau", (q, qd, qdd))):
            a = renamed.numeric(quantity)(*args, *extra)
            b = robot.numeric(quantity)(*args, *extra)
            assert close(a, b), quantity


# names that would alias symkin's own symbols if it looked them up by name
ADVERSARIAL = ["x", "x_dot", "x_ddot", "dx", "y", "y_dot", "q1", "q2", "q3", "q4", "q5", "q6", "q1_dot",
               "q2_dot", "q1_ddot", "dq1", "dq2", "qd1", "tau_1", "tau_2", "tau_x", "tau_q1", "tau", "theta1",
               "d1", "d4", "a1", "a2", "a3", "m1", "m2", "I1", "lc1", "alpha1", "T", "M", "C", "q", "qd"]
NAMES = st.one_of(st.sampled_from(ADVERSARIAL), st.from_regex(r"\A[A-Za-z][A-Za-z0-9_]{0,6}\Z")) \
    .filter(lambda s: s not in RESERVED)
UNICODE = ["θ₁", "x\u0307", "ジョイント", "q₁", "ẋ", "шарнир", "joint 1", "τ_1"]


FORMS = ("fresh", "dot", "dd", "ddot", "d", "tau", "q", "original")


@st.composite
def renaming_of(draw, name):
    """New joint and parameter names, most of them built from the names drawn before: ``<other>_dot``,
    ``<other>_dd``, ``<other>_ddot``, ``d<other>``, ``tau_<other>``, ``q<k>``, or an original name of
    another joint or parameter (a permutation); plus, sometimes, Unicode joint names on the model."""
    _, robot = original(name)
    params = [s.name for s in robot.parameters]
    originals = robot.joint_names + params
    names = []
    for k in range(len(originals)):
        form = draw(st.sampled_from(FORMS)) if names else "fresh"
        other = draw(st.sampled_from(names)) if names else ""
        cand = {"fresh": lambda: draw(NAMES), "dot": lambda: f"{other}_dot", "dd": lambda: f"{other}_dd",
                "ddot": lambda: f"{other}_ddot", "d": lambda: f"d{other}", "tau": lambda: f"tau_{other}",
                "q": lambda: f"q{draw(st.integers(1, robot.n))}",
                "original": lambda: draw(st.sampled_from(originals))}[form]()
        if cand in names or cand in RESERVED or not IDENT.fullmatch(cand):
            cand = f"n{k}_{len(names)}"
        names.append(cand)
    return (dict(zip(robot.joint_names, names[:robot.n])), dict(zip(params, names[robot.n:])),
            draw(st.booleans()))


# seconds per example: no shrinking (a failure reports the example as drawn)
SLOW = settings(max_examples=6, deadline=None, derandomize=True, database=None, phases=[Phase.generate],
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@pytest.mark.parametrize("name", ["planar3r", "scara"])
def test_renaming_leaves_the_dynamics_unchanged(name):
    @SLOW
    @given(renaming_of(name))
    def check(renaming):
        jmap, pmap, uni = renaming
        data, robot = original(name)
        renamed = build_robot(rename_spec(data, jmap, pmap), f"{name}.yaml")
        if uni:
            renamed = unicode_joints(renamed, UNICODE[: robot.n])
        assert_same_symbolic(renamed, robot, pmap, ("M", "C", "g", "tau"))
        assert_same_casadi(renamed, robot)
    check()


def test_renaming_puma560():
    """The Puma's symbolic C and tau are large (235k operations): one adversarial renaming for them,
    a few random ones for M, g and the CasADi functions."""
    data, robot = original("puma560")
    jmap = dict(zip(robot.joint_names, ["q2", "q1_dot", "x", "x_dot", "tau_1", "dq1"]))
    pmap = dict(zip([s.name for s in robot.parameters], ["q1", "q3", "d3_dot", "a2"]))
    renamed = build_robot(rename_spec(data, jmap, pmap), "puma560.yaml")
    assert_same_symbolic(renamed, robot, pmap, ("M", "C", "g", "tau"))
    assert_same_casadi(renamed, robot)

    @settings(SLOW, max_examples=2)
    @given(renaming_of("puma560"))
    def check(renaming):
        jmap, pmap, uni = renaming
        renamed = build_robot(rename_spec(data, jmap, pmap), "puma560.yaml")
        if uni:
            renamed = unicode_joints(renamed, UNICODE[:6])
        assert_same_symbolic(renamed, robot, pmap, ("M", "g"))
        assert_same_casadi(renamed, robot)
    check()


def import_module(path, name):
    spec = importlib.util.spec_from_file_location(name, path / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(path))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(path))
    return module


@pytest.mark.parametrize("name, jnames, pnames", [
    ("planar3r", ["x", "x_dot", "dx"], None),
    ("scara", ["q2", "q1", "q1_dot", "tau_1"], None),
    ("puma560", ["q2", "q1_dot", "x", "x_dot", "tau_1", "dq1"], ["q1", "q3", "d3_dot", "a2"]),
])
def test_renamed_robot_generates_the_same_python_module(tmp_path, name, jnames, pnames):
    from symkin.codegen import export as ex
    from symkin import toolchain
    if toolchain.find_compiler() is None:
        pytest.skip("no C compiler")
    data, robot = original(name)
    params = [s.name for s in robot.parameters]
    pnames = pnames or [f"{p}_dot" if k % 2 else f"d{p}" for k, p in enumerate(params)]
    renamed_data = rename_spec(data, dict(zip(robot.joint_names, jnames)), dict(zip(params, pnames)))
    renamed_data["name"] = f"{name}_renamed"
    renamed = build_robot(renamed_data)
    ex.export(renamed, tmp_path, targets=["python"], functions=["M", "C", "g", "tau"], cflags="-O0")
    mod = import_module(tmp_path, f"{name}_renamed")
    assert list(mod.joint_names) == jnames
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, qd, qdd = (rng.uniform(-2, 2, robot.n) for _ in range(3))
        assert close(mod.M(q), robot.numeric("M")(q))
        assert close(mod.C(q, qd), robot.numeric("C")(q, qd))
        assert close(mod.g(q), robot.numeric("g")(q))
        assert close(mod.tau(q, qd, qdd), robot.numeric("tau")(q, qd, qdd))


# ----------------------------------------------------------------------------- the x / x_dot robot


def section(text, head):
    lines = text.splitlines()
    k = next(i for i, line in enumerate(lines) if head in line)
    return "\n".join(lines[k - 1:k + 2])


def test_joints_x_and_x_dot_print_and_evaluate_like_joints_a_and_b(capsys, tmp_path):
    """Joint x's velocity once *was* joint x_dot's position: C printed q_2 where q̇_1 belongs."""
    (tmp_path / "xx.yaml").write_text(XX)
    (tmp_path / "ab.yaml").write_text(AB)
    assert main(["derive", str(tmp_path / "xx.yaml"), "--dynamics"]) == 0
    xx = capsys.readouterr().out
    assert main(["derive", str(tmp_path / "ab.yaml"), "--dynamics"]) == 0
    ab = capsys.readouterr().out
    c_xx, c_ab = section(xx, "C(q, q̇) ="), section(ab, "C(q, q̇) =")
    assert c_xx == c_ab and "q̇_1" in c_xx and "q_2 s" not in c_xx
    assert section(xx, "τ_1 =") == section(ab, "τ_1 =")
    # the textbook C of a planar 2R arm: C_11 = -h q̇_2, C_12 = -h (q̇_1 + q̇_2), C_21 = h q̇_1, C_22 = 0
    r, ref = load_spec_text(XX), load_spec_text(AB)
    C = r.coriolis_matrix()
    back = back_map(r, ref, {})
    assert sp.simplify(C.xreplace(back) - ref.coriolis_matrix()) == sp.zeros(2, 2)
    h = sp.simplify(-C[0, 1] / (r.qd[0] + r.qd[1]))
    assert sp.simplify(C - sp.Matrix([[-h * r.qd[1], -h * (r.qd[0] + r.qd[1])], [h * r.qd[0], 0]])) == sp.zeros(2, 2)
    assert h.free_symbols == {r.q[1]}               # h(q_2): no velocity, no other joint inside
    for quantity, args in (("M", ([0.3, 0.5],)), ("C", ([0.3, 0.5], [1.0, -2.0])),
                           ("tau", ([0.3, 0.5], [1.0, -2.0], [0.2, 0.1]))):
        assert np.allclose(r.numeric(quantity)(*args), ref.numeric(quantity)(*args), rtol=1e-14, atol=1e-14)


def test_a_parameter_named_like_a_joint_velocity_is_not_one():
    text = XX.replace("joints:", "parameters: {x_dot_dot: 0.7, tau_x: 1.3}\njoints:") \
        .replace("a: 0.7", "a: x_dot_dot").replace("mass: 1.3", "mass: tau_x")
    r, ref = load_spec_text(text), load_spec_text(XX)
    assert r.qd[1].name != "x_dot_dot" and r.qd[1] != r.symbol("x_dot_dot")
    assert r.tau_symbols[0] != r.symbol("tau_x")
    M = r.mass_matrix(numeric=True)
    back = back_map(r, ref, {})
    assert sp.simplify(M.xreplace(back) - ref.mass_matrix(numeric=True)) == sp.zeros(2, 2)


# ----------------------------------------------------------------------------- the symbols themselves


def test_robot_symbols_have_identity_by_role_and_index():
    v = RobotSymbol("x_dot", "qd", 0)
    q = RobotSymbol("x_dot", "q", 1)
    assert v != q and hash(v) != hash(q) and v is RobotSymbol("x_dot", "qd", 0)
    assert v != sp.Symbol("x_dot", real=True) and sp.Symbol("x_dot", real=True) != v
    assert (v + q).free_symbols == {v, q} and sp.diff(v ** 2 + q, v) == 2 * v
    assert pickle.loads(pickle.dumps(v)) == v and pickle.loads(pickle.dumps(v)).role == "qd"
    assert parameter_symbol("a1").is_real and sp.sqrt(parameter_symbol("a1") ** 2) == sp.Abs(parameter_symbol("a1"))
    with pytest.raises(ValueError):
        RobotSymbol("x", "speed")


def test_names_of_a_robots_symbols_are_unique_even_in_str():
    r = load_spec_text(XX)
    names = [s.name for s in list(r.q) + list(r.qd) + list(r.qdd) + list(r.tau_symbols)]
    assert len(set(names)) == len(names)
    assert r.qd[0].name == "x_dot'" and r.q[1].name == "x_dot"
    assert "x_dot'" in str(r.coriolis_matrix())


def test_robot_symbol_and_names_in_parameter_apis():
    r = symkin.load("planar2r")
    a1 = r.symbol("a1")
    assert a1 is r.symbols["a1"] and a1 in r.parameters and list(r.symbols) == [s.name for s in r.parameters]
    assert r.forward_kinematics()[0, 3].has(a1)
    assert not r.forward_kinematics()[0, 3].has(sp.Symbol("a1", real=True))
    for key in ("a1", a1):
        assert r.with_parameters({key: 2.0}).parameter_values[a1] == 2.0
    with pytest.raises(KeyError, match=r"robot.symbol\('a1'\)"):
        r.with_parameters({sp.Symbol("a1", real=True): 2.0})
    with pytest.raises(KeyError, match="has no parameter 'zz'"):
        r.symbol("zz")
    for bad in (float("nan"), float("inf"), "2.0", 1j):
        with pytest.raises(ValueError, match="parameter a1"):
            r.with_parameters({"a1": bad})
    T = r.evaluate("fk", [0.1, 0.2], params={"a1": 2.0})
    assert T[0, 3] == pytest.approx(2 * np.cos(0.1) + 0.8 * np.cos(0.3), abs=1e-12)


def test_printers_disambiguate_parameters_that_print_like_joint_symbols(capsys, tmp_path):
    spec = tmp_path / "pq.yaml"
    spec.write_text("""name: pq
convention: dh
parameters: {q1: 1.0, a1: 2.0, a_1: 3.0, tau_1: 0.5}
joints:
  - {name: x, type: revolute, a: q1, alpha: 0, d: 0, theta: 0}
  - {name: y, type: revolute, a: a1 + a_1 + tau_1, alpha: 0, d: 0, theta: 0}
""")
    assert main(["derive", str(spec), "--fk"]) == 0
    out = capsys.readouterr().out
    assert "‹q1›" in out and "‹a_1›" in out and "‹tau_1›" in out
    assert main(["derive", str(spec), "--fk", "--format", "latex"]) == 0
    tex = capsys.readouterr().out
    assert r"\mathrm{q1}" in tex and r"\mathrm{a\_1}" in tex
    from symkin import printing as P
    r = symkin.load(str(spec))
    n = P.Notation(r)
    printed = {P.text(s, n) for s in list(r.q) + list(r.qd) + list(r.qdd) + list(r.tau_symbols) + list(r.parameters)}
    assert len(printed) == 2 * 4 + 4


def test_the_shared_walks_are_sympys_xreplace_and_free_symbols():
    """The helpers above against SymPy's own, on the Puma's C and tau (shared subtrees) and on a matrix of
    Functions, Pows and numbers."""
    _, robot = original("puma560")
    x, y = sp.symbols("x y")
    small = sp.Matrix([[sp.sin(x + y) ** 2, sp.Float(0.5) * x], [sp.exp(-y) + 3, 0]])
    for M, numbers in ((robot.coriolis_matrix(), False), (small, True)):
        syms = sorted(M.free_symbols, key=str)
        assert shared_free_symbols(M) == M.free_symbols
        rule = {s: sp.Symbol(f"{s.name}_r", real=True) for s in syms[::2]}
        rule.update({s: sp.Float(0.1 * k + 0.3) if numbers else sp.Symbol(f"{s.name}_s") for k, s in enumerate(syms[1::2])})
        assert shared_xreplace(M, rule) == M.xreplace(rule)
