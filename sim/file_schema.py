"""File formats declared once, as typed msgspec structs: decoding with clear errors, field lists, JSON Schema.

The scenario file (:mod:`rosefly.sim.scenario`) and the regression baseline (:mod:`rosefly.sim.reports.baseline`)
declare their documents as :class:`FileStruct` classes whose fields carry their types, ranges
(``msgspec.Meta`` ``ge``/``gt``/``le``/``lt``, patterns), defaults, units and descriptions, as
``Annotated[float, number(...)]``, ``Annotated[str, text(...)]`` and ``Annotated[Table, part(...)]``.
From that one declaration this module

- decodes a parsed document (:func:`decode`): unknown fields, missing fields, wrong types and values
  out of range raise :class:`FieldError`, whose ``field`` is a path such as
  ``vehicles[1].plan.max_length`` (array entries by index, table keys joined with dots) and whose
  ``reason`` says what is allowed, read from the declaration;
- lists every field with its documentation (:func:`field_docs`), for the tests that keep the
  prose references in step;
- writes the JSON Schema (:func:`schema_text`) that editors validate and complete files with.

msgspec reports the first error it meets, in document order; checks that span several fields run
in the owning module after decoding.
"""

from __future__ import annotations

import functools
import json
import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import msgspec
from msgspec import inspect as mi

from rosefly.aircraft.errors import PicklableError

__all__ = ["FileStruct", "FieldError", "FieldDoc", "number", "text", "part", "decode", "field_docs",
           "schema_text"]

T = TypeVar("T")


class FileStruct(msgspec.Struct, forbid_unknown_fields=True, frozen=True):
    """Base of the declared file tables: unknown keys are errors, values are immutable.

    Subclasses inherit both; ``kw_only=True`` (required fields after defaulted ones) is given per
    class, as msgspec does not inherit it.
    """


class FieldError(PicklableError, ValueError):
    """A document that does not match its declaration.

    Parameters
    ----------
    field : str or None
        Path of the offending field, e.g. ``"vehicles[1].plan.max_length"``; None for the document
        as a whole.
    reason : str
        What is wrong and what is allowed.
    """

    def __init__(self, field: str | None, reason: str) -> None:
        self.field, self.reason = field, reason
        super().__init__(f"{field}: {reason}" if field else reason)


# --- declaring fields -----------------------------------------------------------------------------
# Each returns the msgspec.Meta of a field, written as ``Annotated[float, number(...)]`` and so on.

def number(unit: str, description: str, *, ge: float | None = None, gt: float | None = None,
           le: float | None = None, lt: float | None = None) -> msgspec.Meta:
    """A finite number (TOML/JSON integers are accepted; booleans, nan and inf are not).

    Parameters
    ----------
    unit : str
        Unit as written after the range in messages, e.g. ``"m/s true airspeed"``; may be empty.
    description : str
        What the field is, for editors (the unit is appended).
    ge, gt, le, lt : float, optional
        Bounds: ``>=``, ``>``, ``<=``, ``<``.

    Returns
    -------
    msgspec.Meta
        For ``Annotated[float, ...]``.
    """
    bounds = {k: v for k, v in (("ge", ge), ("gt", gt), ("le", le), ("lt", lt)) if v is not None}
    shown = f"{description} ({unit})" if unit else description
    return msgspec.Meta(**bounds, description=shown, extra={"unit": unit, "finite": True})


def text(what: str, description: str, *, pattern: str | None = None,
         choices: Callable[[], Sequence[str]] | None = None, examples: Sequence[str] = ()) -> msgspec.Meta:
    """A string.

    Parameters
    ----------
    what : str
        What is allowed, as it reads after "expected" in messages.
    description : str
        What the field is, for editors.
    pattern : str, optional
        A regular expression the value must match somewhere (anchor it with ``^...$``).
    choices : callable, optional
        Returns the allowed values when a file is decoded (so that values registered at run time
        count); the values at import time are the schema's ``enum``.
    examples : sequence of str
        Values offered by editors (the schema's ``examples``; not checked here).

    Returns
    -------
    msgspec.Meta
        For ``Annotated[str, ...]``.
    """
    schema: dict[str, Any] = {}
    if choices is not None:
        schema["enum"] = list(choices())
    if examples:
        schema["examples"] = list(examples)
    return msgspec.Meta(pattern=pattern, description=description, extra_json_schema=schema or None,
                        extra={"what": what, "choices": choices})


