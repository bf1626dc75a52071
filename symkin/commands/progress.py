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
    replaces ``deriving `` (other commands: ``excite: optimising …``). Never writes to stdout."""

    def __init__(self, stream=None, threshold: float = 1.0, prefix: str = "deriving "):
        self.stream = stream if stream is not None else sys.stderr
        self.threshold = threshold
        self.prefix = prefix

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
