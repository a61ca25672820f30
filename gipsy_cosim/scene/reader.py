# SPDX-License-Identifier: GPL-3.0-or-later
"""The strict YAML reader of scenes and ``--set`` values: one reading, or one error with its place.

Scenes are read from libyaml's event stream (no recursion, so no depth limit of Python or C is
met) into plain dicts, lists and scalars, with these rules, each an error with the YAML path and
the line:

* a key given twice in one mapping (at any depth) is refused, naming both lines (a YAML loader
  would silently keep the last one);
* plain scalars follow the YAML 1.2 core schema: ``true``/``false``, ``null``/``~``, decimal
  integers and floats (``1e-3`` is a number), ``.inf``/``.nan``; everything else is a string.
  The YAML 1.1 forms that other readers turn into different numbers are refused: sexagesimal
  (``1:30``, 90 in YAML 1.1), hexadecimal, octal and binary integers (``0x10``, ``010``, ``0o7``,
  ``0b1``) and digits with ``_`` (``1_000``); quote them to mean a string;
* nesting deeper than :data:`MAX_DEPTH` levels is refused before it is read further;
* aliases are copied where they are used (so a ``--set`` on one place never changes another), and
  refused when their copies would add more than :data:`MAX_ALIAS_NODES` values: a small file
  cannot expand into a huge document ("billion laughs");
* only one document; no tags other than the core ones (``!!str``, ``!!int``, ``!!float``,
  ``!!bool``, ``!!null``, ``!!map``, ``!!seq``); merge keys (``<<: *base``) are applied, keys given
  explicitly winning.
"""

from __future__ import annotations

import copy
import re
from typing import Any

import yaml

from gipsy_cosim.errors import ConfigError, quote

__all__ = ["MAX_DEPTH", "MAX_DIGITS", "MAX_ALIAS_NODES", "read_yaml"]

#: Deepest nesting of mappings and lists in a scene (a scene needs about 6).
MAX_DEPTH = 64
#: Most digits of an integer (no count or index of a scene needs more).
MAX_DIGITS = 30
#: Most values that the copies of all aliases of a document may add.
MAX_ALIAS_NODES = 100_000

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

_INT = re.compile(r"[-+]?(0|[1-9][0-9]*)")
_FLOAT = re.compile(r"[-+]?(\.[0-9]+|(0|[1-9][0-9]*)(\.[0-9]*)?|[0-9]+\.[0-9]*)([eE][-+]?[0-9]+)?")
_INF = re.compile(r"[-+]?\.(inf|Inf|INF)")
_NAN = re.compile(r"\.(nan|NaN|NAN)")
_NULL = {"", "~", "null", "Null", "NULL"}
_TRUE = {"true", "True", "TRUE"}
_FALSE = {"false", "False", "FALSE"}
#: YAML 1.1 numbers that a 1.1 reader (PyYAML, ruamel in 1.1 mode) reads as something else
_YAML11 = (
    (re.compile(r"[-+]?[0-9][0-9_]*(:[0-5]?[0-9])+(\.[0-9_]*)?"), "a YAML 1.1 sexagesimal number"),
    (re.compile(r"[-+]?0x[0-9a-fA-F_]+"), "a hexadecimal integer"),
    (re.compile(r"[-+]?0o[0-7_]+"), "an octal integer"),
    (re.compile(r"[-+]?0[0-9_]+"), "an integer with a leading 0 (octal in YAML 1.1)"),
    (re.compile(r"[-+]?0b[01_]+"), "a binary integer"),
    (re.compile(r"[-+]?[0-9][0-9_]*_[0-9_]*(\.[0-9_]*)?([eE][-+]?[0-9]+)?"), "a number with '_' in it"),
)
_CORE = "tag:yaml.org,2002:"
_SCALAR_TAGS = {f"{_CORE}{t}" for t in ("str", "int", "float", "bool", "null")} | {"!"}


def _path(parts: list[Any]) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + (p if isinstance(p, str) else repr(p))
    return out