def part(what: str, description: str, *, schema: Mapping[str, Any] | None = None, **constraints: Any) -> msgspec.Meta:
    """A table (struct), array, mapping or union, described for messages and editors.

    Parameters
    ----------
    what : str
        What it holds, as it reads in messages, e.g. ``"the start position { east, north } in m"``.
    description : str
        What the field is, for editors.
    schema : mapping, optional
        Further JSON Schema keywords of the field, for rules editors can check but msgspec does not
        (e.g. ``oneOf`` two sets of required keys; the owning module checks them after decoding).
    **constraints
        Further ``msgspec.Meta`` constraints, e.g. ``min_length=1``.

    Returns
    -------
    msgspec.Meta
        For ``Annotated[SomeStruct, ...]``, ``Annotated[list[...], ...]`` and so on.
    """
    return msgspec.Meta(description=description, extra={"what": what},
                        extra_json_schema=dict(schema) if schema else None, **constraints)


# --- the declaration, walked ----------------------------------------------------------------------

@dataclass(frozen=True)
class _Node:
    """A declared type with the ``extra`` metadata of :func:`number`, :func:`text` or :func:`part`."""

    info: mi.Type
    extra: Mapping[str, Any]
    description: str | None


def _node(info: mi.Type) -> _Node:
    extra: dict[str, Any] = {}
    description = None
    while isinstance(info, mi.Metadata):
        extra.update(info.extra or {})
        description = (info.extra_json_schema or {}).get("description", description)
        info = info.type
    return _Node(info, extra, description)


@functools.cache
def _root(kind: type) -> _Node:
    """The declaration of a struct, walked once per struct (choices stay callables, read at each use)."""
    return _node(mi.type_info(kind))


def _members(node: _Node) -> list[_Node]:
    """The alternatives of a union (without null; msgspec leaves unset out), or the node itself."""
    if isinstance(node.info, mi.UnionType):
        return [_node(t) for t in node.info.types if not isinstance(t, mi.NoneType)]
    return [node]


def _struct_fields(node: _Node) -> dict[str, mi.Field]:
    for member in _members(node):
        if isinstance(member.info, mi.StructType):
            return {f.encode_name: f for f in member.info.fields}
    return {}


def _child(node: _Node, token: str | int) -> _Node | None:
    """The declared type at ``token`` (a key or an index) below ``node``; None if undeclared."""
    for member in _members(node):
        info = member.info
        if isinstance(info, mi.StructType) and isinstance(token, str):
            fields = _struct_fields(member)
            if token in fields:
                return _node(fields[token].type)
        if isinstance(info, mi.ListType) and isinstance(token, int):
            return _node(info.item_type)
        if isinstance(info, mi.DictType) and isinstance(token, str):
            return _node(info.value_type)
    return None


def _format_bound(x: float) -> str:
    return f"{x:.0f}" if abs(x) >= 1e5 and x == int(x) else f"{x:g}"


def _interval(info: mi.FloatType | mi.IntType) -> str:
    low = info.ge if info.ge is not None else info.gt
    high = info.le if info.le is not None else info.lt
    if low is not None and high is not None:
        return (f"in {'[' if info.ge is not None else '('}{_format_bound(low)}, {_format_bound(high)}"
                f"{']' if info.le is not None else ')'}")
    if low is not None:
        return f"{'>=' if info.ge is not None else '>'} {_format_bound(low)}"
    if high is not None:
        return f"{'<=' if info.le is not None else '<'} {_format_bound(high)}"
    return ""


