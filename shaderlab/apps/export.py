"""`shaderlab export`: a scene as a Shadertoy JSON export (one pass per buffer, parameters as constants)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, cast

from ..scene.model import FullscreenPass, Param, Pass, Scene
from ..scene.shadertoy import _BUFFER_NAMES, safe_name

_OUT_IDS = ("4dXGR8", "XsXGR8", "4sXGR8", "XdfGR8")
IMAGE_ID = "4dfGRr"  # Shadertoy's output id of the Image pass
_FEATURES = (
    (r"\bmainSound\s*\(", "mainSound (Shadertoy sound output) is not supported: no sound is rendered"),
    (r"\bmainVR\s*\(", "mainVR (Shadertoy VR rendering) is not supported: mainImage is used"),
    (r"\bu_scene(?:Depth)?\b", "glslViewer's u_scene / u_sceneDepth (a rendered 3D scene) are not supported"),
    (r"\bu_cubeMap\b|\bu_SH\b", "glslViewer environment maps (u_cubeMap, u_SH) are not supported"),
    (
        r"\bMODEL_VERTEX\w*|\bu_modelViewProjectionMatrix\b|\ba_position\b",
        "glslViewer 3D model shaders (vertex attributes, model matrices) are not supported",
    ),
    (r"#\s*pragma\s+glslify", "glslify imports (#pragma glslify) are not supported"),
    (r"\bPOSTPROCESSING\b", "glslViewer's POSTPROCESSING pass is not supported"),
)


def unsupported_features(scene: Scene) -> list[str]:
    """What a scene's programs use that shaderlab does not do, one line each, for `shaderlab check`."""
    from ..base.paths import display_path
    from ..scene.channels import channel_slots, is_inferred_cube
    from ..source.preprocess import strip_comments

    found = []
    for p in scene.passes:
        for source in p.sources:
            try:
                code = strip_comments(source.read_text("utf-8"))
            except (OSError, UnicodeDecodeError):
                continue
            shown = display_path(source)
            for pattern, text in _FEATURES:
                if re.search(pattern, code) and f"{shown}: {text}" not in found:
                    found.append(f"{shown}: {text}")
            camera = [n for n in _CAMERA_NAMES if re.search(rf"\b{n}\b", code)]
            if camera and scene.camera is None:
                found.append(
                    f"{shown}: {', '.join(camera)}: shaderlab's camera uniforms, but this scene has no camera, so "
                    "they read 0 (Shadertoy does not have them at all; `shaderlab export` bakes a scene's camera)"
                )
            if p.kind == "fullscreen":
                slots = channel_slots(p)
                for i in range(4):
                    if not re.search(rf"\biChannel{i}\b", code):
                        continue
                    if slots[i] is None:
                        found.append(
                            f"{shown}: iChannel{i} is used but nothing is bound to it (it samples black); "
                            f"give --texture iChannel{i}=FILE"
                        )
                    elif scene.shadertoy and is_inferred_cube(scene.targets[cast(str, slots[i])]):
                        found.append(
                            f"{shown}: iChannel{i} is sampled with a vec3, so it is a cube map, black until "
                            f"given one: --cubemap iChannel{i}=CROSS.png or six faces"
                        )
    return found


