"""Generated code vs Pinocchio: C per-call time, operation counts, export time, Python call overhead, batch throughput.

    python bench/bench_codegen.py [--robots panda,panda_hand,ur5,allegro] [--iterations 200000] [--batch 100000] [--repeat 5]

* C: the generated NAME_bench (``make bench``: every function in a tight loop over a pool of
  64 fixed states) next to bench/pinocchio_harness.cpp (Pinocchio 4 header-only, -O3, the same
  loop and pool), both built with the same compiler here, run alternately ``--repeat`` times (the
  best time of each function is kept: the machine may be shared). The export holds the contract's functions
  and the derivatives: ``rnea_derivatives`` (vs ``computeRNEADerivatives``), ``aba_derivatives`` (vs
  ``computeABADerivatives``) and ``Minv`` (vs ``computeMinverse``); next to each time, its SX
  instruction count and multiplications / additions / transcendental calls (from the SX graph), and
  for the derivatives the instruction counts of both methods (analytical recursions, algorithmic
  differentiation; the export keeps the smaller). The harness takes about two
  minutes to compile, so its binary is cached in bench/.cache (git-ignored) keyed by the
  source, the flags and the compiler version.
* export: wall time of ``python -m symkin export ROBOT --out DIR`` (process start to built
  library), and the make part of it; and (``--export-times``, also alone with ``--only-export``) the
  wall time of the default export, of ``--functions tau`` and of ``--portable`` (best of
  ``--repeat`` fresh exports each, no build cache).
* Python: ``NAME.tau(q, qd, qdd)`` on one state (extension and ctypes backends) next to
  ``pinocchio.rnea`` from Python, in the same run; and 100,000 states in one batched call vs
  a Python loop over ``pinocchio.rnea``.
Robots: the built-ins ``panda`` (bare flange), ``panda_hand`` (the arm with the Franka hand, the
fingers locked: its C should stay within 10 % of ``panda``'s) and ``ur5``, and the trees of
example-robot-data's URDFs: ``allegro`` (the 16-joint hand, four fingertips) and ``baxter`` (two
arms, 14 joints); for these Pinocchio's model is the full URDF reduced by the same locks
(tests/robot_data.reduced_pinocchio_model), and a tree's fk/jacobian rows are per tip
(``fk_<tip>``: one Pinocchio forwardKinematics serves every tip).
Floating bases (Pinocchio's ``JointModelFreeFlyer`` root, the harness's ``FF`` joint): ``solo12``,
``anymal`` (b) and ``talos`` (full, grippers locked) with ``--floating-base``: ``M``, ``tau``, ``qdd``
and the derivatives vs ``crba``, ``rnea``, ``aba``, ``computeRNEADerivatives``, ``computeABADerivatives``;
their states draw q in [-1, 1] with each quaternion normalised. Robots standing on point contacts
(``solo12_stance``, ``anymal_stance``: the four feet, ``--contact FOOT``): the constrained ``qdd`` and
``constraint_forces`` vs ``constraintDynamics`` (CONTACT_3D, LOCAL_WORLD_ALIGNED, mu = 0, one
iteration: the plain KKT solve, which returns both), also their sum. Closed loops between two moving
bodies (``delta``: the built-in Delta robot, 12 joints, 3 point loops of 3 rows; ``gripper``: the
2F-85 linkage of tests/data/mjcf/linkage_gripper.xml without its joint coupling, 6 joints, 2 planar
point loops; ``robotiq_2f85``: Menagerie's 2F-85, tests/data/mjcf/robotiq_2f85_nomesh.xml, without its
joint coupling, 8 joints, 2 planar point loops): ``constraintDynamics`` with a RigidConstraintModel between the two joints' frames (the
harness's ``L3`` lines), its models built by tests/pin_constraints.py from the same constants; before
timing, the exported ``qdd`` and ``constraint_forces`` are checked against Pinocchio's on assembled
states (1e-9). The Python section is for the
fixed-base robots only. ``--export-only`` builds the exports, ``--reuse`` times them again.
Prints ratios (generated / Pinocchio: below 1 means the generated code is faster).
"""
from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
import subprocess
import sys
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "bench" / ".cache"
HARNESS = ROOT / "bench" / "pinocchio_harness.cpp"
sys.path.insert(0, str(ROOT / "tests"))

URDFS = {"panda": ("panda_description/urdf/panda.urdf", "panda_link8"),
         "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0")}
