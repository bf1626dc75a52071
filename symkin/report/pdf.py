"""``symkin derive --format pdf``: the LaTeX document compiled by ``pdflatex``."""
from __future__ import annotations

import os
import shutil
import subprocess
import tempfile

from ..errors import UserError

INSTALL_HINT = ("install a TeX distribution with pdflatex (Debian/Ubuntu: apt-get install texlive-latex-base; "
                "Fedora: dnf install texlive-scheme-basic; macOS: MacTeX; Windows: MiKTeX), "
                "or write --format latex and compile it elsewhere")


def pdflatex() -> str | None:
    return shutil.which("pdflatex")


def require_pdflatex() -> str:
    path = pdflatex()
    if path is None:
        raise UserError(f"--format pdf needs pdflatex, which is not on PATH: {INSTALL_HINT}")
    return path


def compile_pdf(tex: str, timeout: float = 900.0) -> bytes:
    """The PDF of a complete LaTeX document (run twice when ``longtable`` asks for it)."""
    engine = require_pdflatex()
    with tempfile.TemporaryDirectory(prefix="symkin-pdf-") as tmp:
        with open(os.path.join(tmp, "derivation.tex"), "w", encoding="utf-8") as fh:
            fh.write(tex)
        for _ in range(3):
            try:
                r = subprocess.run([engine, "-interaction=nonstopmode", "-halt-on-error", "derivation.tex"],
                                   cwd=tmp, capture_output=True, text=True, timeout=timeout,
                                   stdin=subprocess.DEVNULL, errors="replace")
            except subprocess.TimeoutExpired:
                raise UserError(f"pdflatex did not finish within {timeout:g} s") from None
            if r.returncode != 0:
                first = next((ln for ln in r.stdout.splitlines() if ln.startswith("!")), "see its log")
                raise UserError(f"pdflatex failed on the generated document: {first.lstrip('! ')}")
            log = r.stdout
            if "Rerun LaTeX" not in log and "Table widths have changed" not in log:
                break
        with open(os.path.join(tmp, "derivation.pdf"), "rb") as fh:
            return fh.read()
