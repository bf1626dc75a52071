"""What an MJCF file asks MuJoCo's compiler to build, counted before it runs (docs/spec.md, "Limits").

A 303-byte file with ``<replicate count="20000">`` keeps the compiler busy for minutes, and an
``<include>`` of any XML file made MuJoCo's error quote that file's first element. So, before
compiling, the file and everything it includes are read here:

* every ``<include file=...>`` must be a readable MJCF file (root ``<mujoco>``, no DOCTYPE/ENTITY,
  at most :data:`MAX_INCLUDE_BYTES`); an error names the file, never its content; includes nest at
  most :data:`MAX_INCLUDE_DEPTH` deep and :data:`MAX_INCLUDES` in all;
* the bodies are counted with every ``<replicate count>`` (and ``<composite>``/``<flexcomp>``
  ``count``) multiplied out, and refused beyond :data:`symkin.limits.MAX_LINKS`.
"""
from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET

from ..errors import SpecError
from ..limits import MAX_LINKS

_FORBIDDEN = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)
MAX_INCLUDE_BYTES = 10_000_000
MAX_INCLUDE_DEPTH = 20
MAX_INCLUDES = 200


def check_mjcf(path: str, text: str) -> int:
    """The number of bodies the model will have (world excluded); SpecError for a bad include or a
    model beyond the link limit."""
    state = {"includes": 0}
    root = _parse(path, text, path, top=True)
    if root is None:
        return 0                                # MuJoCo's compiler says what is wrong with the file itself
    return _bodies(root, os.path.dirname(os.path.abspath(path)), path, state, depth=0)


def _parse(path, text, name, top=False):
    if _FORBIDDEN.search(text):
        raise SpecError(f"{path}: DOCTYPE and ENTITY declarations are not accepted"
                        + ("" if top else f" (in the included file {name})"))
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        if top:
            return None
        raise SpecError(f"{path}: the included file {name} is not well-formed XML") from None
    if root.tag != "mujoco":
        if top:
            return None
        raise SpecError(f"{path}: the included file {name} is not an MJCF file (its root element is not <mujoco>)")
    return root


def _include(elem, folder, path, state, depth):
    file = elem.get("file")
    if not file:
        raise SpecError(f"{path}: an <include> without file=")
    state["includes"] += 1
    if state["includes"] > MAX_INCLUDES or depth >= MAX_INCLUDE_DEPTH:
        raise SpecError(f"{path}: more than {MAX_INCLUDES} includes, or nested more than {MAX_INCLUDE_DEPTH} deep")
    target = file if os.path.isabs(file) else os.path.join(folder, file)
    try:
        size = os.path.getsize(target)
        if size > MAX_INCLUDE_BYTES:
            raise SpecError(f"{path}: the included file {file} is larger than {MAX_INCLUDE_BYTES // 1_000_000} MB")
        with open(target, encoding="utf-8") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError):
        raise SpecError(f"{path}: cannot read the included file {file}") from None
    return _parse(path, text, file)


def _count(elem, attr) -> int:
    """The product of the integers in ``attr`` (``count="3"``, or ``"2 3 1"`` of a composite)."""
    value = elem.get(attr, "1")
    total = 1
    for part in value.split():
        if not re.fullmatch(r"[0-9]{1,9}", part):
            return 1                         # MuJoCo's compiler reports it
        total *= int(part)
    return total


def _bodies(elem, folder, path, state, depth) -> int:
    total = 0
    for child in elem:
        tag = child.tag
        if tag == "include":
            total += _bodies(_include(child, folder, path, state, depth), folder, path, state, depth + 1)
        elif tag == "body":
            total += 1 + _bodies(child, folder, path, state, depth)
        elif tag == "replicate":
            count = _count(child, "count")
            if count > MAX_LINKS:
                raise SpecError(f"{path}: <replicate count=\"{count}\"> makes more than {MAX_LINKS} copies; symkin "
                                f"reads at most {MAX_LINKS} links (see 'Limits' in docs/spec.md)")
            total += count * _bodies(child, folder, path, state, depth)
        elif tag in ("composite", "flexcomp"):
            total += _count(child, "count") + _bodies(child, folder, path, state, depth)
        else:
            total += _bodies(child, folder, path, state, depth)
        if total > MAX_LINKS:
            raise SpecError(f"{path}: more than {MAX_LINKS} bodies (replicates multiplied out); symkin reads "
                            f"at most {MAX_LINKS} links (see 'Limits' in docs/spec.md)")
    return total


__all__ = ["check_mjcf", "MAX_INCLUDE_BYTES", "MAX_INCLUDE_DEPTH", "MAX_INCLUDES"]
