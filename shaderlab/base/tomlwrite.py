"""TOML values written by shaderlab (presets, imported scenes, recorded sessions): one writer.

The standard library reads TOML but does not write it; these files hold only numbers, booleans,
strings, arrays and inline tables, which this writes in the form `tomllib` reads back unchanged.
"""

from __future__ import annotations

import json
from typing import Any

__all__ = ["toml_value"]


def toml_value(value: Any) -> str:
    """`value` as a TOML value: bool, int, float, str, list/tuple (array), dict (inline table)."""
    if hasattr(value, "item") and not isinstance(value, (list, tuple, dict, str)):  # a numpy scalar
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in value.items()) + " }"
    return json.dumps(str(value), ensure_ascii=False)  # a JSON string is a TOML basic string
