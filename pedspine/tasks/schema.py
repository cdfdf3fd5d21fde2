"""A small JSON Schema checker for task files: errors name the file, the key and what is
expected.

It reads the subset of JSON Schema (2020-12) that ``tables/tasks/schema.json`` uses: ``type``,
``enum``, ``required``, ``properties``, ``additionalProperties`` (false or a schema), ``items``,
``minItems``, ``maxItems``, ``minimum``, ``exclusiveMinimum`` and local ``$ref``
(``#/$defs/NAME``). Anything else in a schema is an error of the schema, not of the task.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

from ..data import tables_dir
from ..exceptions import TaskFileError

KNOWN = {
    "$schema", "$id", "title", "description", "type", "enum", "required", "properties",
    "additionalProperties", "items", "minItems", "maxItems", "minimum", "exclusiveMinimum",
    "$ref", "$defs",
}  # fmt: skip
TYPES = {
    "object": (dict,),
    "array": (list,),
    "string": (str,),
    "boolean": (bool,),
    "integer": (int,),
    "number": (int, float),
}


@cache
def task_schema() -> dict:
    """``tables/tasks/schema.json``."""
    return json.loads((tables_dir() / "tasks" / "schema.json").read_text(encoding="utf-8"))


def _is(value: object, type_name: str) -> bool:
    if isinstance(value, bool) and type_name in ("integer", "number"):
        return False
    return isinstance(value, TYPES[type_name])


def _key(parent: str, child: str | int) -> str:
    if isinstance(child, int):
        return f"{parent}[{child}]"
    return f"{parent}.{child}" if parent else child


def _check_object(value: dict, schema: dict, root: dict, path: Path, key: str) -> None:
    properties = schema.get("properties", {})
    for name in schema.get("required", ()):
        if name not in value:
            raise TaskFileError(path, _key(key, name), f"a value ({_describe(properties[name])})")
    extra = schema.get("additionalProperties", True)
    for name, item in value.items():
        if name in properties:
            check(item, properties[name], root, path, _key(key, name))
        elif extra is False:
            allowed = ", ".join(properties)
            raise TaskFileError(path, _key(key, name), f"one of the keys {allowed}", name)
        elif isinstance(extra, dict):
            check(item, extra, root, path, _key(key, name))


def _describe(schema: dict) -> str:
    if "enum" in schema:
        return "one of " + ", ".join(repr(v) for v in schema["enum"])
    text = schema.get("type", "a value")
    return f"{text}: {schema['description']}" if "description" in schema else text


def _check_scalar(value: object, schema: dict, path: Path, key: str) -> None:
    if "enum" in schema and value not in schema["enum"]:
        raise TaskFileError(path, key, _describe(schema), value)
    if "minimum" in schema and value < schema["minimum"]:  # type: ignore[operator]
        raise TaskFileError(path, key, f"a number >= {schema['minimum']}", value)
    if "exclusiveMinimum" in schema and value <= schema["exclusiveMinimum"]:  # type: ignore[operator]
        raise TaskFileError(path, key, f"a number > {schema['exclusiveMinimum']}", value)


def check(value: object, schema: dict, root: dict, path: Path, key: str = "") -> None:
    """Raise :class:`TaskFileError` at the first place ``value`` does not match ``schema``."""
    unknown = set(schema) - KNOWN
    if unknown:
        raise TaskFileError(
            "tables/tasks/schema.json", key, f"known schema keywords, not {unknown}"
        )
    if "$ref" in schema:
        name = schema["$ref"].removeprefix("#/$defs/")
        check(value, root["$defs"][name], root, path, key)
        return
    type_name = schema.get("type")
    if type_name is not None and not _is(value, type_name):
        raise TaskFileError(path, key, _describe(schema), value)
    if isinstance(value, dict):
        _check_object(value, schema, root, path, key)
    elif isinstance(value, list):
        n = len(value)
        if n < schema.get("minItems", 0) or n > schema.get("maxItems", n):
            lo, hi = schema.get("minItems", 0), schema.get("maxItems", "any")
            raise TaskFileError(path, key, f"a list of {lo} to {hi} items", value)
        for i, item in enumerate(value):
            check(item, schema.get("items", {}), root, path, _key(key, i))
    else:
        _check_scalar(value, schema, path, key)


def validate_task_data(data: dict, path: Path) -> None:
    """Check a parsed task file against ``tables/tasks/schema.json``."""
    root = task_schema()
    check(data, root, root, path)
