"""YAML for robot specs: PyYAML's safe loader (on libyaml's parser when PyYAML has it), bounded and strict.

* **Aliases are bounded**: anchors and aliases (``&link`` / ``*link``) may share a block, but the
  document as it would be written out without them may hold at most :data:`MAX_NODES` nodes, counted
  while it is composed, before anything is built -- a 1 kB "billion laughs" of nested aliases is
  refused at once instead of taking minutes and gigabytes.
* **Duplicate keys are errors** naming the key and its line (PyYAML silently keeps the last one).
* **Numbers are YAML 1.2's** (the core schema), not PyYAML's YAML 1.1: an unquoted scalar is an
  integer when it is ``[-+]?[0-9]+`` (decimal: ``010`` is 10, not 8) and a float when it is
  ``[-+]?(.[0-9]+|[0-9]+(.[0-9]*)?)([eE][-+]?[0-9]+)?`` (``1e3`` is a number, as in YAML 1.2) or
  ``.inf``/``.nan`` (refused later as not finite). YAML 1.1's other forms -- sexagesimal ``1:30``,
  ``1_0``, ``0x1F``, ``0o17``, ``0b11`` -- stay strings, which the spec's value parser refuses with an
  error naming the field (they are not decimal numbers), quoted or not.
* Integers too long to be a number (``int`` refuses more than 4300 digits) and every other YAML
  problem are one :class:`~symkin.errors.SpecError` with the line and column.
"""
from __future__ import annotations

import re

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.events import AliasEvent, MappingStartEvent, ScalarEvent, SequenceStartEvent
from yaml.resolver import Resolver

try:                                     # libyaml's parser (PyYAML's wheels have it)
    from yaml.cyaml import CParser
except ImportError:                      # PyYAML built without libyaml: the Python parser
    CParser = None

from ..errors import SpecError

#: nodes of the document with every alias written out in full
MAX_NODES = 200_000
#: characters of a scalar (a spec value is an expression of at most 2000 characters)
MAX_SCALAR = 10_000


_INT_TAG, _FLOAT_TAG = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
#: YAML 1.2 core schema: https://yaml.org/spec/1.2.2/#1032-tag-resolution
YAML12_INT = re.compile(r"^[-+]?[0-9]+$")
YAML12_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                          r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")


def _yaml12_resolvers(resolvers: dict) -> dict:
    """PyYAML's implicit resolvers without its YAML 1.1 int and float, plus YAML 1.2's."""
    out = {}
    for first, items in resolvers.items():
        out[first] = [(tag, rx) for tag, rx in items if tag not in (_INT_TAG, _FLOAT_TAG)]
    for tag, rx, firsts in ((_INT_TAG, YAML12_INT, "-+0123456789"),
                            (_FLOAT_TAG, YAML12_FLOAT, "-+.0123456789")):
        for first in firsts:
            out.setdefault(first, []).append((tag, rx))
    return out


class _Bounds:
    """What symkin's loaders add to PyYAML's: the expanded size of aliases counted, duplicate keys refused."""

    yaml_implicit_resolvers = _yaml12_resolvers(yaml.SafeLoader.yaml_implicit_resolvers)

    def _start_counting(self):
        self._expanded = {}        # id(node) -> nodes it stands for, aliases expanded
        self._total = 0

    def compose_node(self, parent, index):
        if self.check_event(AliasEvent):
            event = self.peek_event()
            node = Composer.compose_node(self, parent, index)     # the anchored node, shared
            self._count(self._expanded.get(id(node), 1), event)
            return node
        event = self.peek_event()
        if isinstance(event, ScalarEvent) and len(event.value) > MAX_SCALAR:
            raise _Refused(f"a value of {len(event.value)} characters (at most {MAX_SCALAR})", event)
        before = self._total
        node = Composer.compose_node(self, parent, index)
        if isinstance(event, (ScalarEvent, SequenceStartEvent, MappingStartEvent)):
            self._count(1, event)
            self._expanded[id(node)] = self._total - before
        return node

    def _count(self, k, event):
        self._total += k
        if self._total > MAX_NODES:
            raise _Refused(f"the document expands to more than {MAX_NODES} nodes "
                           f"(anchors and aliases nested too deeply)", event)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = key_node.value
                if key in seen:
                    raise _Refused(f"duplicate key {key!r} (first at line {seen[key] + 1})", key_node)
                seen[key] = key_node.start_mark.line
        return SafeConstructor.construct_mapping(self, node, deep=deep)


