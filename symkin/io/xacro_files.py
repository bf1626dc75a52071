"""``.xacro`` / ``.urdf.xacro`` -> URDF text, through the ``xacro`` package (the optional extra
``symkin[xacro]``); ``--xacro-arg NAME=VALUE`` sets ``<xacro:arg>`` values."""
from __future__ import annotations

from ..errors import SpecError

INSTALL = "pip install 'symkin[xacro]'"


def is_xacro(path: str) -> bool:
    return str(path).lower().endswith(".xacro")


def xacro_to_urdf(path: str, args: dict | None = None) -> str:
    """The URDF text that ``xacro path NAME:=VALUE ...`` prints."""
    try:
        import xacro
    except ImportError:
        raise SpecError(f"{path}: reading .xacro files needs the xacro package: {INSTALL}") from None
    mappings = {str(k): str(v) for k, v in (args or {}).items()}
    try:
        doc = xacro.process_file(str(path), mappings=mappings)
    except Exception as exc:   # xacro raises its own XacroException, XML and OS errors, ...
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise SpecError(f"{path}: xacro failed: {text}") from None
    return doc.toxml()
