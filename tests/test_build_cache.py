"""The one build cache (:func:`symkin.toolchain.cached_build`): two builds of one key at the same time
compile once; the second waits for the first and copies its outputs."""
from __future__ import annotations

import subprocess
import sys
import threading

import pytest

from symkin import toolchain

#: a "compiler" that marks that it started, waits until told to go, then writes its output
COMMAND = [sys.executable, "-c",
           "import os, sys, time\n"
           "open(sys.argv[1], 'a').write('started\\n')\n"
           "while not os.path.exists(sys.argv[2]): time.sleep(0.005)\n"
           "open('out.bin', 'w').write(open('src.c').read())\n"]


def test_two_builds_of_one_key_at_once_compile_once(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMKIN_CACHE", str(tmp_path / "cache"))
    starts, go = tmp_path / "starts.txt", tmp_path / "go"
    command = COMMAND + [str(starts), str(go)]
    folders = []
    for k in range(2):
        folder = tmp_path / f"build{k}"
        folder.mkdir()
        (folder / "src.c").write_text("int x;\n")
        folders.append(folder)

    at_the_lock = threading.Event()
    real = toolchain._building

    def building(entry):              # says when the second build has reached the lock
        if threading.current_thread().name == "second":
            at_the_lock.set()
        return real(entry)

    monkeypatch.setattr(toolchain, "_building", building)
    results = {}

    def build(k):
        results[k] = toolchain.cached_build(folders[k], ["src.c"], "demo", command, "cc", ["out.bin"])

    first = threading.Thread(target=build, args=(0,), name="first")
    first.start()
    while not (starts.exists() and starts.read_text()):   # the first build is compiling
        first.join(0.005)
    second = threading.Thread(target=build, args=(1,), name="second")
    second.start()
    assert at_the_lock.wait(60)
    # without the lock the second build starts a compile of its own now (a second "started")
    go.write_text("")
    first.join(60)
    second.join(60)
    assert starts.read_text() == "started\n"          # one compile
    assert results[0][2] is False and results[1][2] is True
    assert (folders[1] / "out.bin").read_text() == "int x;\n"


def test_the_batch_flags_are_the_hosts_variant_and_gccs_cheaper_passes(monkeypatch):
    """``symkin export`` compiles the host's variant alone (every variant with ``--portable`` or an unknown
    host), and with GCC adds ``-fno-ipa-cp`` and the limit on value numbering's alias queries; GCC is told
    from the compiler's own macros, checked here against its ``--version`` line. The background probe asks
    the compiler once."""
    from symkin import toolchain
    for dict_name in ("_HOST_ISA", "_IS_GCC", "_COMPILER_ID", "_PROBES"):
        monkeypatch.setattr(toolchain, dict_name, {})
    toolchain._HOST_ISA.update(fake_gcc="avx2", fake_clang="avx512", fake_unknown=None)
    toolchain._IS_GCC.update(fake_gcc=True, fake_clang=False, fake_unknown=True)
    gcc = "-fno-ipa-cp --param sccvn-max-alias-queries-per-access=200"
    assert toolchain.batch_flags("fake_gcc", False) == "-DSYMKIN_BATCH_ONLY_AVX2 " + gcc
    assert toolchain.batch_flags("fake_gcc", True) == gcc
    assert toolchain.batch_flags("fake_clang", False) == "-DSYMKIN_BATCH_ONLY_AVX512"
    assert toolchain.batch_flags("fake_clang", True) == ""
    assert toolchain.batch_flags("fake_unknown", False) == gcc
    cc = toolchain.find_compiler()
    if cc is None:
        pytest.skip("no C compiler")
    calls = []
    run = subprocess.run
    monkeypatch.setattr(subprocess, "run", lambda cmd, *a, **k: calls.append(cmd[1]) or run(cmd, *a, **k))
    toolchain.start_probes(cc)
    variant, version = toolchain.host_batch_variant(cc), toolchain.compiler_id(cc)
    assert sorted(calls) == ["--version", "-march=native"]
    assert variant in ("avx512", "avx2", "base", None)
    assert toolchain._IS_GCC[cc] == ("clang" not in version.lower() and ("gcc" in version.lower()
                                                                         or version.lower().startswith("cc ")))


#: a "compiler" whose output is the CFLAGS of its environment (what ``make`` would have compiled with)
ECHO_CFLAGS = [sys.executable, "-c", "import os; open('out.bin', 'w').write(os.environ.get('CFLAGS', '<unset>'))"]


def test_a_build_under_other_environment_flags_is_another_build(tmp_path, monkeypatch):
    """``make`` reads CFLAGS (LDFLAGS, THREADS, ...) from the environment when its command line does not set
    them, so the same sources and command under another CFLAGS are another build: compiled again, and
    neither build is served for the other."""
    monkeypatch.setenv("SYMKIN_CACHE", str(tmp_path / "cache"))
    for var in toolchain.BUILD_ENVIRONMENT:       # none of the machine's: its LDFLAGS=-L/opt/lib would make build 5 a hit
        monkeypatch.delenv(var, raising=False)

    def build(k):
        folder = tmp_path / f"build{k}"
        folder.mkdir()
        (folder / "src.c").write_text("int x;\n")
        _, _, reused = toolchain.cached_build(folder, ["src.c"], "demo", ECHO_CFLAGS, "cc", ["out.bin"])
        return (folder / "out.bin").read_text(), reused

    assert build(0) == ("<unset>", False)
    monkeypatch.setenv("CFLAGS", "-O0 -g")
    assert build(1) == ("-O0 -g", False)
    assert build(2) == ("-O0 -g", True)
    monkeypatch.setenv("CFLAGS", "-O1")
    assert build(3) == ("-O1", False)
    monkeypatch.delenv("CFLAGS")
    assert build(4) == ("<unset>", True)
    monkeypatch.setenv("LDFLAGS", "-L/opt/lib")                # any variable of the Makefile's
    assert build(5) == ("<unset>", False)


def test_symkin_export_builds_with_the_environments_cflags_and_without_them_again(tmp_path, monkeypatch):
    """``CFLAGS=... symkin export`` compiles with those flags (-DSYMKIN_BATCH_SCALAR: one lane), and the next
    export without them compiles the default build again instead of copying the one-lane libraries."""
    import ctypes
    import shutil

    from symkin.cli import main
    if toolchain.find_compiler() is None or shutil.which("make") is None:
        pytest.skip("no C compiler / make")
    monkeypatch.setenv("SYMKIN_CACHE", str(tmp_path / "cache"))
    for var in toolchain.BUILD_ENVIRONMENT:
        monkeypatch.delenv(var, raising=False)

    def lanes(name):
        assert main(["export", "planar2r", "--out", str(tmp_path / name), "--functions", "g", "--target", "c"]) == 0
        return ctypes.CDLL(str(tmp_path / name / "libplanar2r.so")).planar2r_batch_lanes()

    monkeypatch.setenv("CFLAGS", "-O1 -DSYMKIN_BATCH_SCALAR")
    assert lanes("scalar") == 1
    monkeypatch.delenv("CFLAGS")
    default = lanes("default")
    if toolchain.host_batch_variant(toolchain.find_compiler()) in ("avx512", "avx2"):
        assert default > 1
    assert len(list((tmp_path / "cache").glob("export_planar2r_*"))) == 2


def test_the_job_server_of_an_enclosing_make_is_not_part_of_the_key(monkeypatch):
    """An export run from a make recipe sees MAKEFLAGS with the job server's pipe, another on every run: that
    handle is left out of the key (the build is the same), the rest of MAKEFLAGS is not."""
    def key():
        return toolchain.build_key({"src.c": "int x;\n"}, ["make", "all"], "cc")

    monkeypatch.setitem(toolchain._COMPILER_ID, "cc", "cc (test) 1.0")
    monkeypatch.setenv("MAKEFLAGS", "-j2 --jobserver-auth=fifo:/tmp/GMfifo101")
    first = key()
    monkeypatch.setenv("MAKEFLAGS", "-j2 --jobserver-auth=3,4")
    assert key() == first
    monkeypatch.setenv("MAKEFLAGS", "-j2 -k --jobserver-auth=3,4")
    assert key() != first