_CAMERA_NAMES = ("uCameraPos", "uCameraFov", "uView", "uProjection", "uInvViewProjection")
# what shaderlab gives a program that Shadertoy does not, in Shadertoy's terms
_SHADERTOY_TERMS = {
    "vUV": "(gl_FragCoord.xy / iResolution.xy)",
    "uFragCoordOffset": "vec2(0.0)",
    "iGlobalTime": "iTime",
    "u_resolution": "iResolution.xy",
    "u_time": "iTime",
    "u_delta": "iTimeDelta",
    "u_frame": "iFrame",
    "u_date": "iDate",
    "u_mouse": "iMouse.xy",
}
_CAMERA_GLSL = """// the scene's camera at time 0, as constants: Shadertoy has no camera uniforms
const vec3 shaderlab_eye = {eye};
const vec3 shaderlab_target = {target};
const vec3 shaderlab_up = {up};
const float shaderlab_fov = {fov};  // vertical, degrees
const float shaderlab_near = {near};
const float shaderlab_far = {far};
vec3 shaderlab_forward() {{ return normalize(shaderlab_target - shaderlab_eye); }}
vec3 shaderlab_side() {{ return normalize(cross(shaderlab_forward(), shaderlab_up)); }}
mat4 shaderlab_view() {{
    vec3 f = shaderlab_forward(), s = shaderlab_side(), u = cross(s, f);
    return mat4(s.x, u.x, -f.x, 0.0, s.y, u.y, -f.y, 0.0, s.z, u.z, -f.z, 0.0,
                -dot(s, shaderlab_eye), -dot(u, shaderlab_eye), dot(f, shaderlab_eye), 1.0);
}}
vec4 shaderlab_lens() {{  // the projection's x and y scales and its depth terms, for this canvas
    float y = 1.0 / tan(radians(shaderlab_fov) * 0.5);
    float n = shaderlab_near, r = shaderlab_far;
    return vec4(y * iResolution.y / iResolution.x, y, (r + n) / (n - r), 2.0 * r * n / (n - r));
}}
mat4 shaderlab_projection() {{
    vec4 l = shaderlab_lens();
    return mat4(l.x, 0.0, 0.0, 0.0, 0.0, l.y, 0.0, 0.0, 0.0, 0.0, l.z, -1.0, 0.0, 0.0, l.w, 0.0);
}}
mat4 shaderlab_inverse_view_projection() {{  // both inverses in closed form: exact in float
    vec4 l = shaderlab_lens();
    vec3 f = shaderlab_forward(), s = shaderlab_side(), u = cross(s, f);
    mat4 inverse_view = mat4(vec4(s, 0.0), vec4(u, 0.0), vec4(-f, 0.0), vec4(shaderlab_eye, 1.0));
    mat4 inverse_projection = mat4(1.0 / l.x, 0.0, 0.0, 0.0, 0.0, 1.0 / l.y, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0 / l.w,
                                   0.0, 0.0, -1.0, l.z / l.w);
    return inverse_view * inverse_projection;
}}
#define uCameraPos shaderlab_eye
#define uCameraFov shaderlab_fov
#define uView shaderlab_view()
#define uProjection shaderlab_projection()
#define uInvViewProjection shaderlab_inverse_view_projection()
"""


def _vec3(v: tuple[float, float, float]) -> str:
    return f"vec3({', '.join(repr(float(x)) for x in v)})"


def shadertoy_prelude(scene: Scene, code: str) -> tuple[str, list[str]]:
    """GLSL for the Common pass that gives `code` what shaderlab has and Shadertoy lacks (the
    camera baked at time 0, vUV, glslViewer's names), and what that changes, one line each."""
    from ..planning.camera import camera_at

    words = set(re.findall(r"\b\w+\b", code))
    lines, notes = [], []
    camera = [n for n in _CAMERA_NAMES if n in words]
    if camera and scene.camera is not None:
        state = camera_at(scene.camera, 0.0)
        lines.append(
            _CAMERA_GLSL.format(
                eye=_vec3(state.position),
                target=_vec3(state.target),
                up=_vec3(state.up),
                fov=repr(float(state.fov)),
                near=repr(float(state.near)),
                far=repr(float(state.far)),
            )
        )
        moving = " (its keyframes are not exported)" if scene.camera.keyframes else ""
        notes.append(f"the camera ({', '.join(camera)}) becomes constants: its place at time 0{moving}")
    elif camera:
        notes.append(f"{', '.join(camera)}: shaderlab's camera uniforms, but the scene has no camera to bake")
    terms = [n for n in _SHADERTOY_TERMS if n in words]
    lines += [f"#define {n} {_SHADERTOY_TERMS[n]}" for n in terms]
    if terms:
        notes.append("in Shadertoy's terms: " + ", ".join(f"{n} = {_SHADERTOY_TERMS[n]}" for n in terms))
    return ("\n".join(lines) + "\n" if lines else ""), notes


def _inline(path: Path, skip: set[Path], search: list[Path], seen: set[Path]) -> str:
    from ..source.assemble import _INCLUDE, _resolve_include

    lines = []
    for number, line in enumerate(path.read_text("utf-8").splitlines(), start=1):
        m = _INCLUDE.match(line)
        if m:
            target = _resolve_include(m.group(1), path, search, number)
            if target not in skip and target not in seen:
                seen.add(target)
                lines.append(_inline(target, skip, search, seen))
            continue
        lines.append(line)
    return "\n".join(lines)


