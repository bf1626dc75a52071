"""Generated C an embedded engineer can ship: return codes, the exported symbols, two robots in one
program, CMake (build, install, find_package), the IK's wall-clock budget under threads, one
row-major layout, and no reference to documents that are not shipped.

panda and ur5 are exported (the default functions and ik) once per run, shared with
tests/test_codegen_venv.py (panda) and tests/test_codegen.py (ur5).
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import textwrap

import numpy as np
import pytest

import symkin
from helpers import PANDA_CFLAGS, PANDA_FUNCTIONS, export_builtin  # noqa: E402
from symkin.codegen import catalog
from symkin.codegen import export as ex

SEED = 20260615
HAVE_CC = ex.find_compiler() is not None and shutil.which("make") is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler / make")
needs_nm = pytest.mark.skipif(shutil.which("nm") is None, reason="no nm")
WERROR = "-O2 -Wall -Wextra -Werror"
FUNCTIONS = ["fk", "jacobian", "M", "C", "g", "tau", "qdd", "ik"]

# link 1 massless, link 2 a point mass at its tip: M(q) = m2 [[a1^2 + 2 a1 a2 c2 + a2^2, a1 a2 c2 + a2^2],
# [a1 a2 c2 + a2^2, a2^2]], det M = m2^2 a1^2 a2^2 sin^2 q2: singular where q2 = 0 (exactly, with a1 = a2 = 1)
POINT_MASS = """\
name: pointmass2r
convention: dh
gravity: [0, -9.81, 0]
joints:
  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0, limits: [-pi, pi],
     link: {mass: 0, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}}
  - {name: q2, type: revolute, a: 1, alpha: 0, d: 0, theta: 0, limits: [-pi, pi],
     link: {mass: 1, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}}
