"""Presets saved beside a scene (`NAME.presets.toml`): read with the scene, written by `live`."""

from __future__ import annotations

import re
import tomllib
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping

from ..base.errors import SceneError
from ..base.files import atomic_write
from ..base.paths import display_path
from ..base.tomlwrite import toml_value
from .model import Scene
from .table import Table, parse_toml, read_scene_text

__all__ = ["presets_path", "save_preset", "with_saved_presets"]


def presets_path(scene_path: Path) -> Path:
    """Where `live`'s "save as preset" writes: `NAME.presets.toml` beside the scene file."""
    return Path(scene_path).with_suffix(".presets.toml")


def save_preset(scene: Scene, name: str, values: Mapping[str, Any]) -> Path:
    """Write preset `name` (the values that differ from the defaults) into the scene's presets file,
    keeping the other presets there; never touches the scene file. Returns the file's path."""
    if not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise SceneError(f"preset name '{name}': use letters, digits, '_' and '-'")
    path = presets_path(scene.path)
    existing: dict[str, Any] = {}
    if path.is_file():
        try:
            existing = dict(tomllib.loads(path.read_text()).get("presets", {}))
        except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
            raise SceneError(f"{display_path(path)}: cannot read the presets file ({err})") from None
    defaults = scene.param_values()
    existing[name] = {
        k: values[k] for k, p in scene.params.items() if k in values and p.format(values[k]) != p.format(defaults[k])
    }
    lines = [f"# Presets of {scene.path.name} saved by `shaderlab live` (loaded beside the scene's own)."]
    for pname, table in existing.items():
        lines += ["", f"[presets.{pname}]"]
        lines += [f"{k} = {toml_value(v)}" for k, v in table.items()]
    text = "\n".join(lines) + "\n"
    try:
        atomic_write(path, lambda tmp: tmp.write_text(text))
    except OSError as err:
        raise SceneError(f"cannot write {display_path(path)}: {err.strerror or err}") from None
    return path


def with_saved_presets(scene: Scene) -> Scene:
    """The scene with the presets of its presets file added (a saved preset wins over one of the same
    name in the scene); the file is one of the scene's files, so an edit of it is hot-reloaded."""
    path = presets_path(scene.path)
    if not path.is_file():
        return scene
    shown = display_path(path)
    doc = parse_toml(read_scene_text(path, shown), shown)
    top = Table(doc, shown, ("presets",))
    presets = dict(scene.presets)
    for pname, body in Table(top.get("presets", dict, {}), f"{shown} [presets]", None).data.items():
        where = f"{shown} [presets.{pname}]"
        table = Table(body, where, tuple(scene.params))
        presets[pname] = {k: scene.params[k].coerce(v, f"{where} {k}") for k, v in table.data.items()}
    return replace(scene, presets=presets, presets_file=path)
