"""Progress lines on stderr (``deriving M(q) … 4.1 s``, ``excite: optimising … 10.7 s``): one line per step that
takes more than a second, or every step (``--verbose``, :mod:`symkin.commands.verbosity`)."""
from __future__ import annotations

import contextlib
import sys
import threading
import time


class Progress:
    """``with progress("M(q)"): ...`` writes ``deriving M(q) …`` once the block has run for
    ``threshold`` seconds and completes the line with its time (``… 4.1 s``) when it ends; a quicker
    block writes nothing; ``threshold <= 0`` writes the line of every block, at its start. ``prefix``
    replaces ``deriving `` (other commands: ``excite: optimising …``). ``live=False`` (stderr is not a
    terminal: a log, a pipe) writes the whole line once a slow block has ended, and nothing for a block
    that raised, so that an error stays the only line. Never writes to stdout."""

    def __init__(self, stream=None, threshold: float = 1.0, prefix: str = "deriving ", live: bool = True):
        self.stream = stream if stream is not None else sys.stderr
        self.threshold = threshold
        self.prefix = prefix
        self.live = live

    @contextlib.contextmanager
    def __call__(self, title):
        lock = threading.Lock()
        state = {"started": False, "done": False}

        def start():
            with lock:
                if not state["done"]:
                    self.stream.write(f"{self.prefix}{title} …")
                    self.stream.flush()
                    state["started"] = True

        if not self.live and self.threshold > 0:       # not a terminal: the whole line once a slow step ends
            t0 = time.perf_counter()
            yield                                       # (a step that fails says nothing: the error does)
            elapsed = time.perf_counter() - t0
            if elapsed >= self.threshold:
                self.stream.write(f"{self.prefix}{title} … {elapsed:.1f} s\n")
                self.stream.flush()
            return
        timer = threading.Timer(self.threshold, start)
        timer.daemon = True
        t0 = time.perf_counter()
        if self.threshold <= 0:
            start()
        else:
            timer.start()
        try:
            yield
        finally:
            timer.cancel()
            with lock:
                state["done"] = True
                if state["started"]:
                    self.stream.write(f" {time.perf_counter() - t0:.1f} s\n")
                    self.stream.flush()
