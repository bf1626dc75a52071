"""The identification methods of :class:`symkin.robot.Robot` (a mixin, so robot.py stays small)."""
from __future__ import annotations


class IdentificationMethods:
    """``standard_parameters``, ``regressor``, ``base_parameters`` (see :mod:`symkin.identification`)."""

    def standard_parameters(self, numeric=False):
        """``(names, values)``: the standard dynamic parameters in the regressor's column order -- per
        moving body ``m, mx, my, mz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz`` at the link frame origin in link
        axes (first moments ``m c``, inertia about the origin: Khalil's convention), then per joint
        ``Ia`` (``r^2 Jm``), ``fv``, ``fc``, ``off``; names ``m_1, ..., off_n``; values are SymPy
        numbers or expressions over the spec's parameters (``numeric=True`` substitutes their values).
        See :mod:`symkin.identification.parameters`."""
        from .parameters import standard_parameters
        return standard_parameters(self, numeric)

    def regressor(self, numeric=False):
        """``Y(q, qd, qdd)`` (SymPy, ``n x P``) with ``Y pi = tau`` for the standard parameters ``pi``;
        the fast CasADi form is ``robot.function("regressor")``."""
        from .regressor import symbolic
        return symbolic(self, numeric)

    def base_parameters(self, numeric=False, friction=True, rotor=True):
        """The base parameters (:class:`~symkin.identification.base_parameters.BaseParameters`): their
        names, their expressions in the standard parameters (exact coefficients), the parameters
        without effect and ``Y_b`` (``.regressor()``; CasADi: ``robot.function("base_regressor")``).
        ``friction=False`` / ``rotor=False`` leave the ``fv, fc, off`` / ``Ia`` columns out."""
        from .base_parameters import base_parameters
        return base_parameters(self, numeric, friction, rotor)
