"""Shadertoy exports: JSON in, a scene folder out (scene.toml plus one .glsl per pass), and back.

`import_json()` reads the JSON that Shadertoy's API `shaders/ID` returns (or
a browser extension saves: `renderpass` with `inputs`/`outputs`, `Common`,
`Buffer A-D`, `Cubemap A`, `Image`) and writes a folder that renders as on
Shadertoy: buffers are float ping-pong targets run in Shadertoy's order (a
buffer reading itself or a later buffer sees the previous frame), channel
samplers become target filter/wrap/vflip, the keyboard is the 256x3
keyboard target, textures and cube maps are looked up by file name in a
media folder (Shadertoy's media are not ours to ship). Sound passes, sound,
webcam, video and microphone channels are reported as unsupported.

Names from the JSON become file names only through `safe_name()`, which
keeps them inside the output folder. `export_scene()` writes the reverse
for scenes that fit Shadertoy's model and lists what does not fit.
"""

from __future__ import annotations

import json
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..base.errors import SceneError, UsageError
from ..base.paths import display_path, show_as
from ..base.tomlwrite import toml_value
from .model import Scene
from .toml import load_toml_file

__all__ = [
    "ImportResult",
    "import_json",
    "scene_from_json",
    "load_shadertoy_file",
    "safe_name",
    "read_export",
    "fetch_shader",
    "UNSUPPORTED_INPUTS",
]

# Buffer output ids: the API's string ids and the numeric ones of older exports
_BUFFER_IDS = {"4dXGR8": 0, "XsXGR8": 1, "4sXGR8": 2, "XdfGR8": 3, "257": 0, "258": 1, "259": 2, "260": 3}
_CUBE_IDS = {"4dX3Rr", "41"}
_BUFFER_NAMES = ("Buffer A", "Buffer B", "Buffer C", "Buffer D")
UNSUPPORTED_INPUTS = {
    "music": "sound file",
    "musicstream": "SoundCloud stream",
    "mic": "microphone",
    "webcam": "webcam",
    "video": "video",
    "volume": "3D volume texture",
}
_SAFE = re.compile(r"[^a-z0-9_-]+")
_SUFFIX = re.compile(r"\.[A-Za-z0-9]{1,5}")


def safe_name(name: str, fallback: str, taken: set[str] | None = None) -> str:
    """A file stem from untrusted text: lowercase letters, digits, '_' and '-' only, never '.', '/' or empty."""
    stem = _SAFE.sub("_", str(name).lower()).strip("_-")[:48] or fallback
    if taken is not None:
        base, n = stem, 2
        while stem in taken:
            stem = f"{base}_{n}"
            n += 1
        taken.add(stem)
    return stem


@dataclass
class ImportResult:
    folder: Path
    scene_file: Path
    title: str
    passes: list[str] = field(default_factory=list)
    media_needed: list[str] = field(default_factory=list)  # "Image iChannel0: texture 'abc.png'"
    missing_media: list[str] = field(default_factory=list)
    unsupported: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    programs: dict[str, Path] = field(default_factory=dict[str, Any])  # pass name (and "Common") -> the file written

    def report(self) -> str:
        lines = [f"{self.title}: {len(self.passes)} pass(es) ({', '.join(self.passes)}) -> {self.scene_file}"]
        lines += [f"needs media: {m}" for m in self.media_needed]
        if self.missing_media:
            lines.append(f"missing media (channels left black; give --media DIR): {', '.join(self.missing_media)}")
        lines += [f"unsupported: {u}" for u in self.unsupported]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


