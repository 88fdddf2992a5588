"""Single GLSL files as scenes: Shadertoy's `mainImage`, glslViewer buffers, `// @param` lines."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Mapping

from ..base.errors import SceneError
from ..base.paths import display_path
from .annotations import annotated_params, program_files
from .channels import add_inferred_cubes, glslviewer_buffers, is_inferred_cube
from .model import FullscreenPass, Param, Pass, Scene


def shadertoy_scene(path: Path, include_dirs: tuple[str, ...] = ()) -> Scene:
    """A one-pass scene for a single GLSL file with `mainImage` (or its own `main`)."""
    shown = display_path(path)
    if not path.is_file():
        raise SceneError(f"{shown}: file not found")
    return _single_file_scene(path.resolve(), shown, include_dirs=include_dirs)


def program_params(
    passes: tuple[Pass, ...], include_dirs: tuple[str, ...], memory: Mapping[Path, str]
) -> dict[str, Param]:
    """The `// @param` annotations of the passes' programs and the files they include."""
    sources = [(path, p.defines) for p in passes for path in p.sources]
    return annotated_params(program_files(sources, include_dirs, memory))


def reread_single_file(scene: Scene, include_dirs: tuple[str, ...] = ()) -> Scene:
    """A single-file scene with what its text says worked out again from its files now (after an
    edit): the `// @param` parameters and the cube channels its vec3 lookups ask for."""
    stale = {name for name, t in scene.targets.items() if is_inferred_cube(t)}
    main = scene.passes[-1]
    main = replace(main, reads=tuple(r for r in main.reads if r[1] not in stale))
    targets = {name: t for name, t in scene.targets.items() if name not in stale}
    scene = replace(scene, targets=targets, passes=scene.passes[:-1] + (main,))
    files = program_files([(p, ()) for p in main.sources], include_dirs, scene.sources)
    scene = add_inferred_cubes(scene, "\n".join(code for _, code in files))
    return replace(scene, params=annotated_params(files))


def _single_file_scene(path: Path, shown: str, text: str | None = None, include_dirs: tuple[str, ...] = ()) -> Scene:
    scene = Scene(
        path=path,
        name=path.stem,
        title=path.stem,
        description=f"single-file shader {shown}",
        passes=(FullscreenPass(index=0, program=path),),
        shadertoy=True,
        alpha=False,
    )
    memory = {path: text} if text is not None else {}
    if text is None:
        try:
            text = path.read_text("utf-8-sig")
        except (OSError, UnicodeDecodeError):
            return scene  # the compile step reports it
    scene = glslviewer_buffers(scene, text)
    files = program_files([(p, ()) for p in scene.passes[-1].sources], include_dirs, memory)
    scene = add_inferred_cubes(scene, "\n".join(code for _, code in files))
    return replace(scene, params=annotated_params(files))


def load_glsl_file(path: Path, include_dirs: tuple[str, ...] = (), media: str | None = None) -> Scene:
    return shadertoy_scene(path, tuple(include_dirs))


def scene_from_glsl_text(text: str, path: Path, include_dirs: tuple[str, ...] = ()) -> Scene:
    """A one-pass scene from GLSL text standing for the file at `path` (which need not exist)."""
    scene = _single_file_scene(path, f"<{path.name}>", text, tuple(include_dirs))
    return replace(scene, sources={path: text})
