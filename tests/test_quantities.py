"""The one table of quantities: eval, the export catalog and the docs all read it."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import symkin
from symkin import functions
from symkin.cli import main
from symkin.codegen import catalog

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_docs_table_is_the_quantity_table():
    text = (DOCS / "cli.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- quantities: generated from symkin.quantities -->\n(.*?)<!-- /quantities -->", text, re.S)
    assert m, "docs/cli.md lost its quantity table"
    assert m.group(1) == functions.quantity_table(), "regenerate the table in docs/cli.md from quantity_table()"


def test_every_quantity_evaluates_with_the_inputs_the_table_names(capsys):
    from symkin.constraints.builders import CONSTRAINT_QUANTITIES
    plain = symkin.load("puma560")
    loop = symkin.load("puma560", contacts=["tool"])       # the constrained quantities: the tool held, 3 DoF left
    inputs = {"q": [0.1] * 6, "qd": [0.2] * 6, "qdd": [0.3] * 6, "tau": [1.0] * 6, "wrench": [1, 2, 3, 0.1, 0.2, 0.3]}
    for name in functions.evaluable():
        r = loop if name in CONSTRAINT_QUANTITIES else plain
        q = functions.QUANTITIES[name]
        args = {k: inputs[k] for k in q.inputs}
        value = r.evaluate(name, args.pop("q", inputs["q"]), **args)
        shape = np.shape(value)
        assert {"matrix": 2, "vector": 1, "scalar": 0}[q.kind] == len(shape), name


def test_eval_choices_and_export_defaults_come_from_the_table(capsys):
    assert catalog.DEFAULT_FUNCTIONS == functions.CORE
    assert main(["eval", "planar2r", "nonsense", "--q", "0,0"]) == 2
    err = capsys.readouterr().err
    assert all(name in err for name in functions.evaluable())
    e = {x.key: x for x in catalog.collect(symkin.load("planar2r"), ["g", "jacobian"])}
    assert e["g"].out_shape == (2,) and e["g"].summary == functions.QUANTITIES["g"].summary
    assert "LOCAL_WORLD_ALIGNED" in e["jacobian_base"].summary


def test_link_applies_only_to_frame_quantities(capsys):
    assert main(["eval", "planar2r", "fk", "--q", "0.1,0.2", "--link", "link1", "--json"]) == 0
    assert main(["eval", "planar2r", "M", "--q", "0.1,0.2", "--link", "link1"]) == 2
    assert "does not take --link" in capsys.readouterr().err
    assert main(["eval", "planar2r", "fk", "--q", "0.1,0.2", "--link", "elbow"]) == 2
    assert "no link 'elbow'" in capsys.readouterr().err


@pytest.mark.parametrize("link, index", [("link1", 0), ("link2", 1)])
def test_fk_of_a_link_is_that_link_frame(link, index):
    r = symkin.load("planar2r")
    q = np.array([0.4, -0.9])
    frames = np.asarray(r.numeric("frames")(q))
    assert np.allclose(r.evaluate("fk", q, link=link), frames[:, 4 * index:4 * index + 4], atol=1e-14)


def test_export_names_are_the_exportable_quantities_and_the_fragments():
    names = catalog.function_names()
    assert names[:len(functions.CORE)] == list(functions.CORE)
    assert set(names) == ({k for k, q in functions.QUANTITIES.items() if q.exportable} | set(catalog.FRAGMENTS))
    assert {"ik", "ik_all"} <= set(catalog.FRAGMENTS) and not hasattr(catalog, "OPTIONAL_FUNCTIONS")
    assert "frames" not in names and "statics" not in names          # not exportable (C has no such entry)


def test_eval_options_follow_the_table():
    """The options each quantity takes, written out here by hand (what the contract says)."""
    want = {"fk": {"link", "point"}, "jacobian": {"frame", "link"}, "M": set(), "C": {"qd"},
            "tau": {"qd", "qdd", "no_friction"}, "qdd": {"qd", "tau", "no_friction"},
            "statics": {"wrench", "frame", "link"}, "jacobian_dot": {"qd", "frame", "link"},
            "dqdd_dtau": set(), "friction": {"qd"}}
    for name, options in want.items():
        assert functions.QUANTITIES[name].eval_options() == options, name
    assert functions.users_of("point") == ["fk"]


def test_a_new_quantity_is_one_decorator(request, capsys):
    """Declared on its builder, a quantity is in eval's choices and help, the export catalog and the table."""
    from symkin.kinematics.sx import make
    from symkin.quantities import builder

    request.addfinalizer(lambda: functions.QUANTITIES.pop("tool_height", None))

    @builder("tool_height", inputs=("q",), kind="scalar", options=("link",), kinematic=True,
             summary="z(q): the height of the tool above the base")
    def _height(robot, chain, s, link=None):
        T = robot.function("fk", link=link)(s.q)
        return make("tool_height", robot, s, ("q",), T[2, 3], "z")

    assert "tool_height" in functions.evaluable() and "tool_height" in catalog.function_names()
    assert "`tool_height` | q | scalar | --link | yes |" in functions.quantity_table()
    r = symkin.load("puma560")
    q = np.array([0.1, -0.4, 0.3, 0.2, 0.5, -0.1])
    assert main(["eval", "puma560", "tool_height", "--q", ",".join(map(str, q)), "--json"]) == 0
    value = json.loads(capsys.readouterr().out)["value"]
    assert abs(value - r.evaluate("fk", q)[2, 3]) < 1e-12            # the independent route: fk's z
    assert main(["eval", "puma560", "tool_height", "--q", ",".join(map(str, q)), "--qd", "0,0,0,0,0,0"]) == 2
    assert "tool_height does not take --qd" in capsys.readouterr().err
    (e,) = catalog.collect(r, ["tool_height"])
    assert e.key == "tool_height" and e.out_shape == (1,) and e.summary.startswith("z(q)")
    with pytest.raises(SystemExit):
        main(["eval", "--help"])
    assert "tool_height" in capsys.readouterr().out