def _choices(node: _Node) -> tuple[Any, ...] | None:
    if isinstance(node.info, mi.LiteralType):
        return tuple(node.info.values)
    live = node.extra.get("choices")
    return tuple(live()) if live is not None else None


def _expected(node: _Node, key: str | int | None = None) -> str:
    """What a field allows, as it reads after "expected" (``key`` names arrays of tables)."""
    info, what = node.info, node.extra.get("what")
    choices = _choices(node)
    if isinstance(info, mi.UnionType):
        return what or " or ".join(_expected(m) for m in _members(node))
    if choices is not None:
        return f"{what or 'a value'}, one of {', '.join(repr(c) for c in choices)}"
    if isinstance(info, (mi.FloatType, mi.IntType)):
        return " ".join(filter(None, ("a number", _interval(info), node.extra.get("unit", ""))))
    if isinstance(info, mi.StructType):
        keys = ", ".join(f.encode_name for f in info.fields)
        return f"a table ({what}) with keys {keys}" if what else f"a table with keys {keys}"
    if isinstance(info, mi.ListType) and isinstance(_node(info.item_type).info, mi.StructType) and key is not None:
        return f"at least one [[{key}]] table ({what})" if info.min_length else f"[[{key}]] tables ({what})"
    if isinstance(info, mi.DictType):
        return f"a table of {what}" if what else "a table"
    if isinstance(info, mi.StrType):
        return what or "a string"
    if isinstance(info, mi.NoneType):
        return "null"
    return what or node.description or "a value"


def _type_name(value: object) -> str:
    """The TOML/JSON name of a parsed value's type, for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, dict):
        return "table"
    if isinstance(value, list):
        return "array"
    return "date/time"


# --- decoding -------------------------------------------------------------------------------------

_LOCATION = re.compile(r" - at `\$(.*)`$")
_TOKEN = re.compile(r"\.([^.\[]+)|\[(\d+)\]|\[(\.\.\.)\]")
_UNKNOWN = re.compile(r"^Object contains unknown field `(.*)`$")
_MISSING = re.compile(r"^Object missing required field `(.*)`$")
_WRONG_TYPE = re.compile(r"^Expected `[^`]*`, got `[^`]*`$")
_DICT_KEY = "..."  # msgspec's placeholder for a mapping key it does not name


def _path_text(tokens: Sequence[str | int]) -> str | None:
    out = ""
    for t in tokens:
        out += f"[{t}]" if isinstance(t, int) else (f".{t}" if out else t)
    return out or None


def _item(value: object, token: str | int) -> object:
    """``value[token]`` of a parsed table or array; None where there is none."""
    if isinstance(value, dict):
        return value.get(token)
    if isinstance(value, list) and isinstance(token, int) and 0 <= token < len(value):
        return value[token]
    return None


def _split(message: str) -> tuple[str, list[str | int]]:
    """msgspec's message without its location, and the location as keys and indices."""
    found = _LOCATION.search(message)
    if found is None:
        return message, []
    tokens: list[str | int] = []
    for name, index, unnamed in _TOKEN.findall(found.group(1)):
        tokens.append(int(index) if index else (_DICT_KEY if unnamed else name))
    return message[:found.start()], tokens


def _failing_entry(node: _Node, value: object) -> tuple[str, object, type, msgspec.ValidationError] | None:
    """The first entry of a mapping of tables that does not decode: msgspec's messages do not name its key.

    Returns the key, the entry, its declared struct and its own error; None when ``node`` is not a
    mapping of structs or no entry fails on its own.
    """
    if not (isinstance(node.info, mi.DictType) and isinstance(value, dict)):
        return None
    item = _node(node.info.value_type)
    if not isinstance(item.info, mi.StructType):
        return None
    for key, entry in value.items():
        try:
            msgspec.convert(entry, item.info.cls)
        except msgspec.ValidationError as inner:
            return str(key), entry, item.info.cls, inner
    return None


