"""The JSON Schema of ``manifest.json`` (``manifests/manifest.schema.json``) and a checker for it.

The checker implements exactly the JSON Schema (draft 2020-12) keywords that schema uses, so the
core install needs no ``jsonschema`` package; any other JSON Schema tool can apply the same file.
A schema keyword the checker does not implement raises :class:`UnsupportedSchema` before anything
is checked, so the file and the checker cannot drift apart silently.

    problems = check_manifest(json.loads(path.read_text()))
    # ["shards[2].sha256: 'xyz' does not match ^[0-9a-f]{64}$", ...]; [] when it conforms
"""
from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterator
from importlib import resources
from typing import Any

SCHEMA_FILE = "manifest.schema.json"
ANNOTATIONS = frozenset({"$schema", "$id", "$comment", "title", "description", "default", "examples"})
SCHEMA_MAPS = frozenset({"properties", "$defs"})  # keywords whose value maps names to subschemas
SCHEMA_ONE = frozenset({"additionalProperties", "items", "propertyNames"})  # value: one subschema
SCHEMA_LISTS = frozenset({"prefixItems"})  # value: a list of subschemas
IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
DEFS_REF = "#/$defs/"

Where = tuple[str | int, ...]
Problem = tuple[Where, str]


class UnsupportedSchema(RuntimeError):
    """The schema uses a keyword (or a ``$ref``) this checker does not implement: a bug in the
    package's schema or checker, never in the checked file."""


def load_schema() -> dict:
    """The manifest schema, read from the package data (``manifests/manifest.schema.json``)."""
    return json.loads(resources.files("manifests").joinpath(SCHEMA_FILE).read_text(encoding="utf-8"))


def json_path(where: Where) -> str:
    """``where`` as ``shards[2].sha256``: ``$`` for the top level, ``['0-25']`` for odd names."""
    text = ""
    for part in where:
        if isinstance(part, int):
            text += f"[{part}]"
        elif IDENTIFIER.fullmatch(part):
            text += f".{part}" if text else part
        else:
            text += f"[{part!r}]"
    return text or "$"


def check_manifest(manifest: Any, schema: dict | None = None) -> list[str]:
    """Every way ``manifest`` (parsed JSON) breaks ``schema`` (the manifest schema by default),
    as ``"json.path: problem"`` lines; [] when it conforms."""
    source = SCHEMA_FILE if schema is None else "the given schema"
    schema = load_schema() if schema is None else schema
    unsupported = unsupported_keywords(schema)
    if unsupported:
        raise UnsupportedSchema(f"{source}: manifests.schema does not implement "
                                f"{', '.join(unsupported)}")
    return [f"{json_path(where)}: {text}" for where, text in _Checker(schema).check(schema, manifest, ())]


def unsupported_keywords(schema: Any) -> list[str]:
    """Where (JSON paths in ``schema``) it uses a keyword, a ``$ref`` or a subschema the checker
    cannot apply; [] when the checker implements all of it."""
    return [f"{json_path(where)}{note}" for where, note in _walk(schema, (), schema)]


def _walk(schema: Any, where: Where, root: Any) -> Iterator[Problem]:
    """The unsupported parts of subschema ``schema`` found at ``where`` in ``root``."""
    if isinstance(schema, bool):
        return
    if not isinstance(schema, dict):
        yield where, " (not a schema)"
        return
    for keyword, value in schema.items():
        here = where + (keyword,)
        if keyword not in ANNOTATIONS and keyword != "$defs" and keyword not in RULES:
            yield here, " (unknown keyword)"
        elif keyword in SCHEMA_MAPS:
            for name, sub in value.items():
                yield from _walk(sub, here + (name,), root)
        elif keyword in SCHEMA_ONE:
            yield from _walk(value, here, root)
        elif keyword in SCHEMA_LISTS:
            for i, sub in enumerate(value):
                yield from _walk(sub, here + (i,), root)
        elif keyword == "$ref" and _definition(root, value) is None:
            yield here, f" ({value!r} resolves to no {DEFS_REF}... entry)"
        elif keyword == "type" and not set([value] if isinstance(value, str) else value) <= TYPES.keys():
            yield here, f" (unknown type in {value!r})"


def _definition(root: Any, ref: Any) -> Any:
    """The subschema ``ref`` (``#/$defs/NAME``) names in ``root``, or None."""
    if not isinstance(ref, str) or not ref.startswith(DEFS_REF) or not isinstance(root, dict):
        return None
    return root.get("$defs", {}).get(ref[len(DEFS_REF):])


def _short(value: Any) -> str:
    """``repr`` of a checked value, cut to one readable length."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _canonical(value: Any) -> Any:
    """A hashable form of a JSON value under JSON equality (1 == 1.0, but true != 1)."""
    if isinstance(value, bool) or value is None:
        return ("literal", value)
    if isinstance(value, (int, float)):
        return ("number", value)
    if isinstance(value, list):
        return ("array", tuple(_canonical(v) for v in value))
    if isinstance(value, dict):
        return ("object", frozenset((k, _canonical(v)) for k, v in value.items()))
    return ("string", value)


def _is_number(value: Any) -> bool:
    """A JSON number (Python's bool is an int, JSON's is not)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