def read_export(path: Path) -> dict[str, Any]:
    """The shader object of a Shadertoy JSON file: {"Shader": {...}}, [{...}] or {...} with 'renderpass'."""
    shown = str(path)
    try:
        doc = json.loads(Path(path).read_text("utf-8-sig"))
    except OSError as err:
        raise SceneError(f"{shown}: cannot read: {err.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SceneError(f"{shown}: not a Shadertoy JSON export: {err}") from None
    return _shader_object(doc, shown)


def _shader_object(doc: object, shown: str) -> dict[str, Any]:
    if isinstance(doc, dict) and "Error" in doc:
        raise SceneError(f"{shown}: Shadertoy answered with an error: {doc['Error']}")
    if isinstance(doc, dict) and isinstance(doc.get("Shader"), dict):
        doc = doc["Shader"]
    if isinstance(doc, list) and len(doc) == 1:
        doc = doc[0]
    if not isinstance(doc, dict) or not isinstance(doc.get("renderpass"), list) or not doc["renderpass"]:
        raise SceneError(f"{shown}: not a Shadertoy shader export (expected a 'renderpass' list)")
    return doc


def fetch_shader(shader_id: str, key: str) -> dict[str, Any]:
    """The shader through Shadertoy's public API with the user's own key (not exercised by the tests)."""
    import urllib.parse
    import urllib.request

    if not re.fullmatch(r"[A-Za-z0-9]{4,16}", shader_id):
        raise UsageError(f"import {shader_id}: expected a Shadertoy shader id such as 'XsXGR8' or a .json file")
    url = f"https://www.shadertoy.com/api/v1/shaders/{urllib.parse.quote(shader_id)}?key={urllib.parse.quote(key)}"
    try:
        with urllib.request.urlopen(url, timeout=30) as answer:
            doc = json.loads(answer.read().decode("utf-8"))
    except (OSError, ValueError) as err:
        raise UsageError(f"import {shader_id}: cannot fetch from Shadertoy: {err}") from None
    return _shader_object(doc, f"shader {shader_id}")


def _input_type(inp: dict[str, Any]) -> str:
    return str(inp.get("type", inp.get("ctype", ""))).lower()


def _input_src(inp: dict[str, Any]) -> str:
    return str(inp.get("filepath", inp.get("src", "")) or "")


def _buffer_of(inp: dict[str, Any], outputs: dict[str, str]) -> str | None:
    """The pass (by Shadertoy name) an input of type buffer/cubemap reads."""
    ident = str(inp.get("id", ""))
    if ident in outputs:
        return outputs[ident]
    if ident in _BUFFER_IDS:
        return _BUFFER_NAMES[_BUFFER_IDS[ident]]
    if ident in _CUBE_IDS:
        return "Cubemap A"
    m = re.search(r"buffer0?(\d)\.png$", _input_src(inp))
    if m and int(m.group(1)) < 4:
        return _BUFFER_NAMES[int(m.group(1))]
    if re.search(r"cubemap0?0\.png$", _input_src(inp)):
        return "Cubemap A"
    return None


def _flag(sampler: dict[str, Any], key: str, default: bool) -> bool:
    value = sampler.get(key, default)
    return value if isinstance(value, bool) else str(value).lower() == "true"


def import_json(shader: dict[str, Any], out: Path, media: str | Path | None = None) -> ImportResult:
    """Write the scene folder for a Shadertoy shader object into `out` (created if needed)."""
    info = shader.get("info", {}) if isinstance(shader.get("info"), dict) else {}
    title = str(info.get("name", "") or "shadertoy import")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    passes = [p for p in shader["renderpass"] if isinstance(p, dict)]
    result = ImportResult(folder=out, scene_file=out / "scene.toml", title=title)
    media_dir = Path(media) if media else None
    if media_dir is not None and not media_dir.is_dir():
        raise UsageError(f"--media {media}: not a folder")
    common = "\n".join(str(p.get("code", "")) for p in passes if _pass_type(p) == "common")
    if common:
        (out / "common.glsl").write_text(common + "\n", "utf-8")
        result.programs["Common"] = out / "common.glsl"
    if "sound" in {_pass_type(p) for p in passes}:
        result.unsupported.append("the Sound pass (mainSound): audio output is not rendered")
    order = {"buffer": 0, "cubemap": 1, "image": 2}
    runnable = sorted(
        (p for p in passes if _pass_type(p) in order),
        key=lambda p: (order[_pass_type(p)], str(p.get("name", ""))),
    )
    if not any(_pass_type(p) == "image" for p in runnable):
        raise SceneError(f"{title}: the export has no Image pass")
    importer = _Importer(result, media_dir, runnable, _outputs(passes))
    toml_passes = [importer.program(p, bool(common)) for p in runnable]
    importer.buffer_targets()
    lines = _scene_header(info, title)
    for spec in importer.targets.values():
        lines.append("[[targets]]")
        lines += [f"{k} = {toml_value(v)}" for k, v in spec.items()]
        lines.append("")
    lines += [t + "\n" for t in toml_passes]
    result.scene_file.write_text(
        "# imported from a Shadertoy export by `shaderlab import`\n" + "\n".join(lines), "utf-8"
    )
    return result


def _pass_type(p: dict[str, Any]) -> str:
    return str(p.get("type", "")).lower()


def _outputs(passes: list[dict[str, Any]]) -> dict[str, str]:
    """Output id -> the name of the pass that writes it."""
    outputs: dict[str, str] = {}
    for p in passes:
        for o in p.get("outputs", []) or []:
            if isinstance(o, dict) and "id" in o:
                outputs[str(o["id"])] = str(p.get("name", ""))
    return outputs


def _scene_header(info: dict[str, Any], title: str) -> list[str]:
    description = str(info.get("description", "") or "")
    by = f"Shadertoy {info.get('id', '')} by {info.get('username', '?')}".strip()
    return [
        f"title = {toml_value(title)}",
        f"description = {toml_value((description + chr(10) + by).strip())}",
        "size = [640, 360]",
        "alpha = false",
        "",
    ]


def _sampler_settings(inp: dict[str, Any]) -> dict[str, Any]:
    """A channel's sampler as target filter, wrap and vflip (what we cannot do: Shadertoy's default)."""
    sampler = inp.get("sampler", {}) if isinstance(inp.get("sampler"), dict) else {}
    settings = {
        "filter": str(sampler.get("filter", "linear")),
        "wrap": str(sampler.get("wrap", "clamp")),
        "vflip": _flag(sampler, "vflip", True),
    }
    if settings["filter"] not in ("linear", "nearest", "mipmap"):
        settings["filter"] = "linear"
    if settings["wrap"] not in ("clamp", "repeat"):
        settings["wrap"] = "clamp"
    return settings


class _Importer:
    """The passes of one export as programs, [[passes]] and [[targets]]: `target_of` names each
    buffer's and cube pass's target, `targets` collects the target tables, `target_readers` the
    sampler settings of each buffer's first reader."""

    def __init__(
        self, result: ImportResult, media_dir: Path | None, runnable: list[dict[str, Any]], outputs: dict[str, str]
    ):
        self.result = result
        self.out = result.folder
        self.media_dir = media_dir
        self.runnable = runnable
        self.outputs = outputs
        self.taken = {"scene", "common"}
        self.target_of: dict[str, str] = {}
        for p in runnable:
            kind = _pass_type(p)
            if kind != "image":
                self.target_of[str(p.get("name", ""))] = safe_name(
                    p.get("name", ""), kind, set(self.target_of.values())
                )
        self.targets: dict[str, dict[str, Any]] = {}
        self.target_readers: dict[str, dict[str, Any]] = {}

    def program(self, p: dict[str, Any], common: bool) -> str:
        """Write the pass's program; return its [[passes]] table."""
        kind = _pass_type(p)
        pname = str(p.get("name", "") or kind)
        stem = safe_name(pname, "image" if kind == "image" else kind, self.taken)
        header = '#include "common.glsl"\n' if common else ""
        (self.out / f"{stem}.glsl").write_text(header + str(p.get("code", "")) + "\n", "utf-8")
        self.result.programs[pname] = self.out / f"{stem}.glsl"
        self.result.passes.append(pname)
        reads: dict[str, str] = {}
        for inp in p.get("inputs", []) or []:
            if isinstance(inp, dict):
                self._channel(inp, pname, reads)
        pass_lines = ["[[passes]]", f"name = {toml_value(pname)}", 'kind = "fullscreen"', f'program = "{stem}.glsl"']
        if reads:
            pass_lines.append(
                "reads = { " + ", ".join(f"{k} = {toml_value(v)}" for k, v in sorted(reads.items())) + " }"
            )
        if kind != "image":
            pass_lines += [f"writes = {toml_value(self.target_of[pname])}", "clear = false"]
        return "\n".join(pass_lines)

    def _channel(self, inp: dict[str, Any], pname: str, reads: dict[str, str]) -> None:
        """One input of a pass: the target its iChannel reads, into `reads` (or a note why not)."""
        result = self.result
        channel = inp.get("channel", 0)
        if not isinstance(channel, int) or not 0 <= channel <= 3:
            result.notes.append(f"{pname}: input with channel {channel!r} ignored")
            return
        itype = _input_type(inp)
        settings = _sampler_settings(inp)
        where = f"{pname} iChannel{channel}"
        source = _buffer_of(inp, self.outputs)
        if source == "Cubemap A" and source not in self.target_of:  # a cube pass under another name
            source = next((str(q.get("name", "")) for q in self.runnable if _pass_type(q) == "cubemap"), source)
        if itype == "buffer" or (itype == "cubemap" and source in self.target_of):
            if source not in self.target_of:
                result.notes.append(f"{where}: reads a buffer the export does not contain ({source or inp.get('id')})")
                return
            name = self.target_of[source]
        elif itype == "keyboard":
            name = "keyboard"
            self.targets.setdefault(name, {"name": name, "kind": "keyboard"})
        elif itype in ("texture", "cubemap"):
            media_name = self._media(inp, itype, where, settings)
            if media_name is None:
                if itype == "cubemap":  # a black cube, so that a vec3 lookup still compiles
                    self.targets.setdefault("missing_cube", {"name": "missing_cube", "kind": "cube", "size": [1]})
                    reads[f"iChannel{channel}"] = "missing_cube"
                return
            name = media_name
        elif itype in UNSUPPORTED_INPUTS:
            result.unsupported.append(f"{where}: {UNSUPPORTED_INPUTS[itype]} input (left black)")
            if itype == "volume":  # a black 3D texture, so that a vec3 lookup still compiles
                self.targets.setdefault("missing_volume", {"name": "missing_volume", "kind": "3d", "size": [1, 1, 1]})
                reads[f"iChannel{channel}"] = "missing_volume"
            return
        else:
            result.unsupported.append(f"{where}: input type {itype!r} (left black)")
            return
        reads[f"iChannel{channel}"] = name
        if name in self.target_of.values():
            previous = self.target_readers.setdefault(name, settings)
            if previous != settings:
                result.notes.append(
                    f"{where}: sampler {settings} differs from another reader's "
                    f"{previous} of the same buffer; using the first"
                )

    def _media(self, inp: dict[str, Any], itype: str, where: str, settings: dict[str, Any]) -> str | None:
        """A texture or cube map from the media folder, copied into the scene's media/; its target's
        name, or None when its files are not there."""
        result = self.result
        base = Path(_input_src(inp)).name
        files = (
            [base]
            if itype == "texture"
            else [base] + [f"{Path(base).stem}_{i}{Path(base).suffix}" for i in range(1, 6)]
        )
        result.media_needed.append(f"{where}: {itype} {', '.join(repr(f) for f in files)}")
        found = [self.media_dir / f for f in files] if self.media_dir is not None else []
        if not found or not all(f.is_file() for f in found):
            result.missing_media.extend(f for f in files if f not in result.missing_media)
            return None
        media_out = self.out / "media"
        media_out.mkdir(exist_ok=True)
        copied = []
        for f in found:
            suffix = f.suffix.lower() if _SUFFIX.fullmatch(f.suffix) else ""
            dest = safe_name(f.stem, "media") + suffix
            shutil.copyfile(f, media_out / dest)
            copied.append(f"media/{dest}")
        name = safe_name(f"{itype}_{Path(base).stem}", itype)[:40]
        spec = {
            "name": name,
            "kind": "2d" if itype == "texture" else "cube",
            "filter": settings["filter"],
            "wrap": settings["wrap"],
        }
        if itype == "texture":
            spec["file"], spec["vflip"] = copied[0], settings["vflip"]
        else:
            spec["files"] = copied
        self.targets.setdefault(name, spec)
        return name

    def buffer_targets(self) -> None:
        """The targets the buffer and cube passes write: float ping-pong, sampled as their first reader asks."""
        for p in self.runnable:
            kind = _pass_type(p)
            if kind == "image":
                continue
            name = self.target_of[str(p.get("name", ""))]
            s = self.target_readers.get(name, {"filter": "linear", "wrap": "clamp"})
            spec = {
                "name": name,
                "kind": "2d" if kind == "buffer" else "cube",
                "format": "rgba32f" if kind == "buffer" else "rgba16f",
                "filter": s["filter"],
                "wrap": s["wrap"],
                "ping_pong": True,
            }
            if kind == "cubemap":
                spec["size"] = [512]
                self.result.notes.append(
                    f"{p.get('name')}: cube faces are 512x512 (Shadertoy: 1024); edit size in scene.toml"
                )
            self.targets[name] = spec


def scene_from_json(path: Path, media: str | None = None) -> Any:
    """`shaderlab render FILE.json`: import into a temporary folder and load that scene."""
    import atexit

    path = Path(path).resolve()
    try:
        key = (path, path.stat().st_mtime_ns, str(media))
    except OSError:
        key = None
    if key in _imported:
        return _imported[key]
    shader = read_export(path)
    folder = Path(tempfile.mkdtemp(prefix="shaderlab-import-"))
    atexit.register(shutil.rmtree, folder, True)
    result = import_json(shader, folder, media)
    shown = display_path(path)
    show_as(result.scene_file, shown)  # messages name the JSON and its pass, not the temporary files
    for pass_name, program in result.programs.items():
        header = 1 if "Common" in result.programs and pass_name != "Common" else 0  # the #include line
        show_as(program, f"{shown} [{pass_name}]", header)
    for line in result.report().splitlines()[1:]:
        print(line, file=sys.stderr)
    scene = load_toml_file(result.scene_file)
    from dataclasses import replace

    scene = replace(scene, name=Path(path).stem)
    if key is not None:
        _imported[key] = scene
    return scene


_imported: dict[tuple[Path, int, str] | None, Scene] = {}  # one import per JSON file (and version of it) per process


def load_shadertoy_file(path: Path, include_dirs: tuple[str, ...] = (), media: str | None = None) -> Any:
    """The scene reader of a Shadertoy export (.json); include folders do not apply to it."""
    return scene_from_json(path, media)
