"""What a backend of the closed-form IK must provide: the contract, written once.

The subproblems (:mod:`.subproblems`) and the solution steps (:mod:`.steps`) take a backend ``B``
first and use only ``+ - * /`` on its scalars and the methods below, so the same code solves with
floats (:class:`~.float_backend.FloatBackend`), writes the SymPy derivation
(:class:`~.sympy_backend.SympyBackend`) and writes C (:class:`~.c_backend.CBackend`). A fourth
backend subclasses :class:`Backend` (or :class:`PolarAngles`, which makes ``cos``/``sin`` of an
angle from the ``atan2`` that made it) and implements every abstract method;
``tests/test_ik_closed_form.py`` checks that the steps call nothing else.

A *condition* is what ``lt``, ``both``, ``either`` and ``negate`` return: a bool where the backend
knows it now (floats, constants), a run-time value otherwise (C).
"""
from __future__ import annotations

import abc


class Backend(abc.ABC):
    """The scalar arithmetic, conditions, branches and bookkeeping of one closed-form solve."""

    #: derive one branch of an orthogonal wrist from the other (:func:`.steps.orientation3`);
    #: the numeric backends do, the textbook writes both out
    wrist_flip = True

    # -- scalar functions ---------------------------------------------------------
    @abc.abstractmethod
    def sqrt(self, x):
        """``sqrt(x)``; ``x`` is never negative where a branch was kept (see :meth:`require`)."""

    @abc.abstractmethod
    def atan2(self, y, x):
        """``atan2(y, x)``."""

    @abc.abstractmethod
    def cos(self, t):
        """``cos(t)`` of an angle (an angle made by :meth:`polar` or :meth:`trig_angle` may reuse its cosine)."""

    @abc.abstractmethod
    def sin(self, t):
        """``sin(t)`` of an angle."""

    @abc.abstractmethod
    def polar(self, y, x):
        """The angle ``atan2(y, x)``."""

    @abc.abstractmethod
    def trig_angle(self, A, Bc, C, base, half, s, sr, degenerate):
        """A root of ``A cos + Bc sin = C``: ``base + s half`` (``base = atan2(Bc, A)``,
        ``half = atan2(root, C)``, ``sr = s root``); 0 when ``degenerate``."""

    @abc.abstractmethod
    def fmax(self, a, b):
        """``max(a, b)``."""

    # -- conditions -----------------------------------------------------------------
    @abc.abstractmethod
    def lt(self, a, b):
        """The condition ``a < b``."""

    @abc.abstractmethod
    def both(self, a, b):
        """``a and b`` of two conditions."""

    @abc.abstractmethod
    def either(self, a, b):
        """``a or b`` of two conditions."""

    @abc.abstractmethod
    def negate(self, a):
        """``not a`` of a condition."""

    @abc.abstractmethod
    def select(self, cond, a, b):
        """``a`` where ``cond`` holds, else ``b``."""

    # -- branches and results -------------------------------------------------------
    @abc.abstractmethod
    def require(self, cond):
        """Keep the current branch only where ``cond`` holds: False when the backend knows now that it
        fails (the caller drops the branch: ``if not B.require(c): continue``)."""

    @abc.abstractmethod
    def when(self, cond, compute, fallback):
        """``compute()`` (a tuple of scalars) where ``cond`` holds, else ``fallback`` (a tuple of the
        same length): work only some targets need (the C writes it inside an ``if``)."""

    @abc.abstractmethod
    def remember(self, t, c, s):
        """``cos t = c`` and ``sin t = s`` are known (an angle selected between two whose cosines are
        known): later :meth:`cos`/:meth:`sin` of ``t`` may reuse them; a backend may ignore it."""

    @abc.abstractmethod
    def note(self, cond, text):
        """A remark on the current branch where ``cond`` holds (a singular continuum, meeting branches)."""

    @abc.abstractmethod
    def signs(self, label):
        """The two branches of a square root: iterate ``for s in B.signs(label)`` (``s`` = +1, -1)."""

    @abc.abstractmethod
    def angle(self, joint, value):
        """Joint ``joint`` (an :class:`~.geometry.Axis`) solved as ``value``; returns what later steps use."""

    @abc.abstractmethod
    def define(self, name, value, meaning=""):
        """A named intermediate (a scalar, a 3-tuple point or a 3x3 tuple rotation); returns what
        later steps use."""

    @abc.abstractmethod
    def solution(self, pairs):
        """One complete solution: ``pairs`` of ``(axis, value)`` for every solved joint."""


class PolarAngles(Backend):
    """Angles made from their cosine and sine (one ``atan2``, no ``cos``/``sin`` afterwards).

    ``wrist_flip``: solve one branch of an orthogonal wrist and derive the other
    (:func:`.steps.orientation3`); the numeric backends do, the textbook does not.

    ``polar(y, x)`` is ``atan2(y, x)`` and remembers ``cos = x / r``, ``sin = y / r``
    (``r = sqrt(x^2 + y^2)``) for :meth:`cos` and :meth:`sin` of that angle; subclasses give
    ``_remember``/``_recall`` (how an angle value is recognised) and the scalar functions ``_cos``,
    ``_sin`` for an angle not made here.
    """

    wrist_flip = True

    def polar(self, y, x):
        r = self.sqrt(x * x + y * y)
        t = self.atan2(y, x)
        self._remember(t, x / r, y / r)
        return t

    def trig_angle(self, A, Bc, C, base, half, s, sr, degenerate):
        """A root of ``A cos + Bc sin = C``: ``theta = base + s half`` (``base = atan2(Bc, A)``,
        ``half = atan2(root, C)``, ``sr = s root``), remembering ``cos, sin ~ (A C - Bc sr, Bc C + A sr)``;
        0 when ``degenerate``."""
        X = self.select(degenerate, 1, A * C - Bc * sr)
        Y = self.select(degenerate, 0, Bc * C + A * sr)
        r = self.sqrt(X * X + Y * Y)
        t = self.select(degenerate, 0, base + s * half)
        self._remember(t, X / r, Y / r)
        return t

    def remember(self, t, c, s):
        self._remember(t, c, s)

    def cos(self, t):
        cs = self._recall(t)
        return cs[0] if cs is not None else self._cos(t)

    def sin(self, t):
        cs = self._recall(t)
        return cs[1] if cs is not None else self._sin(t)

    @abc.abstractmethod
    def _remember(self, t, c, s):
        """Store ``cos t = c``, ``sin t = s`` for the angle value ``t``."""

    @abc.abstractmethod
    def _recall(self, t):
        """``(cos, sin)`` stored for ``t``, or None."""

    @abc.abstractmethod
    def _cos(self, t):
        """``cos(t)`` of an angle :meth:`_recall` does not know."""

    @abc.abstractmethod
    def _sin(self, t):
        """``sin(t)`` of an angle :meth:`_recall` does not know."""
