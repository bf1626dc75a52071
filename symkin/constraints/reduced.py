"""The null-space map and the reduced model of a closed mechanism in SymPy (small mechanisms):
``S = (Delta S) / Delta`` by the adjugate of the dependent columns of ``Phi_q``, and
``Delta^2 M_r = (Delta S)^T M (Delta S)``; ``robot.null_space()``, ``robot.reduced_mass_matrix()`` and
the ``derive --loops`` section (:mod:`symkin.report.closed_loops`) read them (memoised on the robot)."""
from __future__ import annotations

import sympy as sp


def reduced_numerator(robot, numeric):
    """``Delta^2 M_r = (Delta S)^T M (Delta S)``, simplified entry by entry (memoised on the robot)."""
    def run():
        _, N = adjugate_null_space(robot, numeric)
        return simplified(N.T * robot.mass_matrix(numeric=numeric) * N)
    return robot.memo.get(("printing", "loops_reduced_numerator", bool(numeric)), run)


def simplified(m):
    """Each entry simplified when it is small enough (SymPy's simplify is exponential in size)."""
    return m.applyfunc(lambda x: sp.simplify(x) if sp.count_ops(x) <= 400 else x)


def adjugate_null_space(robot, numeric=False):
    """``(det Phi_d, Delta S)``: ``S = (Delta S) / Delta``, by the adjugate of the dependent columns
    (memoised on the robot)."""
    return robot.memo.get(("printing", "loops_null_space", bool(numeric)), lambda: _compute(robot, numeric))


def _compute(robot, numeric):
    from .coordinates import independent_coordinates
    ind, dep = independent_coordinates(robot)
    Phi = robot.constraint_jacobian(numeric=numeric)
    Pd, Pi = Phi[:, dep], Phi[:, ind]
    det = sp.simplify(Pd.det()) if len(dep) <= 3 else Pd.det()
    X = simplified(-Pd.adjugate() * Pi)
    S = sp.zeros(robot.n, len(ind))
    for k, i in enumerate(ind):
        S[i, k] = det
    for k, i in enumerate(dep):
        S[i, :] = X[k, :]
    return det, S
