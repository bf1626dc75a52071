"""tests/fresh_python.py runs a script as ``python SCRIPT`` does: the same exit status, output, working
directory and ``sys.path`` (checked against a real ``python SCRIPT``), and symkin not imported."""
from __future__ import annotations

import os
import subprocess
import sys

import fresh_python

PROBE = """
import json, os, sys
print(json.dumps(dict(path=sys.path, cwd=os.getcwd(), argv=sys.argv, symkin="symkin" in sys.modules,
                      env=os.environ.get("FRESH_PYTHON_PROBE"))))
"""


def test_a_script_sees_what_python_script_sees(tmp_path):
    script = tmp_path / "probe.py"
    script.write_text(PROBE)
    env = dict(os.environ, FRESH_PYTHON_PROBE="yes", PYTHONPATH=os.pathsep.join([str(tmp_path / "extra"),
                                                                               os.environ.get("PYTHONPATH", "")]))
    rc, out = fresh_python.run(script, tmp_path, env=env)
    real = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert rc == 0 and real.returncode == 0
    assert out == real.stdout
    assert '"symkin": false' in out and '"env": "yes"' in out and str(tmp_path / "extra") in out


def test_exit_status_and_traceback_as_python_gives_them(tmp_path):
    cases = {"ok.py": ("print('fine')\n", 0), "exit.py": ("import sys\nsys.exit(3)\n", 3),
             "message.py": ("import sys\nsys.exit('bad input')\n", 1),
             "raises.py": ("print('before')\nraise ValueError('boom')\n", 1),
             "at_exit.py": ("import atexit, threading\natexit.register(print, 'atexit ran')\n"
                            "threading.Thread(target=lambda: print('thread ran')).start()\n", 0)}
    for name, (code, status) in cases.items():
        (tmp_path / name).write_text(code)
        rc, out = fresh_python.run(tmp_path / name, tmp_path)
        real = subprocess.run([sys.executable, name], cwd=tmp_path, capture_output=True, text=True)
        assert rc == real.returncode == status, name
        # stdout and stderr share one file here: both are in it (their interleaving is the buffers')
        assert real.stdout in out, (name, out, real.stdout)
        assert all(line in out.splitlines() for line in real.stderr.splitlines()[-1:]), (name, out, real.stderr)


def test_a_hash_seed_is_the_one_python_gets_from_pythonhashseed(tmp_path):
    """``hash_seed=N`` forks from a zygote started with ``PYTHONHASHSEED=N``: the script's str hashes and
    set order are those of ``PYTHONHASHSEED=N python SCRIPT``, not those of another seed (one zygote,
    the seed of test_derive_textbook's second derivations, which may share it)."""
    script = tmp_path / "hashes.py"
    script.write_text("import os, sys\nprint(sys.flags.hash_randomization, os.environ.get('PYTHONHASHSEED'),"
                      " hash('symkin'), list({'q1', 'q2', 'a1', 'd3', 'm2', 'tau'}))\n")

    def real(seed):
        out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                             env=dict(os.environ, PYTHONHASHSEED=str(seed)))
        assert out.returncode == 0, out.stderr
        return out.stdout
    rc, out = fresh_python.run(script, tmp_path, hash_seed=4242)
    assert rc == 0 and out == real(4242) and out.startswith("1 4242 "), out
    assert out.split()[2] != real(0).split()[2]                       # another seed: another hash
