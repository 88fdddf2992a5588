"""Scene files in TOML: `extends` merged, every table validated, a `Scene` out.

Every error names the file and the key, what was expected and what was found,
and suggests the closest valid key for a typo. The renderer takes a `Scene`
and never has to re-check it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Mapping, cast

from ..base.errors import SceneError, closest
from ..base.paths import display_path, join_file, search_path
from .extends import merged_document
from .model import (
    CHANNEL_NAME,
    FORMATS,
    MESH_GENERATORS,
    NAME,
    PARAM_TYPES,
    PASS_KINDS,
    TARGET_KINDS,
    Camera,
    ComputePass,
    FullscreenPass,
    Keyframe,
    MeshPass,
    MeshSpec,
    Param,
    Pass,
    Scene,
    Target,
    TargetKind,
)
from .presets import with_saved_presets
from .single_file import program_params
from .table import Table, identifier, kind_name, read_scene_text

# --------------------------------------------------------------------------- loading

_TOP_KEYS = (
    "title",
    "description",
    "size",
    "frames",
    "fps",
    "camera",
    "params",
    "presets",
    "targets",
    "passes",
    "alpha",
    "mouse",
    "keys",
    "warmup",
)
_CAMERA_KEYS = ("position", "target", "up", "fov", "near", "far", "keyframes")
_KEYFRAME_KEYS = ("time", "position", "target", "interpolation", "fov")
_PARAM_KEYS = ("default", "range", "doc", "type", "keys", "interpolation", "art")
_TARGET_KEYS = ("name", "kind", "size", "scale", "format", "filter", "wrap", "ping_pong", "file", "files", "vflip")
_PASS_KEYS = (
    "name",
    "kind",
    "program",
    "vertex",
    "fragment",
    "reads",
    "writes",
    "when",
    "every",
    "camera_moved",
    "defines",
    "only_if",
    "mesh",
    "clear",
    "depth",
    "cull",
)
_MESH_KEYS = ("generator", "file", "size", "segments")


def _resolve_file(
    name: str, base: Path, include_dirs: tuple[str, ...], where: str, what: str, *, search: bool = True
) -> Path:
    candidates = [Path(join_file(base, name))]
    if search:
        candidates += [Path(join_file(d, name)) for d in search_path(include_dirs)]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    raise SceneError(
        f"{where}: {what} '{name}' not found (looked in {', '.join(display_path(c.parent) for c in candidates)})"
    )


def _parse(doc: dict[str, Any], path: Path, shown: str, include_dirs: tuple[str, ...]) -> Scene:
    top = Table(doc, shown, _TOP_KEYS)
    base = path.parent
    title = top.get("title", str, path.stem)
    description = top.get("description", str, "")
    size = top.vector("size", 2, (640, 360), whole=True, positive=True)
    frames = int(top.number("frames", 1, positive=True, whole=True))
    fps = top.number("fps", 60.0, positive=True)
    alpha = top.get("alpha", bool, True)
    mouse = top.vector("mouse", 4, None, lengths=(2, 4))
    if mouse is not None and len(mouse) == 2:
        mouse = mouse + mouse
    from .keyboard import key_codes

    keys = key_codes(top.get("keys", list, []), f"{shown} keys")
    warmup = _warmup(top, frames)

    camera = None
    if top.has("camera"):
        camera = _parse_camera(Table(top.data["camera"], f"{shown} [camera]", _CAMERA_KEYS))

    params: dict[str, Param] = {}
    for name, body in Table(top.get("params", dict, {}), f"{shown} [params]", None).data.items():
        where = f"{shown} [params.{name}]"
        identifier(name, where, "parameter")
        params[name] = _parse_param(name, Table(body, where, _PARAM_KEYS))

    targets: dict[str, Target] = {}
    for i, body in enumerate(top.get("targets", list, [])):
        where = f"{shown} [[targets]] #{i + 1}"
        t = _parse_target(Table(body, where, _TARGET_KEYS), where, base, include_dirs)
        if t.name in targets or t.name == "screen":
            raise SceneError(f"{where}: target name '{t.name}' is used twice (or is the reserved 'screen')")
        targets[t.name] = t

    raw_passes = top.get("passes", list, None)
    if not raw_passes:
        raise SceneError(f"{shown}: a scene needs at least one [[passes]] entry")
    passes = tuple(
        _parse_pass(i, Table(body, f"{shown} [[passes]] #{i + 1}", _PASS_KEYS), base, include_dirs, targets, params)
        for i, body in enumerate(raw_passes)
    )
    # Parameters annotated in the programs (`uniform float k; // @param ...`); the scene file's win.
    for name, param in program_params(passes, include_dirs, {}).items():
        params.setdefault(name, param)
    for p in passes:
        _check_only_if(p, f"{shown} {p.label}", params)
    presets: dict[str, dict[str, Any]] = {}
    for pname, body in Table(top.get("presets", dict, {}), f"{shown} [presets]", None).data.items():
        where = f"{shown} [presets.{pname}]"
        table = Table(body, where, tuple(params))
        presets[pname] = {k: params[k].coerce(v, f"{where} {k}") for k, v in table.data.items()}
    return Scene(
        path=path,
        name=path.stem,
        title=title,
        description=description,
        size=size,
        frames=frames,
        fps=fps,
        camera=camera,
        params=params,
        presets=presets,
        targets=targets,
        passes=passes,
        alpha=alpha,
        mouse=mouse,
        keys=keys,
        warmup=warmup,
    )


def _warmup(top: "Table", frames: int) -> int | None:
    """`warmup = N` (frames that rebuild a stateful scene's state from nothing), `true` (the scene's
    `frames`) or `false` (chunks are not valid: the default)."""
    value = top.get("warmup", (bool, int), False)
    if isinstance(value, bool):
        return frames if value else None
    if value < 0:
        raise SceneError(f"{top.where}: key 'warmup' expected a whole number of 0 or more, found {value!r}")
    return int(value)


def _parse_camera(t: Table) -> Camera:
    keyframes = []
    for i, body in enumerate(t.get("keyframes", list, [])):
        k = Table(body, f"{t.where.rstrip(']')}.keyframes] #{i + 1}", _KEYFRAME_KEYS)
        for key in _KEYFRAME_KEYS[:3]:
            if not k.has(key):
                raise SceneError(f"{k.where}: missing required key '{key}'")
        from .keys import INTERPOLATIONS

        fov = k.number("fov", 45.0, positive=True) if k.has("fov") else None
        if fov is not None and fov >= 180:
            raise SceneError(f"{k.where}: key 'fov' must be below 180 degrees, found {fov}")
        keyframes.append(
            Keyframe(
                time=k.number("time", 0.0),
                position=k.vector("position", 3),
                target=k.vector("target", 3),
                interpolation=k.choice("interpolation", INTERPOLATIONS, "catmull-rom"),
                fov=fov,
            )
        )
    times = [k.time for k in keyframes]
    if times != sorted(times) or len(set(times)) != len(times):
        raise SceneError(f"{t.where}: keyframes must have strictly increasing times, found {times}")
    fov = t.number("fov", 45.0, positive=True)
    if fov >= 180:
        raise SceneError(f"{t.where}: key 'fov' must be below 180 degrees, found {fov}")
    near = t.number("near", 0.1, positive=True)
    far = t.number("far", 1000.0, positive=True)
    if far <= near:
        raise SceneError(f"{t.where}: 'far' ({far}) must be greater than 'near' ({near})")
    cam = Camera(
        position=t.vector("position", 3, (0.0, 0.0, 3.0)),
        target=t.vector("target", 3, (0.0, 0.0, 0.0)),
        up=t.vector("up", 3, (0.0, 1.0, 0.0)),
        fov=fov,
        near=near,
        far=far,
        keyframes=tuple(keyframes),
    )
    if not keyframes and cam.position == cam.target:
        raise SceneError(f"{t.where}: 'position' and 'target' must differ, both are {list(cam.position)}")
    return cam


def _parse_param(name: str, t: Table) -> Param:
    if not t.has("default"):
        raise SceneError(f"{t.where}: missing required key 'default'")
    default = t.data["default"]
    declared = t.choice("type", PARAM_TYPES, "") if t.has("type") else None
    if declared is None:
        if isinstance(default, bool):
            declared = "bool"
        elif isinstance(default, (int, float)):
            declared = "float"
        elif isinstance(default, list) and 2 <= len(default) <= 4:
            declared = f"vec{len(default)}"
        else:
            raise SceneError(
                f"{t.where}: key 'default' expected a number, true/false or a list of 2-4 numbers, "
                f"found {kind_name(default)} {default!r}"
            )
    rng = t.vector("range", 2)
    if rng is not None and rng[0] > rng[1]:
        raise SceneError(f"{t.where}: key 'range' must be [low, high] with low <= high, found {list(rng)}")
    if rng is not None and declared == "bool":
        raise SceneError(f"{t.where}: a bool parameter takes no 'range'")
    param = Param(
        name=name, type=declared, default=None, range=rng, doc=t.get("doc", str, ""), art=t.get("art", bool, False)
    )
    param = replace(param, default=param.coerce(default, f"{t.where} default"))
    if t.has("keys"):
        from .keys import INTERPOLATIONS, keys_from_toml

        mode = t.choice("interpolation", INTERPOLATIONS, "step" if declared == "bool" else "linear")
        keys = keys_from_toml(t.data["keys"], mode, param.coerce, t.where, param.components)
        param = replace(param, keys=keys)
    elif t.has("interpolation"):
        raise SceneError(f"{t.where}: 'interpolation' is for keyed parameters; give 'keys' = [[time, value], ...]")
    return param


def _parse_target(t: Table, where: str, base: Path, include_dirs: tuple[str, ...]) -> Target:
    name = identifier(t.get("name", str, required=True), where, "target")
    kind = cast(TargetKind, t.choice("kind", TARGET_KINDS, "2d"))
    fmt = t.choice("format", tuple(FORMATS), "rgba8")
    dims = 3 if kind == "3d" else 2
    size = t.vector("size", dims, None, whole=True, positive=True, lengths=(1, 2) if kind == "cube" else None)
    if kind == "cube" and size is not None and len(size) == 2 and size[0] != size[1]:
        raise SceneError(f"{where}: a cube target's faces are square; found size {list(size)}")
    scale = t.number("scale", 1.0, positive=True) if t.has("scale") else None
    if size is not None and scale is not None:
        raise SceneError(f"{where}: give either 'size' or 'scale', not both")
    file = None
    if t.has("file"):
        file = _resolve_file(t.get("file", str), base, include_dirs, where, "texture file", search=False)
    files = None
    if t.has("files"):
        names = t.get("files", list)
        if kind != "cube" or len(names) != 6 or not all(isinstance(n, str) for n in names):
            raise SceneError(
                f"{where}: 'files' takes six image files (+x, -x, +y, -y, +z, -z) of a kind = \"cube\" target"
            )
        files = tuple(_resolve_file(n, base, include_dirs, where, "cube face file", search=False) for n in names)
        if file is not None:
            raise SceneError(f"{where}: give either 'file' (a cross layout) or 'files' (six faces), not both")
    if kind == "keyboard" and (size is not None or file is not None or scale is not None):
        raise SceneError(f"{where}: a keyboard target is always 256x3 and takes no size, scale or file")
    if kind == "cube" and scale is not None:
        raise SceneError(f"{where}: a cube target takes 'size' = [n] (or 'file'/'files'), not 'scale'")
    if kind == "cube" and size is None and file is None and files is None:
        raise SceneError(f"{where}: a cube target needs 'size' = [n] (a buffer), 'file' (a cross) or 'files'")
    if kind == "3d" and size is None and file is None:
        raise SceneError(f"{where}: a 3d target needs 'size' = [x, y, z] (or a 'file')")
    if kind == "3d" and scale is not None:
        raise SceneError(f"{where}: 'scale' is for 2d targets; give a 3d target a 'size'")
    return Target(
        name=name,
        kind=kind,
        size=size,
        scale=scale,
        format=fmt,
        filter=t.choice("filter", ("linear", "nearest", "mipmap"), "linear"),
        wrap=t.choice("wrap", ("repeat", "clamp"), "repeat"),
        ping_pong=t.get("ping_pong", bool, False),
        file=file,
        files=files,
        vflip=t.get("vflip", bool, True),
    )


def _check_only_if(p: Pass, where: str, params: Mapping[str, Param]) -> None:
    """Every `only_if` key names an int or bool parameter, and every value is one it can take."""
    for name, allowed in p.only_if:
        param = params.get(name)
        if param is None:
            raise SceneError(f"{where} only_if: unknown parameter '{name}'{closest(name, list(params))}")
        if param.type not in ("int", "bool"):
            raise SceneError(
                f"{where} only_if: '{name}' is a {param.type} parameter; only int and bool ones can switch a pass"
            )
        if not allowed:
            raise SceneError(f"{where} only_if: '{name}' needs at least one value")
        for value in allowed:
            if param.type == "bool" and not isinstance(value, bool):
                raise SceneError(f"{where} only_if: '{name}' is a bool parameter, got {value!r}")
            if param.type == "int" and (isinstance(value, bool) or not isinstance(value, int)):
                raise SceneError(f"{where} only_if: '{name}' is an int parameter, got {value!r}")


def _parse_pass(
    i: int, t: Table, base: Path, include_dirs: tuple[str, ...], targets: dict[str, Target], params: dict[str, Param]
) -> Pass:
    where = t.where
    kind = t.choice("kind", PASS_KINDS, "fullscreen") if t.has("kind") else None
    if kind is None:
        raise SceneError(f"{where}: missing required key 'kind'; expected one of: {', '.join(PASS_KINDS)}")
    name = t.get("name", str, "")
    where = f"{where} ('{name}')" if name else where
    program, vertex, fragment = _pass_sources(t, kind, where, base, include_dirs)
    reads = _pass_reads(t, where, targets, params)
    writes = _pass_writes(t, kind, where, targets, reads)
    defines = _pass_defines(t, where)
    mesh = _pass_mesh(t, where, base, include_dirs) if kind == "mesh" else None
    clear = _pass_clear(t)
    when, every, camera_moved = _pass_schedule(t, where)
    common: dict[str, Any] = dict(
        index=i,
        name=name,
        reads=reads,
        writes=writes,
        when=when,
        every=every,
        camera_moved=camera_moved,
        defines=defines,
        only_if=tuple(
            (k, tuple(v) if isinstance(v, list) else (v,))
            for k, v in Table(t.get("only_if", dict, {}), f"{where} only_if", None).data.items()
        ),
    )
    if kind == "mesh":
        assert vertex is not None and fragment is not None and mesh is not None
        return MeshPass(
            vertex=vertex,
            fragment=fragment,
            mesh=mesh,
            clear=clear,
            depth=t.get("depth", bool, True),
            cull=t.get("cull", bool, False),
            **common,
        )
    assert program is not None
    for bad in ("depth", "cull"):
        if t.has(bad):
            raise SceneError(f"{where}: key '{bad}' is only for mesh passes (this pass is {kind})")
    if kind == "compute":
        if t.has("clear"):
            raise SceneError(f"{where}: key 'clear' is for fullscreen and mesh passes (this pass is compute)")
        return ComputePass(program=program, **common)
    return FullscreenPass(program=program, clear=clear, **common)


def _pass_sources(
    t: Table, kind: str, where: str, base: Path, include_dirs: tuple[str, ...]
) -> tuple[Path | None, Path | None, Path | None]:
    """(program, vertex, fragment): a mesh pass has the last two, every other pass the first."""

    def source(key: str) -> Path:
        return _resolve_file(t.get(key, str, required=True), base, include_dirs, where, key)

    if kind == "mesh":
        if t.has("program"):
            raise SceneError(f"{where}: a mesh pass takes 'vertex' and 'fragment', not 'program'")
        return None, source("vertex"), source("fragment")
    for bad in ("vertex", "fragment", "mesh"):
        if t.has(bad):
            raise SceneError(f"{where}: key '{bad}' is only for mesh passes (this pass is {kind})")
    return source("program"), None, None


def _target_ref(name: str, key: str, where: str, targets: dict[str, Target]) -> str:
    """A target that `reads` or `writes` names (only `writes` may name the screen)."""
    if name not in targets and not (name == "screen" and key == "writes"):
        raise SceneError(
            f"{where}: {key} names unknown target '{name}'{closest(name, ['screen', *targets])}; "
            f"declared targets: {', '.join(targets) or '(none)'}"
        )
    return name


def _pass_reads(
    t: Table, where: str, targets: dict[str, Target], params: dict[str, Param]
) -> tuple[tuple[str, str], ...]:
    """(uniform, target) for each target the pass reads: a list of targets (each its own uniform) or
    a table of uniform = target."""
    raw_reads = t.get("reads", (list, dict), [])
    reads: list[tuple[str, str]] = []
    if isinstance(raw_reads, dict):
        for uniform, tname in raw_reads.items():
            if not isinstance(tname, str):
                raise SceneError(f"{where}: reads.{uniform} expected a target name, found {tname!r}")
            read_name = uniform if CHANNEL_NAME.match(uniform) else identifier(uniform, where, "read uniform")
            reads.append((read_name, _target_ref(tname, "reads", where, targets)))
    else:
        for tname in raw_reads:
            if not isinstance(tname, str):
                raise SceneError(f"{where}: reads expected target names, found {tname!r}")
            reads.append((tname, _target_ref(tname, "reads", where, targets)))
    for uniform, _ in reads:
        if uniform in params:
            raise SceneError(f"{where}: read '{uniform}' has the name of a parameter; rename one of them")
    return tuple(reads)


def _pass_writes(
    t: Table, kind: str, where: str, targets: dict[str, Target], reads: tuple[tuple[str, str], ...]
) -> tuple[str, ...]:
    """The targets the pass writes, checked against its kind and against what it reads."""
    raw_writes = t.get("writes", (str, list), "screen" if kind != "compute" else None)
    if raw_writes is None:
        raise SceneError(f"{where}: a compute pass needs 'writes' (the target it writes)")
    writes = (raw_writes,) if isinstance(raw_writes, str) else tuple(raw_writes)
    if not writes or any(not isinstance(w, str) for w in writes):
        raise SceneError(f"{where}: writes expected a target name or a list of them, found {raw_writes!r}")
    for w in writes:
        _target_ref(w, "writes", where, targets)
    if kind == "compute":
        if "screen" in writes:
            raise SceneError(f"{where}: a compute pass writes images; 'screen' is not one (write a target)")
        if any(targets[w].kind not in ("2d", "3d") for w in writes):
            raise SceneError(f"{where}: a compute pass writes 2d or 3d images, not cube or keyboard targets")
        if len({targets[w].kind for w in writes}) > 1:
            raise SceneError(f"{where}: a compute pass's writes must all be 2d or all 3d")
    else:
        if len(writes) != 1:
            raise SceneError(f"{where}: a {kind} pass writes one target, found {list(writes)}")
        wkind = "2d" if writes[0] == "screen" else targets[writes[0]].kind
        if wkind != "2d" and not (wkind == "cube" and kind == "fullscreen"):
            raise SceneError(
                f"{where}: a {kind} pass can only write a 2d target"
                f"{' (or a fullscreen pass a cube)' if kind == 'fullscreen' else ''}; "
                f"'{writes[0]}' is {wkind}"
            )
    for _, r in reads:
        if r in writes and not targets[r].ping_pong:
            raise SceneError(
                f"{where}: reads and writes target '{r}'; set ping_pong = true on it to read "
                f"the previous frame while writing the next"
            )
    for w in writes:
        if w != "screen" and targets[w].kind == "keyboard":
            raise SceneError(f"{where}: target '{w}' is the keyboard and cannot be written")
        if w != "screen" and (targets[w].file is not None or targets[w].files is not None):
            raise SceneError(f"{where}: target '{w}' is loaded from a file and cannot be written")
    return writes


def _pass_defines(t: Table, where: str) -> tuple[tuple[str, str], ...]:
    defines = []
    for k, v in Table(t.get("defines", dict, {}), f"{where} defines", None).data.items():
        if not NAME.match(k) or isinstance(v, (dict, list)):
            raise SceneError(f"{where}: defines.{k} expected NAME = number, string or bool, found {v!r}")
        defines.append((k, ("1" if v else "0") if isinstance(v, bool) else str(v)))
    return tuple(defines)


def _pass_mesh(t: Table, where: str, base: Path, include_dirs: tuple[str, ...]) -> MeshSpec:
    """A mesh pass's `mesh` table: a generator or a file."""
    mt = Table(t.get("mesh", dict, required=True), f"{where} mesh", _MESH_KEYS)
    if mt.has("file") == mt.has("generator"):
        raise SceneError(f"{mt.where}: give exactly one of 'generator' ({', '.join(MESH_GENERATORS)}) or 'file'")
    if mt.has("file"):
        mfile = _resolve_file(mt.get("file", str), base, include_dirs, mt.where, "mesh file")
        if mfile.suffix.lower() not in (".obj", ".ply"):
            raise SceneError(f"{mt.where}: mesh file '{mfile.name}' must be .obj or .ply")
        return MeshSpec(file=mfile)
    return MeshSpec(
        generator=mt.choice("generator", MESH_GENERATORS, "plane"),
        size=mt.vector("size", 2, (2.0, 2.0), positive=True),
        segments=mt.vector("segments", 2, (1, 1), whole=True, positive=True),
    )