class _BoundedLoader(_Bounds, yaml.SafeLoader):
    """PyYAML's SafeLoader, bounded (pure Python: where PyYAML was built without libyaml)."""

    def __init__(self, stream):
        yaml.SafeLoader.__init__(self, stream)
        self._start_counting()


if CParser is not None:
    class _BoundedCLoader(_Bounds, Composer, CParser, SafeConstructor, Resolver):
        """The same loader on libyaml's parser: libyaml reads the text into events (~5x faster than
        PyYAML's Python scanner and parser); PyYAML's Composer, with the bounds above, builds the nodes
        from them, so aliases are counted and keys checked exactly as in :class:`_BoundedLoader`."""

        def __init__(self, stream):
            CParser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            self._start_counting()


def _construct_int(loader, node):
    """A YAML 1.2 integer: decimal whatever its leading zeros (PyYAML reads ``010`` as octal 8)."""
    return int(loader.construct_scalar(node), 10)


def _construct_float(loader, node):
    value = loader.construct_scalar(node)
    low = value.lower()
    if low in (".inf", "+.inf", "-.inf"):
        return float("-inf") if low.startswith("-") else float("inf")
    if low == ".nan":
        return float("nan")
    return float(value)


#: the loader load_yaml uses: libyaml's parser when PyYAML has it
LOADER = _BoundedCLoader if CParser is not None else _BoundedLoader
for _loader in {_BoundedLoader, LOADER}:       # YAML 1.2 numbers in both (add_constructor is per class)
    _loader.add_constructor(_INT_TAG, _construct_int)
    _loader.add_constructor(_FLOAT_TAG, _construct_float)


class _Refused(Exception):
    def __init__(self, message, where):
        super().__init__(message)
        self.mark = getattr(where, "start_mark", None)


def load_yaml(text: str, origin: str = "<spec>"):
    """The document of ``text`` (Python objects), or :class:`SpecError` naming ``origin`` and the line.

    Read with libyaml's parser when PyYAML has it (:data:`LOADER`). A text libyaml refuses is read again
    by PyYAML's own parser, which decides; its message names what it found (``found character '\\t'
    that cannot start any token``)."""
    if LOADER is _BoundedLoader:
        return _load(_BoundedLoader, text, origin)
    try:
        return _load(LOADER, text, origin, fallback=True)
    except yaml.YAMLError:
        return _load(_BoundedLoader, text, origin)


def _load(loader_class, text, origin, fallback=False):
    loader = None
    try:
        loader = loader_class(text)          # the reader checks the characters here already
        return loader.get_single_data()
    except _Refused as exc:
        raise SpecError(f"{origin}: {exc}{_where(exc.mark)}") from None
    except yaml.YAMLError as exc:
        if fallback:
            raise
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SpecError(f"{origin}: malformed YAML{_where(mark)}: {problem}") from None
    except (ValueError, RecursionError, MemoryError) as exc:   # int() of 5000 digits, nesting too deep
        what = "nested too deeply" if isinstance(exc, RecursionError) else str(exc).splitlines()[0][:200]
        raise SpecError(f"{origin}: malformed YAML: {what}") from None
    finally:
        if loader is not None:
            loader.dispose()


def _where(mark) -> str:
    return f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


__all__ = ["load_yaml", "MAX_NODES"]
