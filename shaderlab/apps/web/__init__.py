"""A scene as one self-contained WebGL2 page: the plan as JSON, a JavaScript executor, no network.

The page runs the plan the lab runs. The scene is planned for an OpenGL 4.1 context, which selects
the fragment-kernel path for compute passes (each kernel drawn over its target, a 3D target slice by
slice) and drops the binding and location layouts; each stage is then re-headed as GLSL ES 3.00
(`#version 300 es` and precision qualifiers), its `#line` tags and file table kept so a compile
error in the browser names the original file and line. Targets, bindings, once bakes (`every`,
`camera_moved`), `only_if`, meshes (a file's data in base64, a plane as its size) and images (PNG, float data raw) go into the JSON; the
built-in uniforms are the registry's (`base.uniforms`), computed by the runtime under the same names.
What WebGL2 cannot run (a kernel that is not per-texel: shared memory, atomics, storage buffers,
image loads) is refused at export with the planner's message naming the pass and the feature.

Fixed-step contract: `await window.shaderlab.render({time, frames, width, height})` renders frames
0..frames-1 at `time + i / fps` as `shaderlab render --time T --frames N --size WxH` does, and
`window.shaderlab.readPixels()` returns the screen as RGBA bytes, rows top first.

An open lab's scene as it stands: `export_html(lab.scene, path, size=lab.size, params=lab.params)`.
"""

from __future__ import annotations

import base64
import gzip
import io
import json
import re
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

from ...base.errors import SceneError, UsageError
from ...base.files import atomic_write
from ...base.paths import glsl_dir
from ...base.uniforms import BUILTINS, FIXED_DATE
from ...planning.plan import PassPlan, Plan, TargetSpec, plan
from ...scene.loaders import load_scene
from ...scene.model import FORMATS, MeshPass, MeshSpec, Param, Scene

if TYPE_CHECKING:
    import numpy as np

__all__ = ["export_html", "export_command", "page_html", "page_data", "html_of", "WEB_GL_VERSION", "RUNTIME_BUILTINS"]

WEB_GL_VERSION = 410
"""The OpenGL version a page is planned for: no compute shaders (kernels become fragment passes),
no binding or location layouts, GLSL close enough to ES 3.00 to be re-headed."""

_ES_HEADER = "\n".join(
    (
        "#version 300 es",
        "precision highp float;",
        "precision highp int;",
        "precision highp sampler2D;",
        "precision highp sampler3D;",
        "precision highp samplerCube;",
    )
)
_OFFERS = f"this context offers OpenGL {WEB_GL_VERSION // 100}.{WEB_GL_VERSION // 10 % 10}"
_DESKTOP_VERSION = re.compile(r"\A#version \d+ core\n")
_RUNTIME_NAMES = re.compile(r"^\s*(\w+):\s*\(f(?:,\s*cam)?\)\s*=>", re.M)


RUNTIME_PARTS = ("core", "camera", "targets", "programs", "executor", "page")
"""The runtime's files (runtime/NAME.js), joined in this order into the page's one script."""


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def runtime_js() -> str:
    """The page's JavaScript: the runtime's parts joined."""
    return "".join(_asset(f"runtime/{part}.js") for part in RUNTIME_PARTS)


def _runtime_builtins() -> frozenset[str]:
    """The built-in uniforms the JavaScript runtime computes each frame (its FRAME_VALUES table)."""
    runtime = _asset("runtime/core.js")
    table = runtime[runtime.index("const FRAME_VALUES = {") : runtime.index("};", runtime.index("const FRAME_VALUES"))]
    return frozenset(_RUNTIME_NAMES.findall(table))


RUNTIME_BUILTINS = _runtime_builtins()


def to_es(text: str) -> str:
    """A stage assembled for desktop GLSL as GLSL ES 3.00: the header swapped, lines kept (the
    planner's `#line 1 0` after the header restarts the count)."""
    if not _DESKTOP_VERSION.match(text):
        raise SceneError(f"expected a stage starting with '#version NNN core', found {text.splitlines()[0]!r}")
    return _DESKTOP_VERSION.sub(_ES_HEADER + "\n", text, count=1)


def _shown(path: Path, scene: Scene) -> str:
    """A file's name as the page shows it in an error: from the glsl folder, the scene's, or bare."""
    if path in scene.sources:
        return f"<{path.name}>"
    for root, prefix in ((glsl_dir(), "glsl/"), (scene.path.parent, "")):
        try:
            return prefix + str(path.resolve().relative_to(root.resolve()))
        except (ValueError, OSError):
            continue
    return path.name


