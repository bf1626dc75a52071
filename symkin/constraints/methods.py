"""The constraint methods of :class:`symkin.robot.Robot` (symbolic, SymPy): ``phi``, ``Phi_q``, ``gamma``,
the constrained dynamics of small mechanisms, and the independent coordinates."""
from __future__ import annotations

import sympy as sp

from ..engines import SYMPY


class ConstraintMethods:
    """Mixed into :class:`symkin.robot.Robot`."""

    def _constraint_terms(self, numeric=False):
        key = ("kinematics", "constraint_terms", bool(numeric))

        def compute():
            from .kinematics import constraint_terms, prepare
            if not self.constraints:
                raise ValueError(f"{self.name} has no constraints (closed loops or contacts)")
            chain = self.chain(numeric)
            prepared = prepare(self, SYMPY, numeric=numeric)
            return constraint_terms(self, chain, list(self.q), list(self.qd), prepared)
        return self.memo.get(key, compute)

    def constraint_residual(self, numeric=False) -> sp.Matrix:
        """``phi(q)`` (m x 1, SymPy): zero when every loop is closed and every contact held."""
        return self._constraint_terms(numeric)[0]

    def constraint_jacobian(self, numeric=False) -> sp.Matrix:
        """``Phi_q(q)`` (m x n, SymPy): ``Phi_q qd = 0`` along the constrained motion."""
        return self._constraint_terms(numeric)[1]

    def constraint_bias(self, numeric=False) -> sp.Matrix:
        """``gamma(q, qd)`` (m x 1, SymPy): ``Phi_q qdd = gamma``."""
        return self._constraint_terms(numeric)[2]

    @property
    def constraint_rows(self) -> list[str]:
        """The names of the constraint rows (``loop.x``, ``loop.y``, ...): the rows of phi, Phi_q, lambda."""
        from .model import row_names
        return row_names(self.constraints)

    def independent_coordinates(self) -> list[str]:
        """The independent coordinates (the actuated joints, or a rank-revealing choice)."""
        from .coordinates import independent_coordinates
        ind, _ = independent_coordinates(self)
        return [self.joint_names[k] for k in ind]

    def null_space(self, numeric=False) -> sp.Matrix:
        """``S(q)`` (n x n_i, SymPy): ``qd = S qd_i``, from the adjugate of ``Phi_d`` (small mechanisms)."""
        from .reduced import adjugate_null_space
        det, N = adjugate_null_space(self, numeric)
        return N / det

    def reduced_mass_matrix(self, numeric=False) -> sp.Matrix:
        """``M_r = S^T M S`` (SymPy) in the independent coordinates (small mechanisms: its size grows fast)."""
        from .reduced import adjugate_null_space, reduced_numerator
        det, _ = adjugate_null_space(self, numeric)
        return reduced_numerator(self, numeric) / det ** 2

    def open_tree(self):
        """A copy without the constraints: the tree the loops were cut into (every joint a coordinate)."""
        import copy
        new = copy.copy(self)
        new.constraints, new.actuated = [], []
        new.source = self.source + "\n# constraints removed (the open tree)"
        return new

    def assemble(self, q_independent, seed=None, **options):
        """:func:`symkin.assemble` of this robot."""
        from .assemble import assemble
        return assemble(self, q_independent, seed=seed, **options)
