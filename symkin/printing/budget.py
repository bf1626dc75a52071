"""A wall-clock budget (``SIGALRM``) for simplifications that may run too long."""
from __future__ import annotations

import signal
import threading
import time




class BudgetExceeded(BaseException):
    """Raised inside a :class:`Budget` whose time ran out (caught by that budget).

    A ``BaseException``, like ``KeyboardInterrupt``, so that library code's ``except Exception``
    does not swallow it.
    """

    def __init__(self, owner):
        super().__init__("time budget exceeded")
        self.owner = owner


class Budget:
    """``with Budget(2.0) as b: ...`` -- abandon the block after 2 s of wall time (``b.exceeded``).

    Uses ``SIGALRM``, so it interrupts pure-Python SymPy work; budgets nest (an inner one never
    outlives the outer one). Outside the main thread (no signals) the block runs unbounded and
    callers rely on their size limits instead.

    A signal handler's exception can be lost: Python runs the handler at the next bytecode, and
    after a garbage collection that is often a ``gc.callbacks`` function (Hypothesis installs one),
    whose exceptions are discarded as "unraisable". So once the time is up the alarm repeats every
    :attr:`REFIRE` seconds until the block is left; the budget's own bookkeeping is never
    interrupted.
    """

    REFIRE = 0.02
    _stack: list = []

    def __init__(self, seconds: float | None):
        self.seconds = seconds
        self.exceeded = False
        self.elapsed = 0.0
        self.deadline = None
        self._armed = False

    @staticmethod
    def _usable():
        return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()

    @staticmethod
    def _arm(seconds):
        signal.setitimer(signal.ITIMER_REAL, max(seconds, 1e-4), Budget.REFIRE)

    def __enter__(self):
        self._t0 = time.perf_counter()
        if self.seconds is None or not self._usable():
            return self
        self.deadline = self._t0 + max(self.seconds, 1e-3)
        outer = Budget._stack[-1] if Budget._stack else None
        if outer is not None and outer.deadline is not None and outer.deadline < self.deadline:
            self.deadline = outer.deadline
            self.owner = outer
        else:
            self.owner = self
        if not Budget._stack:
            self._previous_handler = signal.signal(signal.SIGALRM, Budget._fire)
        Budget._stack.append(self)
        self._armed = True
        Budget._arm(self.deadline - time.perf_counter())
        return self

    @staticmethod
    def _fire(signum, frame):
        if not Budget._stack or (frame is not None and frame.f_code in _BUDGET_CODE):
            return                      # between budgets, or in their bookkeeping: the alarm repeats
        raise BudgetExceeded(Budget._stack[-1].owner)

    def __exit__(self, exc_type, exc, tb):
        self.elapsed = time.perf_counter() - self._t0
        if not self._armed:             # unbounded (None, or not the main thread): leave any outer timer be
            return False
        signal.setitimer(signal.ITIMER_REAL, 0)     # an alarm before this line finds _fire's frame check
        Budget._stack.pop()
        if Budget._stack:
            outer = Budget._stack[-1]
            left = outer.deadline - time.perf_counter()
            if left <= 0:
                # the outer budget ran out while we were inside: let it fire now
                if exc_type is BudgetExceeded and exc.owner is self:
                    self.exceeded = True
                Budget._arm(Budget.REFIRE)          # in case this one is lost as well
                raise BudgetExceeded(outer.owner)
            Budget._arm(left)
        else:
            signal.signal(signal.SIGALRM, self._previous_handler)
        if exc_type is BudgetExceeded and exc.owner is self:
            self.exceeded = True
            return True
        return False


_BUDGET_CODE = frozenset({Budget.__enter__.__code__, Budget.__exit__.__code__, Budget._arm.__code__,
                          Budget._fire.__code__})


def run_within(seconds, fn, *args, **kwargs):
    """``(True, fn(...))`` or ``(False, None)`` when it did not finish within ``seconds``."""
    with Budget(seconds) as b:
        value = fn(*args, **kwargs)
    if b.exceeded:
        return False, None
    return True, value


# --------------------------------------------------------------------------- simplification
