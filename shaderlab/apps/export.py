"""`shaderlab export`: a scene as a Shadertoy JSON export (one pass per buffer, parameters as constants)."""

from __future__ import annotations

import json
import re
from pathlib import Path

from ..scene.shadertoy import _BUFFER_NAMES, safe_name

_OUT_IDS = ("4dXGR8", "XsXGR8", "4sXGR8", "XdfGR8")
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


def unsupported_features(scene) -> list[str]:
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
                    elif scene.shadertoy and is_inferred_cube(scene.targets[slots[i]]):
                        found.append(
                            f"{shown}: iChannel{i} is sampled with a vec3, so it is a cube map, black until "
                            f"given one: --cubemap iChannel{i}=CROSS.png or six faces"
                        )
    return found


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


def export_scene(scene, out: Path, include_dirs: tuple[str, ...] = ()) -> list[str]:
    """Write `scene` as a Shadertoy JSON export; return what does not fit Shadertoy's model (also skipped)."""
    from ..base.paths import search_path
    from ..scene.channels import channel_slots

    problems: list[str] = []
    search = list(search_path(include_dirs))
    common_file = scene.path.parent / "common.glsl"
    skip = {common_file.resolve()} if common_file.is_file() else set()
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
    passes = []
    if skip:
        passes.append(
            {
                "inputs": [],
                "outputs": [],
                "code": common_file.read_text("utf-8"),
                "name": "Common",
                "description": "",
                "type": "common",
            }
        )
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
            passes.append(
                {
                    "inputs": [],
                    "outputs": [],
                    "code": "\n".join(params) + "\n",
                    "name": "Common",
                    "description": "",
                    "type": "common",
                }
            )
    screens = [p for p in scene.passes if p.kind == "fullscreen" and p.writes[0] == "screen"]
    if len(screens) != 1:
        problems.append(f"Shadertoy has one Image pass; this scene has {len(screens)} passes that write the screen")
    ordered = sorted(
        (
            p
            for p in scene.passes
            if p.kind == "fullscreen" and (p.writes[0] in buffers or p is (screens or [None])[-1])
        ),
        key=lambda p: (
            2 if p.writes[0] == "screen" else 1 if buffers[p.writes[0]][0] == "Cubemap A" else 0,
            "" if p.writes[0] == "screen" else buffers[p.writes[0]][0],
        ),
    )
    for p in ordered:
        code = _inline(p.program, skip, search, set())
        if scene.params:  # a parameter a file declares (// @param) becomes the constant added below
            from ..scene.annotations import drop_declarations

            code = drop_declarations(code, scene.params)
        from ..source.preprocess import strip_comments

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
                first = (t.files or (t.file,))[0]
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
                problems.append(f"{p.label}: channel {channel} reads '{target}', which no exported pass writes")
        if p.writes[0] == "screen":
            name, kind, outputs = "Image", "image", [{"id": "4sf3Rr", "channel": 0}]
        else:
            name, ident = buffers[p.writes[0]]
            kind = "cubemap" if name == "Cubemap A" else "buffer"
            outputs = [{"id": ident, "channel": 0}]
        defines = [f"#define {k} {v}".rstrip() for k, v in p.defines]
        head = defines + aliases
        body = ("\n".join(head) + "\n" if head else "") + code
        passes.append(
            {"inputs": inputs, "outputs": outputs, "code": body, "name": name, "description": "", "type": kind}
        )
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


def _glsl_value(param, value) -> str:
    if param.type == "bool":
        return "true" if value else "false"
    if param.type == "int":
        return str(int(value))
    if isinstance(value, tuple):
        return f"{param.glsl_type}({', '.join(repr(float(v)) for v in value)})"
    return repr(float(value))
