"""Size limits, each with its reason (docs/spec.md, "Limits"): inputs beyond them are refused early,
with a message that names the limit, instead of running for minutes or failing deep inside SymPy.

Measured on one core of a 2-core machine (generic spatial chains, every joint revolute):

* :data:`MAX_JOINTS` -- moving joints of a model. Real robots fit with room to spare
  (example-robot-data's tiago_dual has 101 moving joints with its two hands, talos 32, a humanoid with
  two five-finger hands about 80); the bound stops a hostile file, not a robot. The mass matrix has
  n² entries and CasADi's symbolic forward dynamics (an LU solve of ``M``) grows as n³: building
  ``qdd`` takes 0.9 s at 30 joints, 17 s at 100 and 176 s at 200 on a generic serial chain (``C``:
  8 s at 100 joints, 36 s at 200; the articulated-body ``qdd``, ``method="aba"``, grows as n: 2 s
  for tiago_dual); ``derive`` and ``check`` have their own, smaller bounds below.
* :data:`MAX_SPEC_BYTES` -- the text of a YAML spec (a 100-joint spec takes about 25 kB; PyYAML reads
  about 50 kB a second), :data:`MAX_ROWS` -- rows of a spec's ``joints`` list, fixed rows included, and
  :data:`MAX_LINKS` -- links of a URDF: what a loader reads before the model is built (linear cost).
* :data:`MAX_DERIVE_JOINTS` -- ``symkin derive``: the printed equations of a general spatial chain
  grow exponentially with the number of joints (``T_0^n`` of 12 joints takes 9 s, of 13 joints
  15 s, of 15 joints 26 s and of 20 more than 120 s; the whole derivation of 12 joints 41 s), and
  are no longer readable long before that.
* :data:`MAX_CHECK_JOINTS` -- ``symkin check`` builds every dynamics function and differentiates
  ``M`` and the energy exactly: 7 s at 40 joints, 47 s at 60 and 279 s at 100 (two states).
* :data:`MAX_LAGRANGE_CHECK_JOINTS` -- ``symkin check`` compares the Euler--Lagrange torques with
  the Newton--Euler ones up to this size; the Euler--Lagrange graph grows as n⁴ (8 s and three
  million nodes at 30 joints). Beyond it that one check is reported as skipped.
"""
from __future__ import annotations

from .errors import SpecError

MAX_JOINTS = 200
MAX_SPEC_BYTES = 100_000
MAX_ROWS = 400
MAX_LINKS = 5000
MAX_DERIVE_JOINTS = 12
MAX_CHECK_JOINTS = 40
MAX_LAGRANGE_CHECK_JOINTS = 12

# Sizes the commands' options ask for (docs/cli.md, "Bounds"): each is checked before anything is
# allocated, so that a short command line cannot exhaust the memory or run for hours.
#: ``excite --harmonics``: the constraint grid has 24 K points, its matrices 48 K^2 n entries
MAX_HARMONICS = 50
#: ``excite --samples``: points per period in the optimised criterion (each one a regressor in the NLP)
MAX_EXCITE_SAMPLES = 2000
#: ``excite --starts``: IPOPT runs, each up to its iteration limit
MAX_STARTS = 100
#: ``excite``: rows of the written trajectory, ``--period x --rate``
MAX_TRAJECTORY_ROWS = 200_000
#: ``excite``/``identify``: entries of the stacked regressor (rows x joints x parameters), 400 MB
MAX_REGRESSOR_ENTRIES = 50_000_000
#: ``excite --period`` and ``plan --duration``, seconds
MAX_PERIOD = 3600.0
#: ``plan --intervals``, ``--substeps`` and their product (the NLP grows linearly with it)
MAX_INTERVALS = 1000
MAX_SUBSTEPS = 20
MAX_PLAN_STEPS = 5000
#: ``plan --max-iterations``
MAX_ITERATIONS = 100_000
#: magnitudes of a pose (``plan --pose``, metres and radians) and of joint values given on the command line
MAX_POSITION = 1e3
MAX_ANGLE = 1e3
#: ``identify`` data: rows, bytes, the longest header line, magnitudes of every value, the smallest time step
MAX_DATA_ROWS = 1_000_000
MAX_DATA_BYTES = 256_000_000
MAX_HEADER_CHARS = 65_536
MAX_DATA_VALUE = 1e9
MIN_TIME_STEP = 1e-9
#: ``--seed``: NumPy's generators take 0 .. 2^63 - 1 here
MAX_SEED = 2 ** 63 - 1


def check_joint_count(n: int, where: str):
    """``SpecError`` when a model would have more than :data:`MAX_JOINTS` moving joints."""
    if n > MAX_JOINTS:
        raise SpecError(f"{where}: {n} moving joints; symkin models at most {MAX_JOINTS} "
                        f"(the dynamics grow as n² to n³; see 'Limits' in docs/spec.md)")


__all__ = ["MAX_JOINTS", "MAX_SPEC_BYTES", "MAX_ROWS", "MAX_LINKS", "MAX_DERIVE_JOINTS", "MAX_CHECK_JOINTS", "MAX_LAGRANGE_CHECK_JOINTS",
           "check_joint_count", "MAX_HARMONICS", "MAX_EXCITE_SAMPLES", "MAX_STARTS", "MAX_TRAJECTORY_ROWS",
           "MAX_REGRESSOR_ENTRIES", "MAX_PERIOD", "MAX_INTERVALS", "MAX_SUBSTEPS", "MAX_PLAN_STEPS", "MAX_ITERATIONS",
           "MAX_POSITION", "MAX_ANGLE", "MAX_DATA_ROWS", "MAX_DATA_BYTES", "MAX_HEADER_CHARS", "MAX_DATA_VALUE",
           "MIN_TIME_STEP", "MAX_SEED"]