#: built-ins whose Pinocchio model is the full URDF reduced by the locks (relative path, tips)
WHOLE = {"panda_hand": ("panda_description/urdf/panda.urdf", ["panda_hand_tcp"])}
#: trees loaded from example-robot-data's URDFs: name -> (relative path, --tip or None for every leaf)
TREES = {"allegro": ("allegro_hand_description/urdf/allegro_right_hand.urdf", None),
         "baxter": ("baxter_description/urdf/baxter.urdf", "left_gripper,right_gripper")}
PINOCCHIO_OF = {"fk": "forwardKinematics", "jacobian_base": "computeJointJacobians",
                "jacobian_space": "computeJointJacobians", "jacobian_body": "computeJointJacobians",
                "M": "crba", "C": "computeCoriolisMatrix", "g": "computeGeneralizedGravity",
                "tau": "rnea", "qdd": "aba", "rnea_derivatives": "computeRNEADerivatives",
                "aba_derivatives": "computeABADerivatives", "Minv": "computeMinverse"}
#: what the benchmark exports: the contract's functions and the dynamics derivatives
FUNCTIONS = "fk,jacobian,M,C,g,tau,qdd,rnea_derivatives,aba_derivatives,Minv"
#: floating-base robots (free-flyer root, Pinocchio's JointModelFreeFlyer): name -> (URDF, symkin export
#: options, Pinocchio joints locked (prefixes; at the neutral configuration), the functions exported)
FLOATING = {"solo12": ("solo_description/robots/solo12.urdf", [], [], "M,tau,qdd,rnea_derivatives,aba_derivatives"),
            "talos": ("talos_data/robots/talos_full_v2.urdf",
                      ["--lock", "gripper_left_joint=0", "--lock", "gripper_right_joint=0"], ["gripper_"],
                      "M,tau,qdd,rnea_derivatives,aba_derivatives")}