"""


def _cc():
    return ex.find_compiler()


def _export(robot, out, functions=FUNCTIONS, **kw):
    ex.export(robot, out, targets=["c"], functions=functions, cflags=WERROR, warn=lambda m: None, **kw)
    return out


def _run(cmd, cwd, **kw):
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, **kw)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """panda and ur5 with FUNCTIONS (CORE and ik) and WERROR, each exported and built once per run
    (helpers.export_builtin; the default targets: the C library is the one `--target c` builds, the folder
    also holds the Python module and the .casadi files): panda shared with tests/test_codegen_venv.py,
    ur5 with tests/test_codegen.py."""
    if not HAVE_CC:
        pytest.skip("no C compiler / make")
    assert tuple(FUNCTIONS) == tuple(catalog.DEFAULT_FUNCTIONS) + ("ik",) == PANDA_FUNCTIONS and WERROR == PANDA_CFLAGS
    return {name: (symkin.load(name), export_builtin(tmp_path_factory, name, FUNCTIONS, WERROR)[0])
            for name in ("panda", "ur5")}


def declared(header_text, name):
    """The function names a generated header declares (its documented API)."""
    return set(re.findall(rf"^(?:const\s+)?\w+\s*\**\s*({name}_\w+)\(", header_text, re.M))


def defined_globals(path, dynamic):
    """Global (external) symbols an object, archive or shared library defines."""
    args = ["nm", "-D", "--defined-only", str(path)] if dynamic else ["nm", "-g", "--defined-only", str(path)]
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines()
            if len(line.split()) == 3 and line.split()[1] in "TDBRVWtdbr" and line.split()[1].isupper()}


@needs_cc
@needs_nm
def test_the_libraries_export_only_the_documented_api(exports):
    """Before: about 100 CasADi internals (NAME_cs_fk_sparsity_in, NAME_cs_sq, ...) were global."""
    for name, (robot, out) in exports.items():
        api = declared((out / f"{name}.h").read_text(), name)
        assert {f"{name}_fk", f"{name}_qdd_batch", f"{name}_ik", f"{name}_ik_step"} <= api
        for lib, dynamic in ((out / f"lib{name}.so", True), (out / f"lib{name}.a", False)):
            assert defined_globals(lib, dynamic) == api, lib.name


C_TWO_ROBOTS = r"""
#include <stdio.h>
#include "panda.h"
#include "ur5.h"
int main(void) {
  double qp[7] = {0.1, -0.2, 0.3, -1.4, 0.5, 1.6, -0.7}, qu[6] = {0.3, -1.1, 1.2, 0.4, -0.5, 0.6};
  double Tp[16], Tu[16], q[7], err[2];
  int i, rc = panda_fk(qp, Tp) | ur5_fk(qu, Tu);
  for (i = 0; i < 16; ++i) printf("%.17g ", Tp[i]);
  printf("\n");
  for (i = 0; i < 16; ++i) printf("%.17g ", Tu[i]);
  printf("\n");
  rc |= ur5_ik(Tu, 0, 0, 0, 1e-10, 100, 1000, 0.0, 1, q, err, 0, 0);
  printf("%d %.3g %.3g\n", rc, err[0], err[1]);
  return rc;
}
"""


@needs_cc
def test_two_robots_libraries_link_into_one_program(exports, tmp_path):
    """panda and ur5, shared and static (every object of both archives forced in), in one program:
    no duplicate symbol, and each gives its own numbers."""
    (pr, pout), (ur, uout) = exports["panda"], exports["ur5"]
    (tmp_path / "two.c").write_text(C_TWO_ROBOTS)
    inc = [f"-I{pout}", f"-I{uout}"]
    _run([_cc(), "-Wall", "-Wextra", "-Werror", *inc, "two.c", f"-L{pout}", f"-L{uout}", "-lpanda", "-lur5",
          f"-Wl,-rpath,{pout}:{uout}", "-lm", "-o", "two_shared"], tmp_path)
    _run([_cc(), "-Wall", "-Wextra", "-Werror", *inc, "two.c", "-Wl,--whole-archive", str(pout / "libpanda.a"),
          str(uout / "libur5.a"), "-Wl,--no-whole-archive", "-lm", "-o", "two_static"], tmp_path)
    qp = [0.1, -0.2, 0.3, -1.4, 0.5, 1.6, -0.7]
    qu = [0.3, -1.1, 1.2, 0.4, -0.5, 0.6]
    for program in ("./two_shared", "./two_static"):
        lines = _run([program], tmp_path).splitlines()
        np.testing.assert_allclose(np.array(lines[0].split(), float).reshape(4, 4), pr.function("fk")(qp), atol=1e-12)
        np.testing.assert_allclose(np.array(lines[1].split(), float).reshape(4, 4), ur.function("fk")(qu), atol=1e-12)
        rc, pe, re_ = lines[2].split()
        assert rc == "0" and float(pe) < 1e-10 and float(re_) < 1e-10


C_CODES = r"""
#include <math.h>
#include <stdio.h>
#include "pointmass2r.h"
int main(void) {
  double q_ok[2] = {0.3, 0.5}, q_sing[2] = {0.3, 0.0}, qd[2] = {0.1, -0.2}, tau[2] = {1.0, 2.0}, out[8];
  double Q[8] = {0.3, 0.5,  0.1, 0.2,  0.3, 0.0,  0.2, 0.0}, QD[8] = {0}, TAU[8] = {1, 2, 1, 2, 1, 2, 1, 2};
  double T[16 * 3], QF[6] = {0.1, 0.2, 0.3, NAN, 0.5, 0.6};
  int rc;
  long rcb;
  rc = pointmass2r_qdd(q_ok, qd, tau, out);
  printf("ok %d %d\n", rc, isfinite(out[0]) && isfinite(out[1]));
  rc = pointmass2r_qdd(q_sing, qd, tau, out);
  printf("singular %d %d\n", rc, isfinite(out[0]) && isfinite(out[1]));
  rcb = pointmass2r_qdd_batch(4, Q, QD, TAU, out, 2);
  printf("batch %ld\n", rcb);
  printf("batch_written %d\n", isfinite(out[6]) || isfinite(out[7]) ? 0 : 1);
  printf("batch_ok %ld\n", pointmass2r_qdd_batch(2, Q, QD, TAU, out, 1));
  printf("fk_nan_input %ld\n", pointmass2r_fk_batch(3, QF, T, 0));
  printf("null %d %ld %ld %ld\n", pointmass2r_fk(0, T), pointmass2r_fk_batch(1, QF, 0, 1),
         pointmass2r_fk_batch(-1, QF, T, 1), pointmass2r_fk_batch(1, QF, T, -1));
  printf("empty %ld\n", pointmass2r_fk_batch(0, 0, 0, 1));
  printf("macros %d %d %d\n", POINTMASS2R_OK, POINTMASS2R_NOT_FINITE, POINTMASS2R_BAD_ARGUMENT);
  return 0;
}
"""


@pytest.fixture(scope="module")
def point_mass(tmp_path_factory):
    if not HAVE_CC:
        pytest.skip("no C compiler / make")
    root = tmp_path_factory.mktemp("pointmass")
    (root / "pointmass2r.yaml").write_text(POINT_MASS)
    robot = symkin.load(str(root / "pointmass2r.yaml"))
    out = root / "out"
    ex.export(robot, out, targets=["c", "python"], functions=["fk", "M", "qdd"], cflags=WERROR, warn=lambda m: None)
    return robot, out


@needs_cc
def test_a_non_finite_output_is_a_return_code_and_a_batch_names_its_first_state(point_mass, tmp_path):
    """Before: qdd with a singular M returned inf with 0 ("success"), and batches returned 0."""
    robot, out = point_mass
    M = np.array(robot.function("M")([0.3, 0.0]))
    assert abs(np.linalg.det(M)) == 0.0          # the independent check that the state is singular
    (tmp_path / "codes.c").write_text(C_CODES)
    _run([_cc(), "-Wall", "-Wextra", "-Werror", f"-I{out}", "codes.c", str(out / "libpointmass2r.a"), "-lm",
          "-o", "codes"], tmp_path)
    got = dict(line.split(" ", 1) for line in _run(["./codes"], tmp_path).splitlines())
    assert got["ok"] == "0 1"
    assert got["singular"] == "1 0"              # POINTMASS2R_NOT_FINITE, and the output is not finite
    assert got["batch"] == "3"                   # states 2 and 3 are singular: the first is state 2 -> 2 + 1
    assert got["batch_written"] == "1"           # every state is still evaluated and written
    assert got["batch_ok"] == "0"
    assert got["fk_nan_input"] == "2"            # state 1 holds a NaN
    assert got["null"] == "-1 -1 -1 -1"          # NULL pointer, n_states < 0, threads < 0
    assert got["empty"] == "0"
    assert got["macros"] == "0 1 -1"


@needs_cc
def test_the_python_module_raises_for_a_non_finite_result(point_mass, monkeypatch):
    import importlib.util
    _, out = point_mass
    for backend in ("extension", "ctypes"):
        monkeypatch.setenv("SYMKIN_BACKEND", backend)
        spec = importlib.util.spec_from_file_location(f"pointmass2r_{backend}", out / "pointmass2r.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        assert mod.BACKEND == backend
        assert np.all(np.isfinite(mod.qdd([0.3, 0.5], [0.1, 0.2], [1.0, 2.0])))
        with pytest.raises(FloatingPointError, match=r"qdd\(\): the result is not finite"):
            mod.qdd([0.3, 0.0], [0.1, 0.2], [1.0, 2.0])
        Q = np.array([[0.3, 0.5], [0.1, 0.2], [0.3, 0.0], [0.2, 0.0]])
        with pytest.raises(FloatingPointError, match=r"qdd\(\): the result for state 2 \(the first such\)"):
            mod.qdd(Q, np.zeros((4, 2)), np.ones((4, 2)))


C_THREADS = r"""
#define _POSIX_C_SOURCE 200112L
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "ur5.h"
static double T[16] = {1, 0, 0, 5.0,  0, 1, 0, 0,  0, 0, 1, 0.3,  0, 0, 0, 1};   /* 5 m away: unreachable */
static double budget;
static pthread_barrier_t go;
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static double cpu(void) { struct timespec t; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static void *solve(void *arg) {
  int k = *(int *)arg, it, att, rc;
  double q[6], err[2], t0, t1, c0;
  pthread_barrier_wait(&go);
  c0 = cpu();
  t0 = now();
  rc = ur5_ik(T, 0, 0, 0, 1e-6, 100, 1 << 30, budget, (unsigned long long)k, q, err, &it, &att);
  t1 = now();
  printf("call %d %d %.6f %d %.6f %.6f %.6f\n", k, rc, t1 - t0, att, t0, t1, cpu() - c0);
  return 0;
}
int main(int argc, char **argv) {
  pthread_t th[2];
  int ids[2] = {0, 1}, i;
  struct timespec pause = {0, 20000000};
  sscanf(argv[1], "%lf", &budget);
  pthread_barrier_init(&go, 0, 3);
  printf("ready\n");
  fflush(stdout);
  for (i = 0; i < 2; ++i) pthread_create(&th[i], 0, solve, &ids[i]);
  pthread_barrier_wait(&go);
  if (argc > 2 && !strcmp(argv[2], "stop")) {      /* the whole process stops itself mid-call */
    nanosleep(&pause, 0);
    printf("stop %.6f\n", now());
    fflush(stdout);
    raise(SIGSTOP);
    printf("cont %.6f\n", now());
  }
  for (i = 0; i < 2; ++i) pthread_join(th[i], 0);
  return 0;
}
"""


def _thread_calls(folder, budget, stopped_for=None):
    """Run the two-thread program; with ``stopped_for``, the program stops itself (SIGSTOP) while both
    calls run, and this process lets it go on (SIGCONT) once it has seen it stopped and then waited
    ``stopped_for`` seconds (at least). ``(calls, stop, cont)``: ``calls`` as ``[(rc, wall, attempts,
    start, end, cpu seconds of the calling thread)]``, ``stop``/``cont`` the program's clock then."""
    import signal
    import time
    args = ["./threads", repr(budget)] + (["stop"] if stopped_for else [])
    proc = subprocess.Popen(args, cwd=folder, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        if stopped_for:
            stat = f"/proc/{proc.pid}/stat"
            while open(stat).read().rsplit(")", 1)[1].split()[0] != "T":
                time.sleep(0.01)
            time.sleep(stopped_for)
            proc.send_signal(signal.SIGCONT)
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0
    calls, marks = [], {}
    for line in out.splitlines():
        kind, *rest = line.split()
        if kind == "call":
            _, rc, wall, att, t0, t1, c = rest
            calls.append((int(rc), float(wall), int(att), float(t0), float(t1), float(c)))
        else:
            marks[kind] = float(rest[0])
    return calls, marks.get("stop"), marks.get("cont")


@needs_cc
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the program's state from /proc")
def test_the_ik_time_budget_is_wall_time_per_call_with_two_threads(exports, tmp_path):
    """Before: clock() counted the processor time of the whole process, so with two threads busy each
    call stopped after about half its budget of wall time, and a call whose process was not running
    (descheduled; here stopped with SIGSTOP) went on for its whole budget after it ran again.
    Checked without wall-clock thresholds: a call lasts at least its budget (a monotonic clock), and
    after a stop longer than the budget it ends within one attempt, so the processor time of its thread
    is no more than what it had before the stop (plus one attempt's microseconds)."""
    _, out = exports["ur5"]
    (tmp_path / "threads.c").write_text(C_THREADS)
    _run([_cc(), "-O2", "-Wall", "-Wextra", "-Werror", "-pthread", f"-I{out}", "threads.c", str(out / "libur5.a"),
          "-lm", "-o", "threads"], tmp_path)
    calls, _, _ = _thread_calls(tmp_path, 0.1)
    assert len(calls) == 2
    for rc, wall, attempts, *_ in calls:
        assert rc == 1 and attempts > 1           # unreachable: restarts until the budget, then not solved
        assert wall >= 0.1                        # the whole budget in wall time, not half of it
    # stopped while both calls run, for at least 1 s: the 0.6 s budget has passed when it runs again,
    # so each call ends then; clock() would still owe its share of 0.6 s of processor time
    checked = 0
    for _ in range(5):                            # a call that ended before the stop tells nothing: again
        calls, stop, cont = _thread_calls(tmp_path, 0.6, stopped_for=1.0)
        assert cont - stop >= 1.0
        for rc, wall, attempts, t0, t1, cpu in calls:
            assert rc == 1
            if t0 < stop < t1:
                assert wall >= 1.0                # it was stopped for at least 1 s in the middle
                assert cpu <= (stop - t0) + 0.1, (cpu, stop - t0)
                checked += 1
        if checked:
            break
    assert checked


@needs_cc
def test_ik_step_takes_the_target_row_major_like_every_other_function(exports, tmp_path):
    """Before: NAME_ik_step took T column-major (CasADi's layout), unlike NAME_fk and NAME_ik."""
    robot, out = exports["ur5"]
    q = np.array([0.3, -1.1, 1.2, 0.4, -0.5, 0.6])
    T = np.array(robot.function("fk")(q + 0.05))
    (tmp_path / "step.c").write_text(textwrap.dedent(f"""
        #include <stdio.h>
        #include "ur5.h"
        int main(void) {{
          double q[6] = {{{", ".join(map(repr, q.tolist()))}}}, T[16] = {{{", ".join(map(repr, T.ravel().tolist()))}}};
          double qn[6], err[2];
          int i, rc = ur5_ik_step(q, T, 0, 0, qn, err);
          printf("%d %.17g %.17g", rc, err[0], err[1]);
          for (i = 0; i < 6; ++i) printf(" %.17g", qn[i]);
          printf("\\n");
          return 0;
        }}"""))
    _run([_cc(), "-Wall", "-Wextra", "-Werror", f"-I{out}", "step.c", str(out / "libur5.a"), "-lm", "-o", "step"],
         tmp_path)
    rc, pe, re_, *qn = _run(["./step"], tmp_path).split()
    assert rc == "0"
    Tq = np.array(robot.function("fk")(q))
    assert float(pe) == pytest.approx(np.linalg.norm(T[:3, 3] - Tq[:3, 3]), rel=1e-9)
    Rd = Tq[:3, :3].T @ T[:3, :3]
    assert float(re_) == pytest.approx(np.arccos(np.clip((np.trace(Rd) - 1) / 2, -1, 1)), rel=1e-6)
    qn = np.array(qn, float)        # one step from 0.05 rad away brings the pose much closer
    Tn = np.array(robot.function("fk")(qn))
    assert np.linalg.norm(T[:3, 3] - Tn[:3, 3]) < 0.1 * float(pe)


def test_no_generated_file_cites_a_document_that_is_not_shipped():
    """Before: NAME.h pointed at "symkin CONTRACT §1", which an export does not contain."""
    files = ex.render_files(symkin.load("planar2r"), functions=["fk", "jacobian", "M", "qdd", "ik", "ik_all"])
    for fname, text in files.items():
        assert "CONTRACT" not in text and "§" not in text, fname
        for doc in re.findall(r"\b[\w./-]+\.md\b(?!\.j2)", text):
            assert doc in files, f"{fname} cites {doc}, which the export does not contain"
    header = files["planar2r.h"]
    for stated in ("SI units", "ROW-MAJOR", "T_a_b maps frame-b coordinates to frame a", "[v; w]",
                   "PLANAR2R_NOT_FINITE"):
        assert stated in header


CMAKE_CONSUMER = """\
cmake_minimum_required(VERSION 3.13)
project(consumer C)
find_package(ur5 REQUIRED)
add_executable(app app.c)
target_link_libraries(app PRIVATE symkin::ur5)
add_executable(app_static app.c)
target_link_libraries(app_static PRIVATE symkin::ur5_static)
"""

CMAKE_APP = r"""
#include <stdio.h>
#include "ur5.h"
int main(void) {
  double q[6] = {0.3, -1.1, 1.2, 0.4, -0.5, 0.6}, T[16];
  int rc = ur5_fk(q, T);
  printf("%d %d %.17g %.17g %.17g\n", rc, ur5_n(), T[3], T[7], T[11]);
  return rc;
}
"""


@needs_cc
@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake")
def test_cmake_builds_installs_and_a_consumer_finds_the_package(exports, tmp_path):
    robot, out = exports["ur5"]
    src = tmp_path / "src"
    shutil.copytree(out, src, ignore=shutil.ignore_patterns("*.so", "*.a", "*.o"))
    prefix = tmp_path / "prefix"
    _run(["cmake", "-S", str(src), "-B", str(tmp_path / "build"), "-DCMAKE_BUILD_TYPE=Release",
          "-DCMAKE_C_FLAGS=-Wall -Wextra -Werror"], tmp_path)
    _run(["cmake", "--build", str(tmp_path / "build")], tmp_path)
    _run(["cmake", "--install", str(tmp_path / "build"), "--prefix", str(prefix)], tmp_path)
    installed = {p.relative_to(prefix).as_posix() for p in prefix.rglob("*") if p.is_file()}
    libdir = next(p.split("/")[0] for p in installed if p.endswith("libur5.a"))
    for want in ("include/ur5.h", f"{libdir}/libur5.a", f"{libdir}/cmake/ur5/ur5Config.cmake",
                 f"{libdir}/cmake/ur5/ur5Targets.cmake", f"{libdir}/cmake/ur5/ur5ConfigVersion.cmake"):
        assert want in installed, (want, sorted(installed))
    assert any(re.fullmatch(rf"{libdir}/libur5\.so(\.\d+)*", p) for p in installed)
    consumer = tmp_path / "consumer"
    consumer.mkdir()
    (consumer / "CMakeLists.txt").write_text(CMAKE_CONSUMER)
    (consumer / "app.c").write_text(CMAKE_APP)
    _run(["cmake", "-S", str(consumer), "-B", str(consumer / "build"), f"-DCMAKE_PREFIX_PATH={prefix}"], tmp_path)
    _run(["cmake", "--build", str(consumer / "build")], tmp_path)
    T = np.array(robot.function("fk")([0.3, -1.1, 1.2, 0.4, -0.5, 0.6]))
    for app in ("app", "app_static"):
        rc, n, *p = _run([str(consumer / "build" / app)], tmp_path).split()
        assert rc == "0" and n == "6"
        np.testing.assert_allclose(np.array(p, float), T[:3, 3], atol=1e-12)


@needs_cc
@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake")
def test_cmake_accepts_a_robot_named_like_a_reserved_cmake_target(tmp_path):
    """A robot called `install` (CMake reserves the target names all, install, test, ...; `test` is also a
    Python module, which export names refuse): the targets are symkin_install[_static] inside,
    symkin::install[_static] outside; used with add_subdirectory."""
    out = tmp_path / "install"
    ex.export(symkin.load("planar2r"), out, targets=["c"], functions=["fk"], name="install", build=False,
              warn=lambda m: None)
    app = tmp_path / "app"
    app.mkdir()
    (app / "CMakeLists.txt").write_text(f"cmake_minimum_required(VERSION 3.13)\nproject(app C)\n"
                                        f"add_subdirectory({out.as_posix()} robot)\nadd_executable(app app.c)\n"
                                        f"target_link_libraries(app PRIVATE symkin::install_static)\n")
    (app / "app.c").write_text('#include <stdio.h>\n#include "install.h"\nint main(void) { double q[2] = {0.3, 0.4}, '
                               'T[16]; int rc = install_fk(q, T); printf("%d %.17g\\n", rc, T[3]); return rc; }\n')
    _run(["cmake", "-S", str(app), "-B", str(app / "build")], tmp_path)
    _run(["cmake", "--build", str(app / "build")], tmp_path)
    rc, x = _run([str(app / "build" / "app")], tmp_path).split()
    assert rc == "0"
    assert float(x) == pytest.approx(np.array(symkin.load("planar2r").function("fk")([0.3, 0.4]))[0, 3], abs=1e-12)