def export_scene(scene: Scene, out: Path, include_dirs: tuple[str, ...] = ()) -> list[str]:
    """Write `scene` as a Shadertoy JSON export; return what does not fit Shadertoy's model (also skipped)."""
    from ..base.paths import search_path

    problems: list[str] = []
    search = list(search_path(include_dirs))
    common_file = scene.path.parent / "common.glsl"
    skip = {common_file.resolve()} if common_file.is_file() else set()
    buffers = _buffer_slots(scene, problems)
    passes = []
    if skip:
        passes.append(_common_pass(common_file.read_text("utf-8")))
    params = [
        f"const {prm.glsl_type} {name} = {_glsl_value(prm, value)};"
        for name, value in scene.param_values().items()
        for prm in [scene.params[name]]
    ]
    if params:
        problems.append("parameters become constants with their default values: " + ", ".join(scene.params))
        if passes:
            passes[0]["code"] = "\n".join(params) + "\n" + passes[0]["code"]
        else:
            passes.append(_common_pass("\n".join(params) + "\n"))
    screens = [p for p in scene.passes if p.kind == "fullscreen" and p.writes[0] == "screen"]
    if len(screens) != 1:
        problems.append(f"Shadertoy has one Image pass; this scene has {len(screens)} passes that write the screen")
    ordered = sorted(
        (
            p
            for p in scene.passes
            if p.kind == "fullscreen" and (p.writes[0] in buffers or p is (screens[-1] if screens else None))
        ),
        key=lambda p: (
            2 if p.writes[0] == "screen" else 1 if buffers[p.writes[0]][0] == "Cubemap A" else 0,
            "" if p.writes[0] == "screen" else buffers[p.writes[0]][0],
        ),
    )
    passes += [_export_pass(scene, p, skip, search, buffers, problems) for p in ordered]
    prelude, notes = shadertoy_prelude(scene, "\n".join(p["code"] for p in passes))
    problems += notes
    if prelude:
        if passes and passes[0]["type"] == "common":
            passes[0]["code"] = prelude + passes[0]["code"]
        else:
            passes.insert(0, _common_pass(prelude))
    doc = {
        "Shader": {
            "ver": "0.1",
            "info": {"id": "", "name": scene.title, "username": "", "description": scene.description, "tags": []},
            "renderpass": passes,
        }
    }
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n", "utf-8")
    tmp.replace(out)
    return problems


def _buffer_slots(scene: Scene, problems: list[str]) -> dict[str, tuple[str, str]]:
    """Target -> (Shadertoy pass name, output id) for each target a fullscreen pass writes: four
    2D buffers and one cube map at most (the rest, and every other kind of pass, go in `problems`)."""
    buffers: dict[str, tuple[str, str]] = {}  # target -> (pass name, output id)
    for p in scene.passes:
        if p.kind != "fullscreen":
            problems.append(f"{p.label} is a {p.kind} pass; Shadertoy has only fullscreen passes")
            continue
        w = p.writes[0]
        if w == "screen" or w in buffers:
            continue
        kind = scene.targets[w].kind
        if kind == "cube" and not any(v[0] == "Cubemap A" for v in buffers.values()):
            buffers[w] = ("Cubemap A", "4dX3Rr")
        elif kind == "2d" and sum(1 for v in buffers.values() if v[0].startswith("Buffer")) < 4:
            n = sum(1 for v in buffers.values() if v[0].startswith("Buffer"))
            buffers[w] = (_BUFFER_NAMES[n], _OUT_IDS[n])
        else:
            problems.append(f"target '{w}': Shadertoy has four 2D buffers and one cube buffer; this one is left out")
    return buffers


