"""Property-based fuzzing of the loaders: any spec or URDF gives a Robot or one SpecError, within a CPU
bound, and a Robot that loads builds its CasADi functions.

Generated inputs mix valid structure with adversarial values (huge and non-finite numbers, deep and
long expressions, unknown names, reserved and clashing names, wrong types, odd robot names). Before
the fixes such inputs raised RecursionError in the expression parser, LinAlgError in the inertia check,
failed later in CasADi's function naming, or ran for more than 10 s of CPU.

CI runs a fixed seed (``derandomize``) and a modest number of examples; before a release run many more:

    SYMKIN_FUZZ_EXAMPLES=2000 python -m pytest -q tests/test_spec_fuzz.py
    SYMKIN_FUZZ_EXAMPLES=2000 SYMKIN_FUZZ_SEED=7 python -m pytest -q tests/test_spec_fuzz.py   # other inputs

The CPU bound (2 s of process time per example) is a guard against hangs, not a speed measurement.
"""
from __future__ import annotations

import math
import os
import time
import warnings
from xml.sax.saxutils import quoteattr

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import seed as hypothesis_seed
from hypothesis import strategies as st

from symkin.errors import SpecError
from symkin.io.spec import build_robot, load_spec_text
from symkin.io.urdf import load_urdf_text

EXAMPLES = int(os.environ.get("SYMKIN_FUZZ_EXAMPLES", "60"))
SEED = os.environ.get("SYMKIN_FUZZ_SEED")
CPU_BOUND = 2.0
_SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=SEED is None, database=None,
                     suppress_health_check=list(HealthCheck))


def FUZZ(test):
    """The fuzzing settings: a fixed derandomised seed in CI, ``SYMKIN_FUZZ_SEED`` for other inputs."""
    test = _SETTINGS(test)
    return hypothesis_seed(int(SEED))(test) if SEED is not None else test

PARAMS = ["a1", "a2", "d1", "m1", "I1", "k", "x_dot", "q1", "tau_1"]
JOINT_NAMES = ["q1", "q2", "q3", "x", "x_dot", "tau_1", "dq1", "j"]

numbers = st.one_of(
    st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True),
    st.integers(0, 420).map(lambda k: 10 ** k), st.integers(0, 420).map(lambda k: -(10 ** k)),
    st.sampled_from([0, 1, -1, 0.5, 1e-300, 1e308, -1e308, 2 ** 1023, 2 ** 1024]),
)
literal_text = st.one_of(
    numbers.map(str), st.sampled_from(["1e400", "1_0", "0x10", "1j", "1e-400", "9" * 310, "9" * 5001, ".5", "5."]),
)
leaves = st.one_of(literal_text, st.sampled_from(PARAMS + ["pi", "os", "e", "sin", "__import__"]))


def _combine(children):
    a, b = children, children
    return st.one_of(
        st.tuples(a, b).map(lambda t: f"({t[0]} + {t[1]})"), st.tuples(a, b).map(lambda t: f"{t[0]} * {t[1]}"),
        st.tuples(a, b).map(lambda t: f"{t[0]} / {t[1]}"), st.tuples(a, b).map(lambda t: f"({t[0]})**({t[1]})"),
        st.tuples(a, b).map(lambda t: f"{t[0]} - {t[1]}"), a.map(lambda x: f"-{x}"),
        st.tuples(st.sampled_from(["sin", "cos", "tan", "sqrt", "exp", "os.system", "abs"]), a)
        .map(lambda t: f"{t[0]}({t[1]})"),
        st.tuples(a, st.integers(1, 400)).map(lambda t: "-" * t[1] + t[0]),
        st.tuples(a, st.integers(2, 1200)).map(lambda t: "+".join([t[0]] * t[1])),
        st.tuples(a, st.integers(2, 8)).map(lambda t: "(" * t[1] + t[0] + ")" * t[1] + "**100"),
        a.map(lambda x: f"{x}.real"), a.map(lambda x: f"lambda: {x}"), a.map(lambda x: f"[{x}]"),
    )


expressions = st.recursive(leaves, _combine, max_leaves=12)
#: mostly well-formed values, so that many examples get deep into the loaders
small = st.one_of(st.integers(-3, 3), st.floats(-2, 2, allow_nan=False), st.sampled_from(["pi/2", "-pi/2", "a1", "0"]))
good_or_bad = lambda good, bad: st.one_of(good, good, good, bad)  # noqa: E731
values = st.one_of(numbers, expressions, st.none(), st.booleans(), st.lists(numbers, max_size=4),
                   st.dictionaries(st.sampled_from(["a", "xyz"]), numbers, max_size=2))


