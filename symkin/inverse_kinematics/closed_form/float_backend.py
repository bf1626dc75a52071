"""The numeric backend of the closed-form IK: the subproblems solved with Python floats."""
from __future__ import annotations

import math

from .backend import PolarAngles


class FloatBackend(PolarAngles):
    """Python floats: the solver's own backend.

    ``notes`` holds the remarks of the branch being explored (singular continua, meeting
    branches); :meth:`solution` stores the joint values with a copy of them.
    """

    def __init__(self):
        self.notes = []
        self.solutions = []
        self._cs = {}

    sqrt = staticmethod(math.sqrt)
    atan2 = staticmethod(math.atan2)
    _cos = staticmethod(math.cos)
    _sin = staticmethod(math.sin)

    def _remember(self, t, c, s):
        self._cs[t] = (c, s)

    def _recall(self, t):
        return self._cs.get(t)

    @staticmethod
    def fmax(a, b):
        return a if a > b else b

    @staticmethod
    def lt(a, b):
        return a < b

    @staticmethod
    def both(a, b):
        return a and b

    @staticmethod
    def either(a, b):
        return a or b

    @staticmethod
    def negate(a):
        return not a

    @staticmethod
    def select(cond, a, b):
        return a if cond else b

    @staticmethod
    def require(cond):
        return bool(cond)

    @staticmethod
    def when(cond, compute, fallback):
        return compute() if cond else fallback

    def note(self, cond, text):
        if cond:
            self.notes.append(text)

    def signs(self, label):
        mark = len(self.notes)
        for s in (1.0, -1.0):
            yield s
            del self.notes[mark:]

    @staticmethod
    def angle(joint, value):
        return value

    @staticmethod
    def define(name, value, meaning=""):
        return value

    def solution(self, pairs):
        """``pairs``: ``(axis, value)`` for every solved joint."""
        self.solutions.append(([(a.index, v) for a, v in pairs], list(self.notes)))
