"""TOML tables that remember where they came from: typed getters whose errors name the file and key."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

from ..base.errors import SceneError, closest
from ..base.uniforms import is_reserved
from .model import NAME


class Table:
    """A TOML table plus where it came from, for messages."""

    def __init__(self, data: Any, where: str, allowed: tuple[str, ...] | None):
        self.where = where
        if not isinstance(data, dict):
            raise SceneError(f"{where}: expected a table, found {kind_name(data)}")
        self.data = data
        if allowed is not None:
            for key in data:
                if key not in allowed:
                    raise SceneError(
                        f"{where}: unknown key '{key}'{closest(key, allowed)}; expected one of: {', '.join(allowed)}"
                    )

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, kind: type | tuple[type, ...], default: Any = None, *, required: bool = False) -> Any:
        if key not in self.data:
            if required:
                raise SceneError(f"{self.where}: missing required key '{key}'")
            return default
        value = self.data[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        ok = isinstance(value, kinds) and not (isinstance(value, bool) and bool not in kinds)
        if not ok:
            expected = " or ".join(_type_name(k) for k in kinds)
            raise SceneError(f"{self.where}: key '{key}' expected {expected}, found {kind_name(value)} {value!r}")
        return value

    def number(self, key: str, default: float, *, positive: bool = False, whole: bool = False) -> float:
        value = self.get(key, (int, float), default)
        if isinstance(value, float) and not math.isfinite(value):
            raise SceneError(f"{self.where}: key '{key}' must be finite, found {value!r}")
        if whole and float(value) != int(value):
            raise SceneError(f"{self.where}: key '{key}' expected a whole number, found {value!r}")
        if positive and value <= 0:
            raise SceneError(f"{self.where}: key '{key}' must be greater than 0, found {value!r}")
        return int(value) if whole else float(value)

    def choice(self, key: str, choices: tuple[str, ...], default: str) -> str:
        value: str = self.get(key, str, default)
        if value not in choices:
            raise SceneError(
                f"{self.where}: {key} '{value}' is not valid{closest(value, choices)}; expected one of: {', '.join(choices)}"
            )
        return value

    def vector(
        self,
        key: str,
        n: int,
        default: Any = None,
        *,
        whole: bool = False,
        positive: bool = False,
        lengths: tuple[int, ...] | None = None,
    ) -> Any:
        """The key's list of numbers as a tuple (ints when `whole`), or `default` when it is absent; typed
        Any because its length (`n` or one of `lengths`) is known only when the scene is read."""
        value = self.get(key, list, None)
        if value is None:
            return default
        lengths = lengths or (n,)
        if len(value) not in lengths or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            want = " or ".join(str(k) for k in lengths)
            raise SceneError(f"{self.where}: key '{key}' expected a list of {want} numbers, found {value!r}")
        for v in value:
            if not math.isfinite(v):
                raise SceneError(f"{self.where}: key '{key}' must be finite, found {value!r}")
            if whole and float(v) != int(v):
                raise SceneError(f"{self.where}: key '{key}' expected whole numbers, found {value!r}")
            if positive and v <= 0:
                raise SceneError(f"{self.where}: key '{key}' expected numbers greater than 0, found {value!r}")
        return tuple(int(v) for v in value) if whole else tuple(float(v) for v in value)


def _type_name(kind: type) -> str:
    return {
        str: "a string",
        int: "an integer",
        float: "a number",
        bool: "true or false",
        list: "a list",
        dict: "a table",
    }.get(kind, kind.__name__)


def kind_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    return {str: "a string", int: "an integer", float: "a number", list: "a list", dict: "a table"}.get(
        type(value), type(value).__name__
    )


def identifier(name: str, where: str, what: str) -> str:
    if not NAME.match(name):
        raise SceneError(f"{where}: {what} '{name}' is not a valid GLSL identifier (letters, digits, _)")
    if is_reserved(name):
        raise SceneError(
            f"{where}: {what} '{name}' clashes with a built-in name (see docs/scene-format.md, 'Uniforms'); rename it"
        )
    return name


def read_scene_text(path: Path, shown: str) -> str:
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise SceneError(f"{shown}: cannot read scene file: {err.strerror}") from None
    try:
        return raw.decode("utf-8-sig")  # a byte-order mark (Windows editors) is not part of the text
    except UnicodeDecodeError:
        raise SceneError(f"{shown}: scene file is not UTF-8 text") from None


def parse_toml(text: str, shown: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = str(err)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        if m:
            raise SceneError(
                f"{shown}:{m.group(1)}: invalid TOML: {msg[: m.start()].strip()} (column {m.group(2)})"
            ) from None
        raise SceneError(f"{shown}: invalid TOML: {msg}") from None
