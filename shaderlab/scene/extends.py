"""A scene's `extends`: the base scene's document merged under the child's (the rules are in
docs/scene-format.md, 'extends'), its relative file names anchored to the base's folder."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..base.errors import SceneError, closest
from ..base.paths import display_path, join_file, looks_like_path, scenes_dir
from .loaders import list_scenes
from .table import parse_toml, read_scene_text

_FILE_KEYS = {"passes": ("program", "vertex", "fragment"), "targets": ("file",)}
_MERGE_KEYS = ("remove", "replaces")


def merged_document(
    text: str, path: Path, shown: str, include_dirs: tuple[str, ...], chain: tuple[Path, ...]
) -> tuple[dict[str, Any], tuple[Path, ...]]:
    """The TOML document of a scene with its `extends` chain merged in; and the base files, nearest first."""
    doc = parse_toml(text, shown)
    if "extends" not in doc:
        return doc, ()
    ref = doc["extends"]
    if not isinstance(ref, str) or not ref.strip():
        raise SceneError(f"{shown}: key 'extends' expected a scene name or a path, found {ref!r}")
    candidate = Path(join_file(path.parent, ref)) if looks_like_path(ref) else scenes_dir() / f"{ref}.toml"
    if not candidate.is_file():
        names = [p.stem for p in list_scenes()]
        raise SceneError(
            f"{shown}: extends '{ref}': no such scene{closest(ref, names)} "
            f"(a name from `shaderlab list` or a .toml path relative to this file)"
        )
    base_path = candidate.resolve()
    if base_path in chain + (path,):
        cycle = " -> ".join(display_path(p) for p in chain + (path, base_path))
        raise SceneError(f"{shown}: extends cycle: {cycle}")
    base_shown = display_path(base_path)
    base_doc, base_bases = merged_document(
        read_scene_text(base_path, base_shown), base_path, base_shown, include_dirs, chain + (path,)
    )
    _anchor_files(base_doc, base_path.parent)
    return _merge(base_doc, doc, shown), (base_path, *base_bases)


def _anchor_files(doc: dict[str, Any], base_dir: Path) -> None:
    """Make the base scene's relative file names absolute, so they mean the same from the child."""
    for section, keys in _FILE_KEYS.items():
        for entry in doc.get(section, []) if isinstance(doc.get(section), list) else []:
            if not isinstance(entry, dict):
                continue
            for key in keys:
                value = entry.get(key)
                if isinstance(value, str) and Path(join_file(base_dir, value)).is_file():
                    entry[key] = str(Path(join_file(base_dir, value)).resolve())
            mesh = entry.get("mesh")
            if isinstance(mesh, dict) and isinstance(mesh.get("file"), str):
                mesh_path = Path(join_file(base_dir, mesh["file"]))
                if mesh_path.is_file():
                    mesh["file"] = str(mesh_path.resolve())


def _merge(base: dict[str, Any], child: dict[str, Any], shown: str) -> dict[str, Any]:
    """The child document over its base (the rules are in docs/scene-format.md, 'extends')."""
    out = dict(base)
    for key, value in child.items():
        if key == "extends":
            continue
        old = base.get(key)
        if key in ("camera",) and isinstance(value, dict) and isinstance(old, dict):
            out[key] = {**old, **value}
        elif key == "params" and isinstance(value, dict) and isinstance(old, dict):
            merged = dict(old)
            for name, body in value.items():
                prev = old.get(name)
                merged[name] = {**prev, **body} if isinstance(prev, dict) and isinstance(body, dict) else body
            out[key] = merged
        elif key == "presets" and isinstance(value, dict) and isinstance(old, dict):
            out[key] = {**old, **value}
        elif key in ("targets", "passes") and isinstance(value, list) and isinstance(old, list):
            out[key] = _merge_list(old, value, key, shown)
        else:
            out[key] = value
    return out


def _merge_list(base: list[Any], child: list[Any], key: str, shown: str) -> list[Any]:
    """Entries matched by `name`: same name merges keys in place, `replaces = NAME` takes that entry's
    place, `remove = true` drops it; any other entry is appended."""
    out = list(base)

    def position(name: Any, i: int, what: str) -> int:
        names = [e.get("name") for e in out if isinstance(e, dict)]
        for k, e in enumerate(out):
            if isinstance(e, dict) and e.get("name") == name:
                return k
        raise SceneError(
            f"{shown} [[{key}]] #{i + 1}: {what} '{name}', but the base scene has no such entry"
            f"{closest(str(name), [str(n) for n in names if n])}; its entries: "
            f"{', '.join(str(n) for n in names if n) or '(none named)'}"
        )

    for i, entry in enumerate(child):
        if not isinstance(entry, dict):
            out.append(entry)
            continue
        if entry.get("remove") is True:
            del out[position(entry.get("name"), i, "remove = true names")]
        elif "replaces" in entry:
            at = position(entry["replaces"], i, "replaces")
            out[at] = {k: v for k, v in entry.items() if k != "replaces"}
        elif any(isinstance(e, dict) and e.get("name") == entry.get("name") for e in out) and "name" in entry:
            at = position(entry["name"], i, "name")
            out[at] = {**out[at], **entry}
        else:
            out.append(entry)
    for entry in out:
        if isinstance(entry, dict) and entry.get("remove") is False:
            entry.pop("remove")
    return out