def _explain(exc: msgspec.ValidationError, data: object, kind: Any, prefix: tuple[str | int, ...]) -> FieldError:
    """A :class:`FieldError` for msgspec's error, with the path, the value and what is allowed."""
    message, tokens = _split(str(exc))
    node, value = _root(kind), data
    walked: list[str | int] = []
    for token in tokens:
        if token == _DICT_KEY:
            failing = _failing_entry(node, value)
            if failing is not None:
                key, entry, entry_kind, inner = failing
                return _explain(inner, entry, entry_kind, (*prefix, *walked, key))
        child = _child(node, token)
        if child is None:
            break
        walked.append(token)
        node, value = child, _item(value, token)
    where = (*prefix, *walked)
    unknown, missing = _UNKNOWN.match(message), _MISSING.match(message)
    if unknown:
        key = unknown.group(1)
        allowed = ", ".join(_struct_fields(node))
        return FieldError(_path_text((*where, key)), f"unknown key {key!r}; allowed keys here: {allowed}")
    if missing:
        key = missing.group(1)
        child = _child(node, key) or node
        table = isinstance(child.info, mi.StructType)
        return FieldError(_path_text((*where, key)),
                          f"missing required {'table' if table else 'key'}; expected {_expected(child, key)}")
    allowed = _expected(node, walked[-1] if walked else None)
    if _WRONG_TYPE.match(message) or isinstance(value, (list, dict)):
        return FieldError(_path_text(where), f"expected {allowed}, got {_type_name(value)} {value!r}")
    return _not_allowed(_path_text(where), value, allowed, message)