def vector(n):
    return good_or_bad(st.lists(small, min_size=n, max_size=n),
                       st.one_of(st.lists(st.one_of(numbers, expressions), min_size=n, max_size=n), values))


poses = st.one_of(
    st.fixed_dictionaries({}, optional={"xyz": vector(3), "rpy": vector(3)}),
    st.fixed_dictionaries({"matrix": st.lists(vector(4), min_size=3, max_size=4)}), values)
links = st.one_of(st.fixed_dictionaries({"mass": st.one_of(numbers, expressions)},
                                        optional={"com": vector(3), "inertia": st.one_of(vector(6), vector(3))}),
                  values)
bad_joint = st.fixed_dictionaries(
    {"name": st.one_of(st.sampled_from(JOINT_NAMES + PARAMS + ["pi", "g", "a b", "", "_", "ü"]), values),
     "type": good_or_bad(st.sampled_from(["revolute", "prismatic"]),
                         st.one_of(st.sampled_from(["fixed", "screw", "floating"]), values))},
    optional={k: good_or_bad(small, st.one_of(numbers, expressions, values)) for k in ("a", "alpha", "d", "theta",
                                                                                       "pitch")} |
    {"axis": vector(3), "point": vector(3), "limits": vector(2), "link": links,
     "motor": st.fixed_dictionaries({}, optional={"inertia": st.one_of(numbers, expressions),
                                                  "gear_ratio": st.one_of(numbers, expressions)}),
     "friction": st.fixed_dictionaries({}, optional={"viscous": st.one_of(numbers, expressions),
                                                     "coulomb": st.one_of(numbers, expressions)}),
     "velocity_limit": values, "effort_limit": values, "bogus": values})
good_joint = st.fixed_dictionaries(
    {"name": st.sampled_from(JOINT_NAMES), "type": st.sampled_from(["revolute", "prismatic", "fixed"]),
     **{k: good_or_bad(small, st.one_of(numbers, expressions)) for k in ("a", "alpha", "d", "theta")}},
    optional={"link": links, "limits": vector(2), "motor": st.fixed_dictionaries(
        {"inertia": good_or_bad(st.just(1e-4), numbers), "gear_ratio": good_or_bad(st.just(50), numbers)}),
              "friction": st.fixed_dictionaries({"viscous": good_or_bad(st.just(0.1), numbers),
                                                 "coulomb": good_or_bad(st.just(0.2), numbers)})})
joint = good_or_bad(good_joint, bad_joint)
robot_names = st.one_of(st.just("arm"), st.just("arm"), st.sampled_from(["arm", "_arm", "arm_", "a__b", "my arm", "2dof", "numpy", "x" * 100]),
                        st.text(max_size=12), values)
specs = st.fixed_dictionaries(
    {"name": robot_names, "convention": good_or_bad(st.sampled_from(["dh", "mdh"]),
                                                    st.one_of(st.sampled_from(["poe", "urdf"]), values)),
     "joints": st.one_of(st.lists(joint, min_size=1, max_size=6), values)},
    optional={"parameters": good_or_bad(st.just({"a1": 0.5, "m1": None}), st.dictionaries(st.one_of(st.sampled_from(PARAMS + ["pi", "sin", "g", "1x"]),
                                                                st.integers(), st.text(max_size=4), st.none()), st.one_of(numbers, st.none(), values),
                                                      max_size=5)),
              "gravity": vector(3), "base": poses, "tool": poses, "home": poses,
              "screw_frame": st.one_of(st.sampled_from(["space", "body"]), values)})


def within_bounds(load):
    """``load()`` returns a Robot or raises SpecError, within the CPU bound; the Robot builds CasADi."""
    t0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            robot = load()
        except SpecError:
            robot = None
    if robot is not None:
        f = robot.function("fk")
        assert f.name() == f"{robot.name}_fk"
        args = [np.zeros(robot.n)] + ([np.ones(len(robot.free_parameters))] if robot.free_parameters else [])
        np.asarray(robot.numeric("fk")(*args))
        if robot.n <= 3:
            robot.function("M")
    cpu = time.process_time() - t0
    assert cpu < CPU_BOUND, f"{cpu:.2f} s of CPU"
    return robot


@FUZZ
@given(specs)
def test_spec_dicts(data):
    within_bounds(lambda: build_robot(data, "fuzz.yaml"))


def _dump(data):
    try:
        return yaml.safe_dump(data, allow_unicode=True)
    except (yaml.YAMLError, ValueError, OverflowError):
        return "name: ["


@FUZZ
@given(specs, st.lists(st.tuples(st.integers(0, 10 ** 6), st.sampled_from(
    ["&a ", "*a", "<<: *a\n", "\t", "\n  - ", "{", "}", ": ", "!!python/object:os.system ", "? ", "%YAML 1.1\n",
     "\x00", "\ufeff", "&b [*a, *a, *a, *a]"])), max_size=3))
