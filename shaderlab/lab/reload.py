"""Loading a lab's scene with its options, and reloading it when its files change: a broken save
keeps the last good scene, program or texture, and `errors` says why."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Mapping

from ..base.errors import SceneError, ShaderlabError, UsageError
from ..base.paths import display_path
from ..base.watch import Watcher
from ..gl.executor import Executor
from ..planning.plan import Plan, plan
from ..scene.loaders import load_scene
from ..scene.model import Param, Scene
from .options import camera_override

__all__ = ["Reloading", "with_keyframes"]


class Reloading:
    """The Lab's scene from its source and options (`_load`), planned (`_plan`), and reloaded."""

    ctx: Any
    executor: Executor
    plan: Plan
    scene: Scene
    params: dict[str, Any]
    include_dirs: tuple[str, ...]
    defines: tuple[tuple[str, str], ...]
    audio: Any
    scene_error: str | None
    reloads: int
    log: Callable[[str], None]
    _source: Any
    _size: tuple[int, int] | None
    _textures: dict[str, Any]
    _cubemaps: dict[str, list[Path]]
    _camera: dict[str, Any]
    _keyframes: dict[str, Any]
    _live_audio: Any
    _audio_channel: int | str
    _music_name: str
    _inputs: dict[str, Any]
    _preset: str | None
    _overrides: dict[str, Any]
    _watcher: Watcher | None
    _missing: set[Path]
    _reported: str

    def _load(self, again: bool = False) -> Scene:
        """The scene with this lab's textures, cube maps, camera and inputs; `again`: read its file anew."""
        source = self._source
        if isinstance(source, Scene):
            # A Scene read from a file is read again on reload; one made from text stays as it is.
            from_file = not source.sources and source.path.suffix == ".toml" and source.path.is_file()
            scene = load_scene(source.path, self.include_dirs) if from_file and again else source
            if again and source.shadertoy and not source.sources:  # a single file: its @param lines, cubes anew
                from ..scene.single_file import reread_single_file

                scene = reread_single_file(scene, self.include_dirs)
        else:
            scene = load_scene(str(source), self.include_dirs)
        if self._textures:
            scene = scene.with_textures(self._textures)
        if self._cubemaps:
            from ..scene.channels import add_cube_channels

            scene = add_cube_channels(scene, self._cubemaps)
        if self._camera:
            scene = replace(scene, camera=camera_override(scene.camera, self._camera))
        if self._keyframes:
            scene = with_keyframes(scene, self._keyframes)
        if self.audio is not None or self._live_audio is not None:
            from .audio import with_audio

            scene, self._music_name = with_audio(scene, self._audio_channel)
        changes = {k: v for k, v in self._inputs.items() if v is not None}
        scene = replace(scene, **changes) if changes else scene
        if self._inputs["keys"]:
            from ..scene.keyboard import with_keyboard

            scene, warning = with_keyboard(scene, self.include_dirs)
            if warning and not again:
                self.log(f"warning: {warning}")
        return scene

    def _values(self, scene: Scene) -> dict[str, Any]:
        values = scene.param_values(self._preset)
        for name, value in self._overrides.items():
            if name in scene.params and _fits(scene.params[name], value):  # a parameter may change type
                values[name] = value
        return values

    def _plan(self, scene: Scene) -> Plan:
        return plan(
            scene, self._size, defines=self.defines, include_dirs=self.include_dirs, gl_version=self.ctx.version_code
        )

    @property
    def errors(self) -> list[str]:
        """Current problems: a scene file that does not load, programs that do not compile, bad files."""
        out = [self.scene_error] if self.scene_error else []
        passes = [text for _, text in sorted(self.executor.errors.items(), key=lambda kv: (kv[0] < 0, kv[0]))]
        return out + _without_repeats(passes)

    @property
    def dependencies(self) -> set[Path]:
        return self.plan.dependencies

    def reload(self) -> list[str]:
        """Plan again from the files on disk and apply what changed; never raises for a bad save.

        Returns `errors`. A scene file that does not load keeps the last good scene; a program that
        does not compile keeps its last good program; a texture or mesh that does not load keeps its
        last good contents.
        """
        self.reloads += 1
        scene = self.scene
        try:
            scene = self._load(again=True)
            self.scene_error = None
        except ShaderlabError as err:
            self.scene_error = str(err)
        params = self._values(scene)
        try:
            new_plan = self._plan(scene)
            self.executor.apply(new_plan, params)
        except ShaderlabError as err:  # a target of the new scene cannot be made: the old one stays
            self.scene_error = str(err)
            return self.errors
        self.scene, self.plan, self.params = scene, new_plan, params
        return self.errors

    def poll(self) -> set[Path]:
        """Check the files the lab read; reload when one changed. Returns the changed paths.

        New errors (and their end: "ok: all programs compiled") and missing files go to `log`.
        """
        if self._watcher is None:
            self._watcher = Watcher(self.dependencies)
        changed = self._watcher.poll()
        missing = set(self._watcher.missing)
        new_missing = missing - self._missing
        self._missing = missing
        for path in sorted(new_missing):
            self.log(f"warning: {display_path(path)} is missing; keeping the last good version")
        if changed:
            self.reload()
            self._watcher.watch(self.dependencies)
            text = "\n".join(self.errors)
            if text and text != self._reported:
                self.log(text)
            elif not text and self._reported:
                self.log("ok: all programs compiled")
            self._reported = text
        return changed


def with_keyframes(scene: Scene, keyframes: Mapping[str, Any]) -> Scene:
    """The scene with parameters keyed in time: `{name: "0:0.3,4:0.8"}` or `{name: [(0, 0.3), (4, 0.8)]}`."""
    from ..scene.keys import keys_from_python, parse_keys_text

    params = dict(scene.params)
    for name, value in keyframes.items():
        param = params.get(name)
        if param is None:
            scene.check_param(name, 0)  # raises, with the did-you-mean
            continue
        where = f"keyframes '{name}'"
        if isinstance(value, str):
            try:
                mode = "step" if param.type == "bool" else "linear"
                keys = parse_keys_text(value, param.parse, param.components, where, mode)
            except UsageError as err:
                raise SceneError(str(err)) from None
        else:
            keys = keys_from_python(value, param.coerce, param.components, where)
        params[name] = replace(param, keys=keys)
    return replace(scene, params=params)


def _without_repeats(texts: list[str]) -> list[str]:
    """Error texts with each message (a line and its indented source line) kept the first time
    only: passes that compile one file (glslViewer buffers, a shared include) share its errors."""
    seen: set[str] = set()
    out = []
    for text in texts:
        blocks: list[str] = []
        for line in text.splitlines():
            if line.startswith("    ") and blocks:
                blocks[-1] += "\n" + line
            else:
                blocks.append(line)
        fresh = [b for b in blocks if b not in seen]
        seen.update(blocks)
        if fresh:
            out.append("\n".join(fresh))
    return out


def _fits(param: Param, value: Any) -> bool:
    """Whether a value set before a reload is still one of this parameter's (a float set for what is
    now a vec3 is not: coerce would spread it, but the parameter changed type and takes its default)."""
    if isinstance(value, (list, tuple)) != (param.components > 1):
        return False
    try:
        param.coerce(value, "")
        return True
    except SceneError:
        return False