def _not_allowed(field: str | None, value: object, allowed: str, detail: str = "") -> FieldError:
    """A value of the right type outside what is allowed."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return FieldError(field, f"{value!r} is out of range; allowed: {allowed}")
    if isinstance(value, str) and not value.strip():
        return FieldError(field, f"must not be empty; expected {allowed}")
    if isinstance(value, str):
        return FieldError(field, f"{value!r} is not allowed; expected {allowed}")
    return FieldError(field, f"{detail}; allowed: {allowed}")


def _after_decode(value: object, node: _Node, where: tuple[str | int, ...]) -> None:
    """What msgspec cannot check: finite numbers, and choices that are read when a file is decoded."""
    if isinstance(value, float) and not math.isfinite(value):
        for member in _members(node):
            if isinstance(member.info, mi.FloatType) and member.extra.get("finite"):
                raise _not_allowed(_path_text(where), value, _expected(member))
    live = node.extra.get("choices")
    if isinstance(value, str) and live is not None and value not in tuple(live()):
        raise _not_allowed(_path_text(where), value, _expected(node))
    items: Iterator[tuple[str | int, object]]
    if isinstance(value, dict):
        items = iter(value.items())
    elif isinstance(value, list):
        items = enumerate(value)
    else:
        return
    for token, item in items:
        child = _child(node, token)
        if child is not None:
            _after_decode(item, child, (*where, token))


def decode(data: object, kind: type[T], prefix: tuple[str | int, ...] = ()) -> T:
    """A parsed document (from ``tomllib`` or ``json``) as the declared struct ``kind``.

    Parameters
    ----------
    data : object
        The parsed document.
    kind : type
        A :class:`FileStruct` class.
    prefix : tuple of str or int
        Where ``data`` lies in its file (a table of it: ``("patrol",)``), for the paths of errors.

    Returns
    -------
    kind
        The decoded value (TOML/JSON integers become floats where the field is a number).

    Raises
    ------
    FieldError
        The first unknown key, missing key, wrong type or value out of range, with its path and
        what is allowed.
    """
    try:
        decoded = msgspec.convert(data, kind)
    except msgspec.ValidationError as exc:
        raise _explain(exc, data, kind, prefix) from None
    _after_decode(data, _root(kind), prefix)
    return decoded


# --- documentation --------------------------------------------------------------------------------

@dataclass(frozen=True)
class FieldDoc:
    """One declared field, for references written by hand.

    Attributes
    ----------
    path : str
        Dotted path without indices, e.g. ``"vehicles.plan.max_length"``.
    required : bool
        True when a file must give it.
    default : object
        The default value (None when required or when absent means "not set").
    allowed : str
        What the field allows, as in messages.
    interval : str
        The declared range of a number, e.g. ``"[100, 20000]"`` (empty for other fields).
    choices : tuple
        The values a field of fixed choices allows (empty for other fields).
    description : str
        The declared description (what editors show; a number's unit appended), empty if none.
    unit : str
        The declared unit of a number, e.g. ``"m/s true airspeed"`` (empty for other fields).
    """

    path: str
    required: bool
    default: object
    allowed: str
    interval: str
    choices: tuple[Any, ...]
    description: str = ""
    unit: str = ""


def _bracketed(node: _Node) -> str:
    """A number's declared range as written in references, e.g. ``[100, 20000]`` or ``> 0``."""
    for member in _members(node):
        if isinstance(member.info, (mi.FloatType, mi.IntType)):
            return _interval(member.info).removeprefix("in ")
    return ""


def field_docs(kind: type) -> dict[str, FieldDoc]:
    """Every field of a declared struct and of the tables below it, by dotted path, in declaration order."""
    out: dict[str, FieldDoc] = {}

    def walk(node: _Node, prefix: str) -> None:
        for member in _members(node):  # each alternative of a union (an array of tables or a table)
            walk_member(member, prefix)

    def walk_member(node: _Node, prefix: str) -> None:
        info = node.info
        if isinstance(info, mi.ListType):
            node, info = _node(info.item_type), _node(info.item_type).info
        if not isinstance(info, mi.StructType):
            return
        for f in info.fields:
            child = _node(f.type)
            path = f"{prefix}.{f.encode_name}" if prefix else f.encode_name
            default = None if f.default in (msgspec.NODEFAULT, msgspec.UNSET) else f.default
            described = [m for m in (child, *_members(child)) if m.description]
            units = [m.extra["unit"] for m in (child, *_members(child)) if m.extra.get("unit")]
            out[path] = FieldDoc(path, f.required, default, _expected(child, f.encode_name), _bracketed(child),
                                 _choices(child) or (), described[0].description if described else "",
                                 units[0] if units else "")
            walk(child, path)

    walk(_root(kind), "")
    return out


def schema_text(kind: type, title: str) -> str:
    """The JSON Schema of a declared struct, as written to a ``.schema.json`` file.

    Parameters
    ----------
    kind : type
        A :class:`FileStruct` class; its docstring describes the document.
    title : str
        Shown by editors for the whole document.

    Returns
    -------
    str
        Indented JSON with a final newline; the same declaration always gives the same text.
    """
    document = {"$schema": "http://json-schema.org/draft-07/schema#", "title": title,
                **_ref_siblings_in_all_of(msgspec.json.schema(kind))}
    return json.dumps(document, indent=2, ensure_ascii=False) + "\n"


_ANNOTATIONS = frozenset({"$ref", "$defs", "description", "title", "default", "examples"})


def _ref_siblings_in_all_of(node: Any) -> Any:
    """The schema with every ``$ref`` that has rules beside it (a field's ``oneOf``) moved into an ``allOf``:
    draft 7 ignores the siblings of ``$ref``, so an editor would not check them."""
    if isinstance(node, list):
        return [_ref_siblings_in_all_of(item) for item in node]
    if not isinstance(node, dict):
        return node
    out = {key: _ref_siblings_in_all_of(value) for key, value in node.items()}
    if "$ref" in out and set(out) - _ANNOTATIONS:
        out["allOf"] = [{"$ref": out.pop("$ref")}, *out.get("allOf", [])]
    return out