def _pass_clear(t: Table) -> Any:
    """None (no clear), False, or the clear colour (`true`: opaque black)."""
    if not t.has("clear"):
        return None
    raw = t.get("clear", (bool, list))
    clear = raw if isinstance(raw, bool) else t.vector("clear", 4)
    return (0.0, 0.0, 0.0, 1.0) if clear is True else clear


def _pass_schedule(t: Table, where: str) -> tuple[str, float | None, float | None]:
    """(when, every, camera_moved): a once pass may run again every so many seconds or when the
    camera moved so far."""
    when = t.choice("when", ("once", "every-frame"), "every-frame")
    again: dict[str, float | None] = {}
    for key, unit in (("every", "seconds"), ("camera_moved", "scene units")):
        again[key] = None
        if t.has(key):
            raw = t.get(key, (int, float))
            if isinstance(raw, bool) or not raw > 0 or not math.isfinite(raw):
                raise SceneError(f"{where}: {key} expected a positive number of {unit}, found {raw!r}")
            if when != "once":
                raise SceneError(f'{where}: {key} = {raw} needs when = "once" (an every-frame pass runs each frame)')
            again[key] = float(raw)
    return when, again["every"], again["camera_moved"]


def load_toml_file(path: Path, include_dirs: tuple[str, ...] = (), media: str | None = None) -> Scene:
    """A scene file in TOML, with the presets saved beside it."""
    shown = display_path(path)
    doc, bases = merged_document(read_scene_text(path, shown), path.resolve(), shown, tuple(include_dirs), ())
    return with_saved_presets(replace(_parse(doc, path.resolve(), shown, tuple(include_dirs)), bases=bases))


def scene_from_toml_text(text: str, path: Path, include_dirs: tuple[str, ...] = ()) -> Scene:
    """A scene from TOML text standing for the file at `path` (which need not exist)."""
    shown = f"<{path.name}>"
    doc, bases = merged_document(text, path, shown, tuple(include_dirs), ())
    scene = _parse(doc, path, shown, tuple(include_dirs))
    return replace(scene, sources={path: text}, bases=bases)