class _Open:
    """A mapping or list being read: its value, where it sits, and (mappings) the pending key."""

    __slots__ = (
        "value",
        "is_map",
        "parent",
        "slot",
        "line",
        "anchor",
        "key",
        "has_key",
        "key_line",
        "key_merge",
        "lines",
        "merges",
        "nodes",
    )

    def __init__(self, value: Any, parent: _Open | None, slot: Any, line: int, anchor: str | None) -> None:
        self.value = value
        self.is_map = isinstance(value, dict)
        self.parent, self.slot, self.line, self.anchor = parent, slot, line, anchor
        self.key: Any = None
        self.has_key = False
        self.key_line = 0
        self.key_merge = False
        self.lines: dict[Any, int] = {}
        self.merges: list[dict[Any, Any]] = []
        self.nodes = 1

    def path(self) -> list[Any]:
        """The keys and indices from the document's root to this value."""
        parts, node = [], self
        while node is not None and node.parent is not None:
            parts.append(node.slot)
            node = node.parent
        return parts[::-1]

    def next_slot(self) -> Any:
        """The key or index of the value that comes next in here (None: a key comes next)."""
        if not self.is_map:
            return len(self.value)
        return self.key if self.has_key else None


_PLAIN_START = set("0123456789+-.~nNtTfF")