def _b64(raw: bytes) -> str:
    return base64.b64encode(raw).decode("ascii")


def _png(array: np.ndarray) -> str:
    from PIL import Image

    mode = {1: "L", 3: "RGB", 4: "RGBA"}[array.shape[-1]]
    buffer = io.BytesIO()
    Image.fromarray(array.reshape(array.shape[0], array.shape[1], -1).squeeze(), mode).save(
        buffer, "PNG", optimize=True
    )
    return _b64(buffer.getvalue())


def _image(array: np.ndarray) -> dict[str, Any]:
    """A texture's texels as the page uploads them: PNG for 8-bit, raw little-endian floats else."""
    import numpy as np

    height, width = array.shape[0], array.shape[1]
    if array.dtype == np.uint8:
        return {"width": width, "height": height, "png": _png(array)}
    return {"width": width, "height": height, "float32": _b64(np.ascontiguousarray(array, "<f4").tobytes())}


def _target(spec: TargetSpec) -> dict[str, Any]:
    t = spec.target
    out: dict[str, Any] = {
        "kind": t.kind,
        "size": list(t.size) if t.size is not None else None,
        "scale": t.scale,
        "format": t.format,
        "filter": t.filter,
        "wrap": t.wrap,
        "ping_pong": t.ping_pong,
    }
    if t.kind == "keyboard":
        out.update(size=[256, 3], format="r8", filter="nearest", wrap="clamp")
    if t.kind == "cube" and (t.file is not None or t.files is not None):
        from ...scene.cubemap import load_cube_faces

        out["faces"] = [_image(face) for face in load_cube_faces(t)]
    elif t.file is not None:
        from ...scene.textures import load_texture

        data = load_texture(t.file, t)
        if t.kind == "3d":
            import numpy as np

            out["size"] = [int(data.shape[2]), int(data.shape[1]), int(data.shape[0])]
            flat = np.ascontiguousarray(data)
            out["volume"] = (
                {"uint8": _b64(flat.tobytes())}
                if flat.dtype == np.uint8
                else {"float32": _b64(flat.astype("<f4").tobytes())}
            )
        else:
            out["image"] = _image(data)
    return out


def _mesh(spec: MeshSpec) -> dict[str, Any]:
    """A mesh file's vertices and triangles (base64); a generated plane as its size and segments
    (the runtime builds it as scene/mesh.py does: a 224x224 plane is 1.6 MB of vertices)."""
    from ...scene.mesh import mesh_for

    if spec.file is None and spec.generator == "plane":
        return {"plane": {"size": list(spec.size), "segments": list(spec.segments)}}
    vertices, triangles = mesh_for(spec)
    return {
        "vertices": _b64(vertices.astype("<f4").tobytes()),
        "indices": _b64(triangles.astype("<u4").tobytes()),
        "count": int(triangles.size),
    }


def _pass(scene: Scene, p: PassPlan) -> dict[str, Any]:
    spec = p.spec
    if p.error is not None:  # the planner names the file, the pass and the feature; the page is no 4.1 context
        raise SceneError(p.error.replace(_OFFERS, "a WebGL2 page runs only what OpenGL 4.1 does (GLSL ES 3.00)"))
    stages = {s.name: to_es(s.text) for s in p.stages}
    files = {s.name: [_shown(f, scene) for f in s.expanded.files] for s in p.stages if s.expanded is not None}
    out: dict[str, Any] = {
        "label": spec.label,
        "kind": spec.kind,
        "fallback": p.fallback,
        "stages": stages,
        "files": files,
        "bindings": [[b.uniform, b.target, b.unit] for b in p.bindings],
        "channels": list(p.channels),
        "units": dict(p.units),
        "black": [list(pair) for pair in p.black_channels],
        "clear": list(p.clear) if isinstance(p.clear, tuple) else p.clear,
        "reads": [t for _, t in spec.reads],
        "writes": list(spec.writes),
        "once": p.once,
        "every": spec.every,
        "camera_moved": spec.camera_moved,
        "only_if": [[name, list(allowed)] for name, allowed in spec.only_if],
    }
    if p.mesh is not None and isinstance(spec, MeshPass):  # a pass plan has a mesh only for a mesh pass
        out["mesh"] = _mesh(p.mesh)
        out["depth"] = spec.depth
        out["cull"] = spec.cull
    return out


def _param(param: Param) -> dict[str, Any]:
    from ...lab.controls import control_kind

    return {
        "name": param.name,
        "type": param.type,
        "components": param.components,
        "default": _jsonable(param.default),
        "range": list(param.range) if param.range is not None else None,
        "doc": param.doc,
        "control": control_kind(param),
        "keys": [[k.time, list(k.value), k.interpolation] for k in param.keys],
    }