def test_spec_texts(data, edits):
    text = _dump(data)
    for pos, piece in edits:
        k = pos % (len(text) + 1)
        text = text[:k] + piece + text[k:]
    within_bounds(lambda: load_spec_text(text, "fuzz.yaml"))


bad_attr = st.one_of(numbers.map(str), st.sampled_from(["nan", "inf", "-inf", "1e400", "", "a b", "0 0", "1 2 3 4"]),
                     st.lists(numbers.map(str), min_size=3, max_size=3).map(" ".join))
attr = good_or_bad(st.sampled_from(["0", "0.1", "1", "-0.5"]), bad_attr)
triple = good_or_bad(st.sampled_from(["0 0 1", "0 0.1 0.2", "1 0 0", "0 0 0"]), bad_attr)


@st.composite
def urdfs(draw):
    n = draw(st.integers(1, 5))
    names = [draw(st.one_of(st.sampled_from(["l", "base", "a b", "ü", "&amp;", "l"]), st.text(max_size=6)))
             for _ in range(n + 1)]
    parts = []
    for k, name in enumerate(names):
        inertial = ""
        if draw(st.booleans()):
            mass = "" if draw(st.booleans()) and k else f'<mass value={quoteattr(draw(attr))}/>'
            inertia = "".join(f" {key}={quoteattr(draw(attr))}" for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
                              if draw(st.booleans()))
            inertial = (f'<inertial><origin xyz={quoteattr(draw(triple))} rpy={quoteattr(draw(triple))}/>{mass}'
                        f'<inertia{inertia}/></inertial>')
        unique = draw(good_or_bad(st.just(True), st.just(False)))
        parts.append(f"<link name={quoteattr(name + str(k) if unique else name)}>{inertial}</link>")
    for k in range(n):
        jtype = draw(good_or_bad(st.sampled_from(["revolute", "continuous", "prismatic"]),
                                 st.sampled_from(["fixed", "floating", "planar", "mimic", "x"])))
        parent = names[k] + str(k) if draw(good_or_bad(st.just(True), st.just(False))) else \
            names[draw(st.integers(0, n))] + (str(draw(st.integers(0, n))) if draw(st.booleans()) else "")
        child = names[k + 1] + str(k + 1)
        jname = draw(st.one_of(st.sampled_from(["j", "t", "pi", "j 1", "j\t1", "x_dot"]), st.text(max_size=5)))
        lim = (f'<limit lower={quoteattr(draw(attr))} upper={quoteattr(draw(attr))} effort={quoteattr(draw(attr))} '
               f'velocity={quoteattr(draw(attr))}/>') if draw(st.booleans()) else ""
        dyn = f'<dynamics damping={quoteattr(draw(attr))} friction={quoteattr(draw(attr))}/>' \
            if draw(st.booleans()) else ""
        parts.append(f'<joint name={quoteattr(jname + str(k))} type="{jtype}"><parent link={quoteattr(parent)}/>'
                     f'<child link={quoteattr(child)}/><origin xyz={quoteattr(draw(triple))} rpy={quoteattr(draw(triple))}/>'
                     f'<axis xyz={quoteattr(draw(triple))}/>{lim}{dyn}</joint>')
    rname = draw(st.one_of(st.sampled_from(["2dof_planar", "_r", "r_", "a__b", "my robot", ""]), st.text(max_size=8)))
    return f"<robot name={quoteattr(rname)}>{''.join(parts)}</robot>"


@FUZZ
@given(urdfs())
def test_urdf_texts(text):
    within_bounds(lambda: load_urdf_text(text, "fuzz.urdf"))


def test_the_fuzzer_reaches_robots():
    """The strategies are not all-reject: a good share of the generated specs and URDFs load."""
    loaded = {"urdf": [], "spec": []}

    @settings(_SETTINGS, max_examples=40)
    @given(urdfs(), specs)
    def case(text, data):
        loaded["urdf"].append(within_bounds(lambda: load_urdf_text(text, "fuzz.urdf")) is not None)
        loaded["spec"].append(within_bounds(lambda: build_robot(data, "fuzz.yaml")) is not None)
    case()
    assert sum(loaded["urdf"]) >= 2 and sum(loaded["spec"]) >= 2, {k: sum(v) for k, v in loaded.items()}
    assert math.isfinite(float(load_spec_text("name: a\nconvention: dh\njoints: [{a: 1, alpha: 0, d: 0, theta: 0}]")
                               .numeric("fk")([0.0])[0, 3]))