class _Reader:
    def __init__(self, text: str, where: str) -> None:
        self.text = text
        self.where = where
        self.top: _Open | None = None
        self.depth = 0
        self.anchors: dict[str, tuple[Any, int]] = {}
        self.alias_nodes = 0
        self.result: Any = None
        self.documents = 0

    # --------------------------------------------------------------------------- errors
    def fail(self, message: str, line: int, parts: list[Any] | None = None) -> ConfigError:
        path = _path(parts if parts is not None else self.here())
        place = f"{self.where}, line {line + 1}"
        return ConfigError(f"{message} ({place})", path or self.where)

    def here(self) -> list[Any]:
        """The path of the value that comes next."""
        top = self.top
        if top is None:
            return []
        slot = top.next_slot()
        return [*top.path(), slot] if slot is not None else top.path()

    # --------------------------------------------------------------------------- scalars
    def scalar(self, ev: yaml.ScalarEvent) -> Any:
        value, tag = ev.value, ev.tag
        if tag is None:
            if not ev.implicit[0] or (value and value[0] not in _PLAIN_START):
                return value  # quoted, or plain and not a number, null or bool
        elif tag not in _SCALAR_TAGS:
            raise self.fail(f"given the tag {quote(tag)}, expected plain YAML (no tags)", ev.start_mark.line)
        elif tag == "!" or tag == f"{_CORE}str":
            return value
        if tag is None:
            if value in _NULL:
                return None
            if value in _TRUE:
                return True
            if value in _FALSE:
                return False
        if tag in (None, f"{_CORE}int") and _INT.fullmatch(value):
            if len(value) > MAX_DIGITS:
                raise self.fail(
                    f"given an integer of {len(value)} digits, expected at most {MAX_DIGITS}",
                    ev.start_mark.line,
                )
            return int(value)
        if tag in (None, f"{_CORE}float"):
            if _FLOAT.fullmatch(value):
                return float(value)
            if _INF.fullmatch(value):
                return float("-inf") if value.startswith("-") else float("inf")
            if _NAN.fullmatch(value):
                return float("nan")
        for pattern, what in _YAML11:
            if pattern.fullmatch(value):
                raise self.fail(
                    f"given {quote(value)}, {what}, which YAML readers differ on; expected a decimal "
                    "number (or quotes, for a string)",
                    ev.start_mark.line,
                )
        if tag is None:
            return value
        if tag == f"{_CORE}bool" and value in _TRUE | _FALSE:
            return value in _TRUE
        if tag == f"{_CORE}null" and value in _NULL:
            return None
        raise self.fail(
            f"given {quote(value)} tagged {tag.removeprefix(_CORE)}, expected one", ev.start_mark.line
        )

    # --------------------------------------------------------------------------- structure
    def put(self, value: Any, line: int, nodes: int) -> None:
        """Place a finished value into the open mapping or list (or make it the document)."""
        top = self.top
        if top is None:
            self.result = value
            return
        top.nodes += nodes
        if not top.is_map:
            top.value.append(value)
            return
        if not top.has_key:
            if isinstance(value, dict | list):
                raise self.fail("given a mapping or list as a key, expected a plain key", line)
            top.key, top.has_key, top.key_line = value, True, line
            return
        key = top.key
        top.has_key = False
        if top.key_merge:
            top.key_merge = False
            merges = value if isinstance(value, list) else [value]
            if not all(isinstance(m, dict) for m in merges):
                raise self.fail("given a merge key << without mappings, expected <<: *anchor", line)
            top.merges.extend(merges)
            return
        if key in top.lines:
            raise self.fail(
                f"given the key {quote(key)} twice in one mapping (lines {top.lines[key] + 1} and "
                f"{top.key_line + 1}), expected each key once",
                line,
                [*top.path(), key],
            )
        top.lines[key] = top.key_line
        top.value[key] = value

    def open(self, value: Any, ev: Any) -> None:
        line = ev.start_mark.line
        top = self.top
        if top is not None and top.is_map and not top.has_key:
            raise self.fail("given a mapping or list as a key, expected a plain key", line)
        if self.depth >= MAX_DEPTH:
            raise self.fail(
                f"given mappings or lists nested deeper than {MAX_DEPTH} levels, expected fewer", line
            )
        if ev.tag is not None and ev.tag not in ("!", f"{_CORE}map", f"{_CORE}seq"):
            raise self.fail(f"given the tag {quote(ev.tag)}, expected plain YAML (no tags)", line)
        self.top = _Open(value, top, top.next_slot() if top is not None else None, line, ev.anchor)
        self.depth += 1

    def close(self) -> None:
        top = self.top
        assert top is not None
        self.top = top.parent
        self.depth -= 1
        if top.merges:
            for m in top.merges:
                for k, v in m.items():
                    if k not in top.value:
                        top.value[k] = copy.deepcopy(v)
        if top.anchor is not None:
            self.anchors[top.anchor] = (top.value, top.nodes)
        self.put(top.value, top.line, top.nodes)

    def alias(self, ev: yaml.AliasEvent) -> None:
        line = ev.start_mark.line
        if ev.anchor not in self.anchors:
            opened, node = False, self.top
            while node is not None:
                opened = opened or node.anchor == ev.anchor
                node = node.parent
            what = "an alias inside its own anchor" if opened else "an alias to no anchor"
            raise self.fail(
                f"given {what} *{quote(ev.anchor)[1:-1]}, expected an anchor defined before", line
            )
        value, nodes = self.anchors[ev.anchor]
        self.alias_nodes += nodes
        if self.alias_nodes > MAX_ALIAS_NODES:
            raise self.fail(
                f"given aliases that expand to more than {MAX_ALIAS_NODES} values, expected fewer "
                "(each alias is a copy of its anchor)",
                line,
            )
        self.put(copy.deepcopy(value), line, nodes)

    def run(self) -> Any:
        loader = _Loader(self.text)
        get = loader.get_event
        scalar_t, alias_t = yaml.ScalarEvent, yaml.AliasEvent
        ends = (yaml.MappingEndEvent, yaml.SequenceEndEvent)
        try:
            while True:
                ev = get()
                t = type(ev)
                if t is scalar_t:
                    value = self.scalar(ev)
                    top = self.top
                    if top is not None and top.is_map and not top.has_key:
                        top.key_merge = value == "<<" and ev.implicit[0]
                    if ev.anchor is not None:
                        self.anchors[ev.anchor] = (value, 1)
                    self.put(value, ev.start_mark.line, 1)
                elif t in ends:
                    self.close()
                elif t is yaml.MappingStartEvent:
                    self.open({}, ev)
                elif t is yaml.SequenceStartEvent:
                    self.open([], ev)
                elif t is alias_t:
                    self.alias(ev)
                elif t is yaml.DocumentStartEvent:
                    self.documents += 1
                    if self.documents > 1:
                        raise self.fail(
                            "given more than one YAML document (---), expected one", ev.start_mark.line
                        )
                elif t is yaml.StreamEndEvent:
                    return self.result
        finally:
            loader.dispose()


def read_yaml(text: str, where: str) -> Any:
    """Read YAML ``text`` (from ``where``: a file name or ``--set KEY``) by the rules above.

    Raises :class:`ConfigError` naming the YAML path, the line and what was expected.
    """
    try:
        return _Reader(text, where).run()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        at = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown place"
        raise ConfigError(f"YAML syntax error at {at}: {exc.problem or exc}", where) from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"YAML error: {exc}", where) from None