def _jsonable(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _camera(scene: Scene) -> dict[str, Any] | None:
    return None if scene.camera is None else scene.camera.as_dict()


def _scene(scene: str | Path | Scene, include_dirs: tuple[str, ...]) -> Scene:
    return scene if isinstance(scene, Scene) else load_scene(str(scene), include_dirs)


def page_data(
    scene: str | Path | Scene,
    *,
    size: tuple[int, int] | None = None,
    params: Mapping[str, Any] | None = None,
    preset: str | None = None,
    defines: Mapping[str, Any] | None = None,
    include_dirs: tuple[str, ...] | list[str] = (),
    title: str | None = None,
) -> dict[str, Any]:
    """What a page needs, as JSON-ready data: the plan at `size` and the scene's controls."""
    include_dirs = tuple(str(d) for d in include_dirs)
    loaded = _scene(scene, include_dirs)
    values = loaded.param_values(preset)
    for name, value in (params or {}).items():
        values[name] = loaded.check_param(name, value)
    the_plan: Plan = plan(
        loaded,
        size,
        defines=tuple((str(k), str(v)) for k, v in (defines or {}).items()),
        include_dirs=include_dirs,
        gl_version=WEB_GL_VERSION,
    )
    missing = {u.name for u in BUILTINS if u.value is not None} - RUNTIME_BUILTINS
    if missing:  # the registry grew a per-frame uniform the runtime does not compute
        raise SceneError(f"the web runtime does not compute the built-in uniform(s) {', '.join(sorted(missing))}")
    return {
        "title": title or loaded.title,
        "description": loaded.description,
        "size": list(the_plan.size),
        "fps": loaded.fps,
        "frames": loaded.frames,
        "alpha": loaded.alpha,
        "stateful": the_plan.stateful,
        "mouse": list(loaded.mouse) if loaded.mouse is not None else None,
        "keys": list(loaded.keys),
        "date": list(FIXED_DATE),
        "camera": _camera(loaded),
        "params": [_param(p) for p in loaded.params.values()],
        "presets": {
            name: {k: _jsonable(v) for k, v in preset_values.items()} for name, preset_values in loaded.presets.items()
        },
        "values": {k: _jsonable(v) for k, v in values.items()},
        "preset": preset,
        "targets": {name: _target(spec) for name, spec in the_plan.targets.items() if name != "screen"},
        "passes": [_pass(loaded, p) for p in the_plan.passes],
        "builtins": sorted(RUNTIME_BUILTINS),
        "formats": {name: list(f) for name, f in FORMATS.items()},
    }


def _packed_json(value: Any) -> str:
    """The data as gzipped JSON in base64 (shader sources shrink about tenfold; base64 never ends
    the <script> element it sits in)."""
    raw = json.dumps(value, separators=(",", ":")).encode("utf-8")
    return base64.b64encode(gzip.compress(raw, compresslevel=9, mtime=0)).decode("ascii")


def page_html(scene: str | Path | Scene, **options: Any) -> str:
    """The page's HTML text (see `page_data` for the options)."""
    return html_of(page_data(scene, **options))


def html_of(data: dict[str, Any]) -> str:
    """The page for `page_data`'s data."""
    import html

    page = _asset("page.html")
    return (
        page.replace("{{title}}", html.escape(data["title"]))
        .replace("{{data}}", _packed_json(data))
        .replace("{{runtime}}", runtime_js().replace("</script", "<\\/script"))
    )


def export_html(scene: str | Path | Scene, path: str | Path, **options: Any) -> Path:
    """Write `scene` as one self-contained WebGL2 page at `path` (.html); returns the path.

    Options: size (w, h), params {name: value}, preset, defines {NAME: value}, include_dirs, title.
    Raises SceneError when a pass cannot run in WebGL2 (naming the pass and the feature).
    """
    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise UsageError(f"{path}: a web page is written to a .html file")
    known = {"size", "params", "preset", "defines", "include_dirs", "title"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise UsageError(f"export_html: unknown option(s) {', '.join(unknown)}; expected: {', '.join(sorted(known))}")
    text = page_html(scene, **options)
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return path


def export_command(scene: str, output: str | Path, **options: Any) -> str:
    """`shaderlab export SCENE -o page.html`: write the page; the line the command prints."""
    path = export_html(scene, output, **options)
    return f"wrote {path} ({path.stat().st_size / 1024:.0f} KB, one self-contained WebGL2 page)"