TYPES: dict[str, Callable[[Any], bool]] = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "number": _is_number,
    "integer": lambda v: _is_number(v) and (isinstance(v, int) or v.is_integer()),
}


class _Checker:
    """Applies subschemas of one root schema (the root resolves ``$ref``)."""

    def __init__(self, root: dict):
        self.root = root

    def check(self, schema: Any, value: Any, where: Where) -> Iterator[Problem]:
        """The problems of ``value`` (found at ``where``) against subschema ``schema``."""
        if schema is False:
            yield where, "nothing is allowed here"
        if isinstance(schema, dict):
            for keyword, arg in schema.items():
                rule = RULES.get(keyword)
                if rule is not None:
                    yield from rule(self, schema, arg, value, where)


Rule = Callable[[_Checker, dict, Any, Any, Where], Iterator[Problem]]


def _type(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``type``: one name or a list of names."""
    names = [arg] if isinstance(arg, str) else list(arg)
    if not any(TYPES[name](value) for name in names):
        yield where, f"{_short(value)} is not of type {' or '.join(map(repr, names))}"


def _required(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``required``: reported at the missing property's own path."""
    if isinstance(value, dict):
        for name in arg:
            if name not in value:
                yield where + (name,), "required property missing"


def _properties(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``properties``: each present property against its subschema."""
    if isinstance(value, dict):
        for name, sub in arg.items():
            if name in value:
                yield from c.check(sub, value[name], where + (name,))


def _additional(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``additionalProperties``: properties ``properties`` does not name."""
    if not isinstance(value, dict):
        return
    known = schema.get("properties", {})
    for name in value:
        if name in known:
            continue
        if arg is False:
            yield where + (name,), f"unknown property (allowed: {', '.join(known) or 'none'})"
        else:
            yield from c.check(arg, value[name], where + (name,))


def _property_names(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``propertyNames``: every property name against a string subschema."""
    if isinstance(value, dict):
        for name in value:
            for at, text in c.check(arg, name, where + (name,)):
                yield at, f"property name {text}"


def _items(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``items``: the items after those ``prefixItems`` covers."""
    if isinstance(value, list):
        for i in range(len(schema.get("prefixItems", [])), len(value)):
            yield from c.check(arg, value[i], where + (i,))


def _prefix_items(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``prefixItems``: the first items, one subschema each."""
    if isinstance(value, list):
        for i, (sub, item) in enumerate(zip(arg, value)):
            yield from c.check(sub, item, where + (i,))


def _enum(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``enum``: one of the listed values (JSON equality)."""
    if _canonical(value) not in {_canonical(v) for v in arg}:
        yield where, f"{_short(value)} is not one of {', '.join(map(repr, arg))}"


def _const(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``const``: exactly this value (JSON equality)."""
    if _canonical(value) != _canonical(arg):
        yield where, f"{_short(value)} is not {arg!r}"


def _minimum(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``minimum``: numbers only."""
    if _is_number(value) and value < arg:
        yield where, f"{value!r} is less than the minimum of {arg!r}"


def _maximum(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``maximum``: numbers only."""
    if _is_number(value) and value > arg:
        yield where, f"{value!r} is more than the maximum of {arg!r}"


def _pattern(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``pattern``: strings only, matched anywhere unless anchored (as JSON Schema says)."""
    if isinstance(value, str) and not re.search(arg, value):
        yield where, f"{_short(value)} does not match {arg}"


def _min_items(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``minItems``: arrays only."""
    if isinstance(value, list) and len(value) < arg:
        yield where, f"{len(value)} items, fewer than the {arg} required"


def _max_items(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``maxItems``: arrays only."""
    if isinstance(value, list) and len(value) > arg:
        yield where, f"{len(value)} items, more than the {arg} allowed"


def _unique_items(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``uniqueItems``: reported at each repeat, naming the first occurrence."""
    if not (arg and isinstance(value, list)):
        return
    first: dict[Any, int] = {}
    for i, item in enumerate(value):
        seen = first.setdefault(_canonical(item), i)
        if seen != i:
            yield where + (i,), f"{_short(item)} repeats item [{seen}]"


def _ref(c: _Checker, schema: dict, arg: Any, value: Any, where: Where) -> Iterator[Problem]:
    """``$ref``: a ``#/$defs/NAME`` entry of the root schema."""
    yield from c.check(_definition(c.root, arg), value, where)


RULES: dict[str, Rule] = {
    "type": _type, "required": _required, "properties": _properties,
    "additionalProperties": _additional, "propertyNames": _property_names, "items": _items,
    "prefixItems": _prefix_items, "enum": _enum, "const": _const, "minimum": _minimum,
    "maximum": _maximum, "pattern": _pattern, "minItems": _min_items, "maxItems": _max_items,
    "uniqueItems": _unique_items, "$ref": _ref,
}
