"""A scene run over time: load with command-line options, render, and hot-reload.

`Options` is everything a command line says about a run; `load()` turns it into
a validated scene plus parameter values; `Session` keeps a renderer in step
with the files on disk for `live` and `watch` (the watcher reports paths, the
session does the GL work on the caller's thread).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ._errors import ShaderlabError, UsageError, closest
from ._renderer import Renderer, _fits
from ._scene import Camera, Scene, display_path, find_scene, load_scene
from ._watch import Watcher

__all__ = ["Options", "load", "Session"]

_CAMERA_KEYS = ("position", "target", "up", "fov", "near", "far")


@dataclass
class Options:
    scene: str
    size: tuple[int, int] | None = None
    sets: list[str] = field(default_factory=list)
    preset: str | None = None
    defines: list[tuple[str, str]] = field(default_factory=list)
    include_dirs: list[str] = field(default_factory=list)
    textures: list[str] = field(default_factory=list)
    camera: list[str] = field(default_factory=list)
    images: list[str] = field(default_factory=list)   # positional images: u_tex0.., iChannel0..3
    alpha: bool = False                               # keep the alpha a Shadertoy/glslViewer screen writes
    mouse: str | None = None                          # offline iMouse: X,Y[,CX,CY]
    keys: str | None = None                           # offline keyboard: KEY[,KEY...]
    media: str | None = None                          # folder of a Shadertoy import's textures
    cubemaps: list[str] = field(default_factory=list)  # NAME=CROSS or NAME=PX,NX,PY,NY,PZ,NZ


def _split(item: str, flag: str, form: str) -> tuple[str, str]:
    if "=" not in item:
        raise UsageError(f"{flag} {item}: expected {form}")
    name, _, value = item.partition("=")
    return name.strip(), value.strip()


def _camera_override(camera: Camera | None, items: list[str]) -> Camera | None:
    if not items:
        return camera
    camera = camera or Camera()
    changes: dict[str, Any] = {}
    for item in items:
        key, value = _split(item, "--camera", "KEY=VALUE, for example position=0,0,4")
        if key not in _CAMERA_KEYS:
            raise UsageError(f"--camera {item}: unknown key '{key}'{closest(key, _CAMERA_KEYS)}; "
                             f"expected one of: {', '.join(_CAMERA_KEYS)}")
        try:
            numbers = [float(v) for v in value.split(",")]
        except ValueError:
            raise UsageError(f"--camera {item}: expected numbers, found '{value}'") from None
        want = 1 if key in ("fov", "near", "far") else 3
        if len(numbers) != want:
            raise UsageError(f"--camera {item}: '{key}' takes {want} number(s), found {len(numbers)}")
        changes[key] = numbers[0] if want == 1 else tuple(numbers)
    if "fov" in changes and not 0 < changes["fov"] < 180:
        raise UsageError(f"--camera fov={changes['fov']}: expected a value between 0 and 180 degrees")
    return replace(camera, keyframes=() if {"position", "target"} & set(changes) else camera.keyframes,
                   **changes)


def load(options: Options) -> tuple[Scene, dict[str, Any]]:
    """Find and validate the scene, apply --texture and --camera, resolve --preset and --set."""
    scene = load_scene(find_scene(options.scene), tuple(options.include_dirs), media=options.media)
    from ._channels import image_textures

    textures = image_textures(options.images) if scene.shadertoy else {}
    if options.images and not scene.shadertoy:
        raise UsageError(f"{options.images[0]}: image arguments are for single .glsl files; "
                         f"give a scene's textures with --texture NAME=FILE")
    for item in options.textures:
        name, value = _split(item, "--texture", "NAME=FILE")
        textures[name] = Path(value)
    if textures:
        scene = scene.with_textures(textures)
    if options.cubemaps:
        from ._channels import add_cube_channels

        cubes = {}
        for item in options.cubemaps:
            name, value = _split(item, "--cubemap", "NAME=CROSS.png or NAME=PX,NX,PY,NY,PZ,NZ")
            cubes[name] = [Path(v.strip()) for v in value.split(",")]
        scene = add_cube_channels(scene, cubes)
    scene = _input_overrides(scene, options)
    if options.camera:
        scene = replace(scene, camera=_camera_override(scene.camera, options.camera))
    overrides = {}
    for item in options.sets:
        name, value = _split(item, "--set", "NAME=VALUE")
        if name not in scene.params:
            declared = ", ".join(scene.params) or "(none)"
            raise UsageError(f"--set {item}: scene '{scene.name}' declares no parameter '{name}'"
                             f"{closest(name, scene.params)}; it declares: {declared}")
        overrides[name] = scene.params[name].parse(value, f"--set {item}")
    return scene, scene.param_values(options.preset, overrides)


def _input_overrides(scene: Scene, options: Options) -> Scene:
    """--alpha, --mouse and --keys onto the scene."""
    from ._errors import SceneError
    from ._keyboard import key_codes

    if options.alpha:
        scene = replace(scene, alpha=True)
    if options.mouse is not None:
        try:
            mouse = tuple(float(v) for v in options.mouse.split(","))
        except ValueError:
            mouse = ()
        if len(mouse) not in (2, 4) or not all(v == v and abs(v) != float("inf") for v in mouse):
            raise UsageError(f"--mouse {options.mouse}: expected X,Y or X,Y,CLICKX,CLICKY in pixels")
        scene = replace(scene, mouse=mouse if len(mouse) == 4 else mouse + mouse)
    if options.keys is not None:
        try:
            keys = key_codes([k for k in options.keys.split(",") if k.strip()], f"--keys {options.keys}")
        except SceneError as err:
            raise UsageError(str(err)) from None
        scene = replace(scene, keys=keys)
    return scene


class Session:
    """Keeps a renderer in step with its files; never raises for a bad save."""

    def __init__(self, ctx, options: Options, *, log=None):
        self.ctx = ctx
        self.options = options
        self.log = log or (lambda msg: print(msg, file=sys.stderr))
        scene, params = load(options)
        self.scene_path = scene.path
        self.renderer = Renderer(ctx, scene, options.size, include_dirs=options.include_dirs,
                                 defines=options.defines, params=params, strict=False)
        self.scene_error: str | None = None
        self.reload_error: str | None = None
        self.watcher = Watcher(self.renderer.dependencies)
        self._reported: str | None = None
        self.reloads = 0
        self._report()

    @property
    def errors(self) -> list[str]:
        errs = [e for e in (self.scene_error, self.reload_error) if e]
        return errs + list(self.renderer.errors.values())

    def _report(self) -> None:
        text = "\n".join(self.errors)
        if text and text != self._reported:
            self.log(text)
        elif not text and self._reported:
            self.log("ok: all programs compiled")
        self._reported = text

    def poll(self) -> set[Path]:
        """Check the files; rebuild what changed. Returns the changed paths."""
        changed = self.watcher.poll()
        if self.watcher.missing and self.watcher.missing != getattr(self, "_missing", set()):
            for p in self.watcher.missing:
                self.log(f"warning: {display_path(p)} is missing; keeping the last good version")
        self._missing = set(self.watcher.missing)
        if not changed:
            return changed
        self.reloads += 1
        if self.scene_path in changed and not self.renderer.scene.shadertoy:
            try:
                scene, params = load(self.options)
                kept = {k: v for k, v in self.renderer.params.items()
                        if k in scene.params and _fits(scene.params[k], v)}  # a parameter may change type
                self.renderer.set_scene(scene, params={**params, **kept} if self._keep_params else params)
            except ShaderlabError as err:  # the last good scene stays
                self.scene_error = str(err)
            else:
                self.scene_error = None
        others = changed if self.renderer.scene.shadertoy else changed - {self.scene_path}
        if others:
            try:
                self.renderer.reload(others)
                self.reload_error = None
            except ShaderlabError as err:  # defensive: a reload must never end the session
                self.reload_error = str(err)
        self.watcher.watch(self.renderer.dependencies)
        self._report()
        return changed

    _keep_params = False

    def close(self) -> None:
        self.renderer.release()