def test_the_table_is_casadi_free():
    import ast
    src = Path(symkin.quantities.__file__).read_text(encoding="utf-8")
    imported = {a.name.split(".")[0] for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Import) for a in n.names}
    imported |= {(n.module or "").split(".")[0] for n in ast.walk(ast.parse(src)) if isinstance(n, ast.ImportFrom)}
    assert "casadi" not in imported and "kinematics" not in imported


def test_the_listing_order_does_not_depend_on_what_was_imported_first(tmp_path):
    """In a fresh interpreter that imports the identification builders before anything else."""
    import subprocess
    import sys
    code = ("import symkin.identification.base_parameters; from symkin import functions; "
            "print(','.join(functions.evaluable()))")
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == ",".join(functions.evaluable())


def test_a_variant_replaces_the_builder_for_the_robots_it_names(request):
    """``quantities.variant``: the constrained ``qdd`` is declared with the constraints, and a variant
    applies to the robots its condition names only (the others keep the quantity's own builder)."""
    import casadi as ca
    from symkin.constraints.builders import constrained_qdd
    from symkin.kinematics.sx import make
    from symkin.quantities import VARIANTS, variant

    qdd = functions.QUANTITIES["qdd"]
    assert qdd.builder_for(symkin.load("fourbar")) is constrained_qdd
    arm, probe = symkin.load("planar2r"), symkin.load("planar2r")
    assert qdd.builder_for(arm) is qdd.build
    before = list(VARIANTS.get("g", []))
    request.addfinalizer(lambda: VARIANTS.__setitem__("g", before))

    def weightless(robot, chain, s):
        return make("g", robot, s, ("q",), ca.SX.zeros(robot.n, 1), "g")
    for _ in range(2):                                               # declaring it again changes nothing
        variant("g", when=lambda robot: robot is probe)(weightless)
    assert VARIANTS["g"] == before + [(VARIANTS["g"][-1][0], weightless)]
    q = np.array([0.3, -0.5])
    assert np.abs(probe.evaluate("g", q)).max() == 0.0
    a1, lc1, lc2, m1, m2, g0 = 1.0, 0.5, 0.4, 1.0, 0.8, 9.81        # robots/planar2r.yaml, gravity along -y
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    textbook = [(m1 * lc1 + m2 * a1) * g0 * c1 + m2 * lc2 * g0 * c12, m2 * lc2 * g0 * c12]
    assert np.allclose(arm.evaluate("g", q), textbook, rtol=0, atol=1e-12)     # the other robot: its own g
