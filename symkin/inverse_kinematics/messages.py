"""What solver libraries print is not the user's output: CasADi and IPOPT write warnings
("nlp_f failed: Inf detected ...") through Python's ``sys.stdout``/``sys.stderr``; during a solve they
are collected (``IKResult.messages``) and logged to the ``symkin.ik`` logger at DEBUG level, and
``symkin ik`` prints one summary line (all of them with ``--verbose``)."""
from __future__ import annotations

import contextlib
import io
import logging
import sys

LOG = logging.getLogger("symkin.ik")


class _Collect(io.TextIOBase):
    def __init__(self, sink: list):
        self.sink = sink
        self.partial = ""

    def writable(self):
        return True

    def write(self, text):
        self.partial += str(text)
        *lines, self.partial = self.partial.split("\n")
        for line in lines:
            if line.strip():
                self.sink.append(line)
                LOG.debug("%s", line)
        return len(text)

    def flush(self):
        if self.partial.strip():
            self.sink.append(self.partial)
            LOG.debug("%s", self.partial)
        self.partial = ""


@contextlib.contextmanager
def captured_output(sink: list):
    """Collect what is written to ``sys.stdout`` and ``sys.stderr`` inside the block into ``sink``.

    The streams are swapped for the whole process while the block runs (as ``contextlib.redirect_stdout``):
    fine for the CLI and a single-threaded caller; a thread printing meanwhile is collected too."""
    collect = _Collect(sink)
    saved = sys.stdout, sys.stderr
    sys.stdout = sys.stderr = collect
    try:
        yield sink
    finally:
        sys.stdout, sys.stderr = saved
        collect.flush()


__all__ = ["captured_output", "LOG"]