def _export_pass(
    scene: Scene, p: Pass, skip: set[Path], search: list[Path], buffers: dict[str, tuple[str, str]], problems: list[str]
) -> dict[str, Any]:
    """One fullscreen pass as a Shadertoy render pass: its code with the includes inlined and the
    reads as iChannels; what does not fit goes in `problems`."""
    from ..scene.annotations import drop_declarations
    from ..scene.channels import channel_slots
    from ..source.preprocess import strip_comments

    code = _inline(cast(FullscreenPass, p).program, skip, search, set())
    # a parameter a file declares (// @param) becomes the constant the common pass declares; a
    # glslViewer name it declares becomes Shadertoy's
    code = drop_declarations(code, [*scene.params, *_SHADERTOY_TERMS, *_CAMERA_NAMES])
    if re.search(r"\bvoid\s+main\s*\(", strip_comments(code)):
        problems.append(f"{p.label}: defines its own main(); Shadertoy needs mainImage")
    slots = channel_slots(p)
    inputs, aliases = [], []
    for uniform, target in p.reads:
        if not re.fullmatch(r"iChannel[0-3]", uniform) and target in slots:
            aliases.append(f"#define {uniform} iChannel{slots.index(target)}")
            # Shadertoy declares the channel itself: the file's own declaration would be a second one
            code = re.sub(rf"^[ \t]*uniform\s+\w+\s+{uniform}\s*;[ \t]*$", "", code, flags=re.M)
    for uniform, target in p.reads:
        if target not in slots:
            problems.append(f"{p.label}: read '{uniform}' does not fit in iChannel0..3")
    inputs += _channel_inputs(scene, slots, buffers, problems, p.label)
    if p.writes[0] == "screen":
        name, kind, outputs = "Image", "image", [{"id": IMAGE_ID, "channel": 0}]
    else:
        name, ident = buffers[p.writes[0]]
        kind = "cubemap" if name == "Cubemap A" else "buffer"
        outputs = [{"id": ident, "channel": 0}]
    defines = [f"#define {k} {v}".rstrip() for k, v in p.defines]
    head = defines + aliases
    body = ("\n".join(head) + "\n" if head else "") + code
    return {"inputs": inputs, "outputs": outputs, "code": body, "name": name, "description": "", "type": kind}


def _channel_inputs(
    scene: Scene, slots: list[str | None], buffers: dict[str, tuple[str, str]], problems: list[str], label: str
) -> list[dict[str, Any]]:
    """The Shadertoy `inputs` of a pass: each iChannel's buffer, keyboard or texture (a local file
    goes in `problems` too: Shadertoy only has its own media)."""
    inputs: list[dict[str, Any]] = []
    for channel, target in enumerate(slots):
        if target is None:
            continue
        t = scene.targets[target]
        sampler = {
            "filter": t.filter,
            "wrap": t.wrap,
            "vflip": "true" if t.vflip else "false",
            "srgb": "false",
            "internal": "byte",
        }
        if target in buffers:
            name, ident = buffers[target]
            src = (
                "/media/previz/cubemap00.png"
                if name == "Cubemap A"
                else f"/media/previz/buffer0{_BUFFER_NAMES.index(name)}.png"
            )
            inputs.append(
                {
                    "id": ident,
                    "filepath": src,
                    "type": "cubemap" if name == "Cubemap A" else "buffer",
                    "channel": channel,
                    "sampler": sampler,
                    "published": 1,
                }
            )
        elif t.kind == "keyboard":
            inputs.append(
                {
                    "id": "4dXGRr",
                    "filepath": "/presets/tex00.jpg",
                    "type": "keyboard",
                    "channel": channel,
                    "sampler": sampler,
                    "published": 1,
                }
            )
        elif t.file is not None or t.files is not None:
            first = cast(Path, (t.files or (t.file,))[0])  # `file` is set whenever `files` is not
            problems.append(f"target '{target}' is the local file {first.name}; Shadertoy only has its own media")
            inputs.append(
                {
                    "id": safe_name(target, "tex"),
                    "filepath": f"/media/a/{first.name}",
                    "type": "cubemap" if t.kind == "cube" else "texture",
                    "channel": channel,
                    "sampler": sampler,
                    "published": 1,
                }
            )
        else:
            problems.append(f"{label}: channel {channel} reads '{target}', which no exported pass writes")
    return inputs


def _common_pass(code: str) -> dict[str, Any]:
    return {"inputs": [], "outputs": [], "code": code, "name": "Common", "description": "", "type": "common"}


def _glsl_value(param: Param, value: Any) -> str:
    if param.type == "bool":
        return "true" if value else "false"
    if param.type == "int":
        return str(int(value))
    if isinstance(value, tuple):
        return f"{param.glsl_type}({', '.join(repr(float(v)) for v in value)})"
    return repr(float(value))