#: floating robots standing on point contacts (the feet held on the world): name -> (floating robot, feet);
#: the constrained qdd (and lambda) vs Pinocchio's constraintDynamics with CONTACT_3D models
CONTACTS = {"solo12_stance": ("solo12", ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
            "anymal_stance": ("anymal", ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"])}
FLOATING["anymal"] = ("anymal_b_simple_description/robots/anymal.urdf", [], [], "M,tau,qdd,rnea_derivatives,aba_derivatives")
#: closed loops between two moving bodies (Pinocchio's RigidConstraintModel between two joints, the harness's
#: ``L3`` lines): name -> (what symkin.load takes, a transform of the MJCF text or None, Pinocchio's proximal
#: (mu, iterations)). ``gripper``: the 2F-85 linkage of tests/data/mjcf/linkage_gripper.xml without its
#: ``<joint>`` coupling (Pinocchio's constraint models have no joint coupling), two point loops; planar, so
#: symkin keeps 2 rows of each and Pinocchio needs mu > 0 for the redundant out-of-plane row (one
#: iteration with mu = 1e-12 gives the rigid solution to 1e-9: checked in the run).
LOOPS = {"delta": ("delta", None, (0.0, 1)),
         "gripper": (str(ROOT / "tests" / "data" / "mjcf" / "linkage_gripper.xml"), "drop_coupling", (1e-12, 1)),
         "robotiq_2f85": (str(ROOT / "tests" / "data" / "mjcf" / "robotiq_2f85_nomesh.xml"), "drop_coupling",
                          (1e-12, 1))}
CONSTRAINED_FUNCTIONS = "qdd,constraint_forces"
#: the methods of the derivative functions whose instruction counts are tabled
METHODS = {"rnea_derivatives": ("analytic", "ad"), "aba_derivatives": ("analytic", "ad"), "Minv": ("aba", "ldl")}
DEFINES = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
           "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12", "-DNDEBUG"]
CXXFLAGS = ["-O3", "-std=c++17"]


def _site_include():
    import casadi
    import pinocchio
    prefix = None
    for parent in Path(pinocchio.__file__).resolve().parents:
        if (parent / "cmeel.prefix" / "include" / "pinocchio" / "multibody.hpp").is_file():
            prefix = parent / "cmeel.prefix" / "include"
            break
    if prefix is None:
        raise SystemExit("Pinocchio's headers (cmeel.prefix/include) not found; install the `pin` wheel")
    eigen = prefix / "eigen3"
    if not (eigen / "Eigen").is_dir():
        eigen = Path(casadi.__file__).parent / "include" / "eigen3"
    return [f"-I{prefix}", f"-I{eigen}"]


def harness() -> Path:
    """The compiled Pinocchio harness (built once, cached)."""
    cxx = os.environ.get("CXX") or shutil.which("c++") or shutil.which("g++")
    if not cxx:
        raise SystemExit("no C++ compiler")
    version = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout
    flags = CXXFLAGS + DEFINES + _site_include()
    key = hashlib.sha256((HARNESS.read_text() + " ".join(flags) + version).encode()).hexdigest()[:12]
    CACHE.mkdir(parents=True, exist_ok=True)
    (CACHE / ".gitignore").write_text("*\n")
    binary = CACHE / f"pinocchio_harness-{key}"
    if not binary.exists():
        print(f"compiling the Pinocchio harness (about two minutes, once) -> {binary}", flush=True)
        t0 = time.perf_counter()
        # Pinocchio's own headers warn about their deprecated constraint API: shown only if the build fails
        proc = subprocess.run([cxx, *flags, str(HARNESS), "-o", str(binary) + ".tmp"], capture_output=True, text=True)
        if proc.returncode != 0:
            raise SystemExit(f"the Pinocchio harness did not compile:\n{proc.stderr[-4000:]}")
        os.replace(str(binary) + ".tmp", binary)
        print(f"  compiled in {time.perf_counter() - t0:.0f} s", flush=True)
    return binary


def load_robot(name):
    """``(robot, what symkin export takes)``: a built-in by name, a tree from its URDF, a floating robot
    (``--floating-base``), one standing on contacts (``--contact FOOT`` each)."""
    import symkin
    from robot_data import urdf
    if name in LOOPS:
        source = _loop_source(name)
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # the planar loops' left-out rows (said on the export's stderr)
            return symkin.load(source), [source]
    if name in CONTACTS or name in FLOATING:
        base, feet = CONTACTS[name] if name in CONTACTS else (name, [])
        rel, opts, _, _ = FLOATING[base]
        args = [str(urdf(rel)), "--floating-base", *opts] + [x for f in feet for x in ("--contact", f)]
        lock = {opts[k + 1].split("=")[0]: float(opts[k + 1].split("=")[1]) for k in range(0, len(opts), 2)}
        return symkin.load(str(urdf(rel)), floating_base=True, contacts=feet or None,
                           **({"lock": lock} if lock else {})), args
    if name in TREES:
        rel, tip = TREES[name]
        return symkin.load(str(urdf(rel)), tip=tip), [str(urdf(rel))] + (["--tip", tip] if tip else [])
    return symkin.load(name), [name]


def _loop_source(name):
    """What ``symkin.load`` / ``symkin export`` take for a ``LOOPS`` robot (a rewritten MJCF in the cache)."""
    source, transform, _ = LOOPS[name]
    if transform is None:
        return source
    text = Path(source).read_text()
    head, rest = text.split("<equality>")                      # drop_coupling: the <joint> equalities out
    body, tail = rest.split("</equality>")
    text = head + "<equality>" + re.sub(r"<joint\b[^>]*/>", "", body) + "</equality>" + tail
    CACHE.mkdir(parents=True, exist_ok=True)
    out = CACHE / f"{name}_loops.xml"
    out.write_text(text)
    return str(out)


def functions_of(name):
    if name in CONTACTS or name in LOOPS:
        return CONSTRAINED_FUNCTIONS
    return FLOATING[name][3] if name in FLOATING else FUNCTIONS


def pinocchio_model(robot, name):
    """Pinocchio's model of the robot (the same constants as symkin's)."""
    import pinocchio as pin
    from robot_data import reduced_pinocchio_model, urdf
    from test_builtin_robots import _chain_only_urdf
    if name in LOOPS:
        from pin_constraints import pinocchio_model as model_of_spec
        return model_of_spec(robot)[0]
    if name in CONTACTS or name in FLOATING:
        base, feet = CONTACTS[name] if name in CONTACTS else (name, [])
        rel, _, locked, _ = FLOATING[base]
        model = pin.buildModelFromUrdf(str(urdf(rel)), pin.JointModelFreeFlyer())
        if locked:
            ids = [model.getJointId(n) for n in model.names if any(n.startswith(p) for p in locked)]
            model = pin.buildReducedModel(model, ids, pin.neutral(model))
        model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
        assert (model.nq, model.nv) == (robot.nq, robot.nv), (model.nq, model.nv, robot.nq, robot.nv)
        return model
    if name in TREES or name in WHOLE:
        rel, tips = (TREES[name][0], robot.tips) if name in TREES else WHOLE[name]
        model = reduced_pinocchio_model(urdf(rel).read_text(), None, tips)
    else:
        rel, tip = URDFS[name]
        model = pin.buildModelFromXML(_chain_only_urdf(urdf(rel), tip))
    model.armature = np.array([float(j.motor_inertia * j.gear_ratio ** 2) for j in robot.joints])
    return model


def pinocchio_contacts(model, name, robot=None):
    """The rigid constraints of the bench robot: the feet of a robot standing on the world (``CONTACTS``,
    ``[("C3", joint id, SE3 on the joint)]``), the closed loops of a ``LOOPS`` robot (``[("L3", joint1,
    SE3 on it, joint2, SE3 on it)]``, from tests/pin_constraints.constraint_models)."""
    if name in LOOPS:
        return [("L3" if cm.type == _pin().ContactType.CONTACT_3D else "L6", cm.joint1_id, cm.joint1_placement,
                 cm.joint2_id, cm.joint2_placement) for cm in loop_constraint_models(robot, model)]
    feet = CONTACTS[name][1] if name in CONTACTS else []
    return [("C3", model.frames[model.getFrameId(f)].parentJoint, model.frames[model.getFrameId(f)].placement)
            for f in feet]


def _pin():
    import pinocchio
    return pinocchio


def loop_constraint_models(robot, model):
    """Pinocchio's ``RigidConstraintModel`` of each loop of ``robot`` on ``model`` (tests/pin_constraints)."""
    from pin_constraints import constraint_models, pinocchio_model as model_of_spec
    _, frames = model_of_spec(robot)
    return constraint_models(robot, model, frames)


def model_text(model, contacts=(), proximal=(0.0, 1)) -> str:
    lines = [f"{model.njoints - 1} " + " ".join(repr(float(x)) for x in model.gravity.linear)]
    for i in range(1, model.njoints):
        kind = model.joints[i].shortname().replace("JointModel", "")   # RX RY RZ PX PY PZ, or ...Unaligned
        axis = [0.0, 0.0, 1.0]
        if kind in ("RevoluteUnaligned", "PrismaticUnaligned"):
            axis = list(model.joints[i].extract().axis)
            kind = "RU" if kind.startswith("Revolute") else "PU"
        elif kind == "FreeFlyer":
            kind = "FF"
        elif kind not in ("RX", "RY", "RZ", "PX", "PY", "PZ"):
            raise SystemExit(f"joint kind {kind} is not supported by the harness")
        M = model.jointPlacements[i]
        Y = model.inertias[i]
        I = Y.inertia
        nums = axis + [model.parents[i]] + list(M.rotation.ravel()) + list(M.translation) + [Y.mass] + \
            list(Y.lever) + [I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]]
        lines.append(kind + " " + " ".join(repr(float(x)) if not isinstance(x, int) else str(x) for x in nums))
    def se3(M):
        return " ".join(repr(float(x)) for x in list(M.rotation.ravel()) + list(M.translation))
    lines.append("armature " + " ".join(repr(float(x)) for x in np.asarray(model.armature).ravel()))
    if contacts:
        lines.append(f"{len(contacts)} {float(proximal[0])!r} {int(proximal[1])}")
        for kind, joint, M, *other in contacts:
            lines.append(f"{kind} {joint} {se3(M)}" + (f" {other[0]} {se3(other[1])}" if other else ""))
    return "\n".join(lines) + "\n"


def parse_table(text):
    return {line.split()[0]: float(line.split()[1]) for line in text.splitlines() if line.strip()}


def operation_table(robot, functions=FUNCTIONS):
    """``{key: OperationCounts}`` of every exported function, from the same SX graphs the export compiles."""
    from symkin.codegen import catalog
    from symkin.codegen.operations import count_operations
    return {e.key: count_operations(e.c_function(e.key)) for e in catalog.collect(robot, functions.split(","))}


def c_parts_lines(robot, functions=FUNCTIONS):
    """What the single-state C of ``aba_derivatives`` runs (docs/derivatives.md): the SX instructions of its
    CasADi part (dtau/dq, dtau/dqd at the forward-dynamics qdd, Minv) and the multiply-adds of the loop
    forming -Minv X."""
    from symkin.codegen import catalog
    lines = []
    for e in catalog.collect(robot, functions.split(",")):
        if e.minv_parts is None:
            continue
        f = e.c_parts_function(e.key)
        mads = (f.nnz_out(0) + f.nnz_out(1)) * robot.nv
        lines.append(f"  {e.key} in the C: CasADi's code {f.n_instructions()} SX instructions (dtau/dq, dtau/dqd "
                     f"at qdd, Minv), then -Minv X in a vectorised loop: {mads} multiply-adds")
    return lines


def timed(fn, number):
    best = min(timeit.repeat(fn, number=number, repeat=5))
    return best / number


def pinocchio_of(key, constrained=False):
    """The Pinocchio algorithm a generated function is timed against (per-tip keys: fk_<tip>, ...)."""
    if constrained and key in ("qdd", "constraint_forces"):
        return "constraintDynamics"
    if key in PINOCCHIO_OF:
        return PINOCCHIO_OF[key]
    return PINOCCHIO_OF["fk" if key.startswith("fk_") else "jacobian_base"]


def export_robot(name, out_root, reuse=False, c_only=False):
    """``(robot, out dir, export wall s, make s)``: ``symkin export`` of the bench robot ``name`` (its
    functions) and its bench program built; ``reuse``: keep an export already there (times None);
    ``c_only``: export the sources alone and compile ``NAME.c`` (and the large functions' units) with the
    Makefile's flags, no batch kernels (times None: a loaded machine's shortcut)."""
    robot, source = load_robot(name)
    out = out_root / name
    if reuse and (out / f"{robot.name}_bench").exists():
        return robot, out, None, None
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "symkin", "export", *source, "--out", str(out),
                           "--functions", functions_of(name)] + (["--no-build"] if c_only else []),
                          capture_output=True, text=True)
    if proc.returncode:
        raise SystemExit(f"export of {name} failed:\n{proc.stderr}")
    export_s = time.perf_counter() - t0
    found = re.search(r"\(([\d.]+) s of", proc.stdout + proc.stderr)        # "built ... (X s of Y s)"
    make_s = float(found.group(1)) if found else float("nan")
    # the bench program against the library the export built (`make bench` would rebuild the batch
    # kernels for every CPU variant: three times the export's own build)
    cc = os.environ.get("CC") or shutil.which("cc") or "cc"
    objects = [f"lib{robot.name}.a"]
    if c_only:        # NAME.c and the large functions' NAME_<key>.c (docs/codegen.md), two at a time
        units = [o[:-2] for o in _makefile_objects(out) if o != f"{robot.name}_batch.o"]
        procs = []
        for unit in units:
            procs.append(subprocess.Popen([cc, "-O3", "-Wall", "-Wextra", "-c", f"{unit}.c", "-o", f"{unit}.o"],
                                          cwd=out, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            if len(procs) == 2 or unit == units[-1]:
                if any(p.wait() for p in procs):
                    raise SystemExit(f"compiling {out} failed")
                procs = []
        objects = [f"{u}.o" for u in units]
        export_s = make_s = None
    subprocess.run([cc, "-O3", "-pthread", "-o", f"{robot.name}_bench", f"{robot.name}_bench.c", *objects, "-lm"],
                   cwd=out, check=True, capture_output=True)
    return robot, out, export_s, make_s


def _makefile_objects(out):
    """The object files of an export's library (its Makefile's ``OBJECTS``)."""
    line = next(x for x in (out / "Makefile").read_text().splitlines() if x.startswith("OBJECTS = "))
    return line.split("=", 1)[1].split()


def loop_states(robot, rng, k):
    """``k`` assembled states ``(q, qd, tau)`` of a closed-loop robot (the loops closed, qd in the null space)."""
    import symkin
    S = robot.numeric("null_space")
    n_i = len(robot.independent_coordinates())
    out = []
    for _ in range(k):
        q = symkin.assemble(robot, rng.uniform(-0.3, 0.3, n_i))
        out.append((q, (S(q) @ rng.normal(size=n_i)).ravel(), rng.normal(size=robot.n) * 0.05))
    return out


def check_loops(robot, model, out, proximal):
    """The exported C's ``qdd`` and ``constraint_forces`` (the generated module) against Pinocchio's
    ``constraintDynamics`` on the very model and constraints the harness reads, with its settings, on a
    few assembled states: prints the largest relative difference (and stops above 1e-9)."""
    import pinocchio as pin
    from helpers import import_generated
    mod = import_generated(out, robot.name)
    from pin_constraints import constraint_setup
    data, models, datas = constraint_setup(model, loop_constraint_models(robot, model))
    settings = pin.ProximalSettings(1e-12, float(proximal[0]), int(proximal[1]))
    rows = []                               # symkin's rows among Pinocchio's (3 per point, 6 per pose)
    start = 0
    for c in robot.constraints:
        rows += [start + k for k in c.axes]
        start += 3 if c.type == "point" else 6
    viscous = np.array([float(j.viscous) for j in robot.joints])       # symkin's h has the joints' damping
    coulomb = np.array([float(j.coulomb) for j in robot.joints])
    worst = 0.0
    for q, v, tau in loop_states(robot, np.random.default_rng(3), 4):
        applied = tau - viscous * v - coulomb * np.sign(v)
        ddq = np.array(pin.constraintDynamics(model, data, q, v, applied, models, datas, settings))
        lam = np.array(data.lambda_c)[rows]
        for got, ref in ((mod.qdd(q, v, tau), ddq), (mod.constraint_forces(q, v, tau), lam)):
            worst = max(worst, float(np.max(np.abs(np.ravel(got) - ref)) / max(1.0, float(np.max(np.abs(ref))))))
    print(f"{robot.name}: exported qdd and lambda vs pin.constraintDynamics (mu = {proximal[0]:g}, "
          f"{proximal[1]} iteration(s)) on 4 assembled states: max relative difference {worst:.1e}")
    if worst > 1e-9:
        raise SystemExit(f"{robot.name}: the exported constrained dynamics differ from Pinocchio's ({worst:.1e})")


def check_harness(binary, model_file, model, contacts, proximal):
    """The harness's ``check`` mode (its first pool state and ``constraintDynamics`` on it) against
    pinocchio's Python bindings on the model and constraints bench_codegen wrote: the model file was read
    as meant (stops above 1e-9 relative)."""
    import pinocchio as pin
    text = subprocess.run([str(binary), str(model_file), "1", "check"], capture_output=True, text=True,
                          check=True).stdout
    got = {line.split()[0]: np.array([float(x) for x in line.split()[1:]]) for line in text.splitlines() if line}
    from pin_constraints import constraint_setup
    cms = []
    for kind, joint, M, *other in contacts:
        ctype = pin.ContactType.CONTACT_6D if kind.endswith("6") else pin.ContactType.CONTACT_3D
        args = (joint, M, other[0], other[1]) if other else (joint, M)
        cms.append(pin.RigidConstraintModel(ctype, model, *args, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
    data, models, datas = constraint_setup(model, cms)
    settings = pin.ProximalSettings(1e-12, float(proximal[0]), int(proximal[1]))
    ddq = np.array(pin.constraintDynamics(model, data, got["q"], got["v"], got["tau"], models, datas, settings))
    worst = max(float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))
                for a, b in ((got["ddq"], ddq), (got["lambda"], np.array(data.lambda_c))))
    print(f"harness: its model file read back, constraintDynamics equal to pinocchio's bindings to {worst:.1e}")
    if worst > 1e-9:
        raise SystemExit(f"the harness read {model_file} differently from the model written ({worst:.1e})")


def run(name, iters, batch, out_root, binary, repeat=1, reuse=False, c_only=False):
    import pinocchio as pin
    robot, out, export_s, make_s = export_robot(name, out_root, reuse, c_only)
    _, source = load_robot(name)
    robot_name = robot.name
    functions = functions_of(name)
    model = pinocchio_model(robot, name)
    proximal = LOOPS[name][2] if name in LOOPS else (0.0, 1)
    contacts = pinocchio_contacts(model, name, robot)
    (out / "pinocchio_model.txt").write_text(model_text(model, contacts, proximal))
    if name in LOOPS:
        if c_only:                 # the check imports the generated module: it needs the library
            subprocess.run(["make", "-s", "-j2", "-C", str(out), "all"], check=True)
        check_loops(robot, model, out, proximal)
    if contacts:
        check_harness(binary, out / "pinocchio_model.txt", model, contacts, proximal)
    gen, ref, ratios = {}, {}, {}
    rounds = []                    # each repeat's (generated, Pinocchio) tables: the range of the ratios
    for _ in range(repeat):        # alternate the two programs; keep each function's best (a shared machine)
        this = []
        for table, cmd in ((gen, [str(out / f"{robot_name}_bench"), str(iters)]),
                           (ref, [str(binary), str(out / "pinocchio_model.txt"), str(iters)])):
            run = parse_table(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
            this.append(run)
            for k, ns in run.items():
                table[k] = min(ns, table.get(k, ns))
        rounds.append(this)
        for k, ns in this[0].items():           # the ratio of this repeat (the two runs next to each other)
            ratios.setdefault(k, []).append(ns / this[1][pinocchio_of(k, bool(robot.constraints))])
    counts = operation_table(robot, functions)
    what = f"nq = {robot.nq}, nv = {robot.nv}" if robot.multi_dof else f"{robot.n} joints"
    if robot.constraints:
        what += f", {len(robot.constraint_rows)} constraint rows"
    print(f"\n== {name} ({what}): C, ns per call (same loop, same compiler, -O3)")
    print(f"{'generated':<18}{'ns':>9}   {'Pinocchio C++':<26}{'ns':>9}  ratio  {'instr':>6} {'mul':>6} {'div':>4} "
          f"{'add':>6} {'trans':>5}  ratio per repeat (min-max)")
    for key, ns in gen.items():
        pname = pinocchio_of(key, bool(robot.constraints))
        c = counts[key]
        print(f"{key:<18}{ns:>9.1f}   {pname:<26}{ref[pname]:>9.1f}  {ns / ref[pname]:5.2f}  {c.instructions:>6} "
              f"{c.multiplications:>6} {c.divisions:>4} {c.additions:>6} {c.transcendental:>5}  "
              f"{min(ratios[key]):.2f}-{max(ratios[key]):.2f}")
    if robot.constraints:
        both = gen["qdd"] + gen["constraint_forces"]
        print(f"{'qdd + lambda':<18}{both:>9.1f}   {'constraintDynamics':<26}{ref['constraintDynamics']:>9.1f}  "
              f"{both / ref['constraintDynamics']:5.2f}  (two generated calls vs one: Pinocchio returns both)")
        if repeat > 1:              # the ratio of each repeat (the two programs run one after the other)
            for key in ("qdd", "constraint_forces"):
                r = [g[key] / p["constraintDynamics"] for g, p in rounds]
                print(f"  {key}: ratio per repeat {min(r):.2f}-{max(r):.2f} over {repeat} repeats "
                      f"({', '.join(f'{x:.2f}' for x in r)})")
    for key, methods in METHODS.items():
        if key not in functions.split(","):
            continue
        counted = []
        for m in methods:
            try:
                counted.append(f"{m} {robot.function(key, method=m).n_instructions()}")
            except ValueError:          # e.g. no analytical recursions for multi-DoF joints
                counted.append(f"{m} n/a")
        both = ", ".join(counted)
        print(f"  {key}: SX instructions by method: {both} (exported: {counts[key].instructions})")
    for line in c_parts_lines(robot, functions):
        print(line)
    if export_s is not None:
        print(f"export to built library: {export_s:.2f} s wall (`python -m symkin export {' '.join(source)}`; "
              f"make {make_s:.2f} s)")

    if robot.multi_dof or name in LOOPS:    # the Python section below draws fixed-base open-chain states (tau, fk)
        return
    # Python
    sys.path.insert(0, str(out))
    import importlib
    import importlib.util
    mod = importlib.import_module(robot_name)
    os.environ["SYMKIN_BACKEND"] = "ctypes"
    spec = importlib.util.spec_from_file_location(f"{robot_name}_ctypes", out / f"{robot_name}.py")
    mod_ct = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod_ct)
    del os.environ["SYMKIN_BACKEND"]
    sys.path.pop(0)
    data = model.createData()
    rng = np.random.default_rng(0)
    q, qd, qdd = (rng.uniform(-1, 1, robot.n) for _ in range(3))
    n_calls = 100000
    t_ext = timed(lambda: mod.tau(q, qd, qdd), n_calls)
    t_ct = timed(lambda: mod_ct.tau(q, qd, qdd), n_calls // 10)
    t_pin = timed(lambda: pin.rnea(model, data, q, qd, qdd), n_calls)
    link = {} if len(mod.tips) == 1 else {"link": mod.tips[0]}
    t_fk = timed(lambda: mod.fk(q, **link), n_calls)
    t_pin_fk = timed(lambda: pin.forwardKinematics(model, data, q), n_calls)
    print(f"Python, one state: {robot_name}.tau {t_ext * 1e6:.2f} us ({mod.BACKEND}), {t_ct * 1e6:.2f} us (ctypes); "
          f"pinocchio.rnea {t_pin * 1e6:.2f} us; ratio {t_ext / t_pin:.2f}")
    print(f"                   {robot_name}.fk {t_fk * 1e6:.2f} us; pinocchio.forwardKinematics {t_pin_fk * 1e6:.2f} us")
    if batch:
        Q, V, A = (rng.uniform(-1, 1, (batch, robot.n)) for _ in range(3))
        t_batch = timed(lambda: mod.tau(Q, V, A), 1)
        out_pin = np.empty((batch, robot.n))

        def loop():
            for k in range(batch):
                out_pin[k] = pin.rnea(model, data, Q[k], V[k], A[k])
        t0 = time.perf_counter()
        loop()
        t_loop = time.perf_counter() - t0
        friction = np.array([float(j.viscous) for j in robot.joints]) * V + \
            np.array([float(j.coulomb) for j in robot.joints]) * np.sign(V)
        err = np.abs(mod.tau(Q, V, A) - (out_pin + friction)).max()
        print(f"batch of {batch}: {robot_name}.tau(Q, V, A) {t_batch * 1e3:.1f} ms "
              f"({batch / t_batch / 1e6:.2f} M states/s); Python loop over pinocchio.rnea {t_loop * 1e3:.0f} ms "
              f"({batch / t_loop / 1e6:.3f} M states/s); speed-up {t_loop / t_batch:.0f}x; max |diff| {err:.1e}")


def export_times(names, repeat, out_root):
    """Best wall time of a fresh ``symkin export`` (process start to built library, an empty cache folder):
    the default functions, ``--functions tau``, and the default functions with ``--portable``."""
    import tempfile
    env = dict(os.environ)
    print("\n== export wall time, best of %d (process start to built library and extension)" % repeat)
    print(f"{'robot':<12}{'default':>10}{'(make)':>9}{'tau':>9}{'(make)':>9}{'--portable':>12}{'(make)':>9}")
    for name in names:
        _, source = load_robot(name)
        row = []
        for extra in ([], ["--functions", "tau"], ["--portable"]):
            best = (float("inf"), 0.0)
            for _ in range(repeat):
                out = out_root / f"times-{name}"
                shutil.rmtree(out, ignore_errors=True)
                env["SYMKIN_CACHE"] = tempfile.mkdtemp(prefix="symkin-bench-")      # no earlier build to reuse
                t0 = time.perf_counter()
                proc = subprocess.run([sys.executable, "-m", "symkin", "export", *source, "--out", str(out), *extra],
                                      capture_output=True, text=True, check=True, env=env)
                wall = time.perf_counter() - t0
                shutil.rmtree(env["SYMKIN_CACHE"], ignore_errors=True)
                found = re.search(r"\(([\d.]+) s of", proc.stdout + proc.stderr)
                make = float(found.group(1)) if found else float("nan")
                best = min(best, (wall, make))
            row += list(best)
        print(f"{name:<12}" + "".join(f"{v:>10.2f}{m:>9.2f}" for v, m in zip(row[::2], row[1::2])))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="panda,panda_hand,ur5,allegro,baxter")
    p.add_argument("--iterations", type=int, default=200000)
    p.add_argument("--batch", type=int, default=100000)
    p.add_argument("--repeat", type=int, default=5,
                   help="runs of both C programs, alternating; the best time of each function is kept")
    p.add_argument("--export-times", action="store_true",
                   help="also the wall time of default, --functions tau and --portable exports")
    p.add_argument("--only-export", action="store_true", help="only the export wall times (no Pinocchio harness)")
    p.add_argument("--reuse", action="store_true",
                   help="keep the exports already in bench/.cache/export (time them again, no new export)")
    p.add_argument("--c-only", action="store_true",
                   help="export the sources and compile NAME.c (and the large functions' NAME_<key>.c) alone for "
                        "the bench program (no batch kernels, no export time): the shortcut on a loaded machine")
    p.add_argument("--harness", type=Path, default=None,
                   help="a Pinocchio harness binary already compiled from bench/pinocchio_harness.cpp")
    p.add_argument("--export-only", action="store_true",
                   help="only export and build the robots' bench programs (no Pinocchio harness)")
    args = p.parse_args(argv)
    if args.export_only:
        out_root = CACHE / "export"
        out_root.mkdir(parents=True, exist_ok=True)
        for name in args.robots.split(","):
            _, out, export_s, make_s = export_robot(name.strip(), out_root, args.reuse, args.c_only)
            print(f"{name}: exported to {out}" + ("" if export_s is None else f" in {export_s:.1f} s (make {make_s:.1f} s)"),
                  flush=True)
        return
    if args.only_export:
        out_root = CACHE / "export"
        out_root.mkdir(parents=True, exist_ok=True)
        export_times([n.strip() for n in args.robots.split(",")], args.repeat, out_root)
        return
    binary = args.harness or harness()
    cpu = ""
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"machine: {cpu or 'unknown CPU'}, {os.cpu_count()} cores; generated C built with the Makefile's "
          f"-O3, Pinocchio harness with {' '.join(CXXFLAGS)}")
    out_root = CACHE / "export"
    out_root.mkdir(parents=True, exist_ok=True)
    for name in args.robots.split(","):
        run(name.strip(), args.iterations, args.batch, out_root, binary, args.repeat, args.reuse, args.c_only)
    if args.export_times:
        export_times([n.strip() for n in args.robots.split(",")], args.repeat, out_root)


if __name__ == "__main__":
    main()
