"""Offline rendering: a fixed-step run of a scene into images, sequences, animations or arrays.

Frame i is at time `start + i / fps` with iFrame = i, so the same command
always gives the same pixels. A single-image output gets the last frame.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ._output import OutputSpec, Progress, SequenceWriter, write_animation, write_npy, write_png
from ._renderer import FrameInputs, Renderer
from ._scene import Scene

__all__ = ["render_to", "write_image", "render_frames", "run_frames", "FIXED_DATE"]

FIXED_DATE = (2026.0, 0.0, 1.0)  # iDate in offline renders: 1 January 2026, seconds = frame time


def _inputs(start: float, fps: float, i: int) -> FrameInputs:
    t = start + i / fps
    return FrameInputs(time=t, time_delta=1.0 / fps, frame=i, date=FIXED_DATE + (t % 86400.0,))


def render_frames(renderer: Renderer, frames: int, fps: float, start: float = 0.0):
    """Yield the frame index after rendering each frame."""
    for i in range(frames):
        renderer.render(_inputs(start, fps, i))
        yield i


def run_frames(renderer: Renderer, frames: int, fps: float, start: float = 0.0) -> None:
    """Render frames 0..frames-1 (for a stateful scene, its history) without writing anything."""
    for _ in render_frames(renderer, frames, fps, start):
        pass


def write_image(renderer: Renderer, spec: OutputSpec, target: str, index: int | None = None) -> None:
    if spec.is_npy:
        write_npy(spec.path, renderer.read(target, as_float=True))
    else:
        write_png(spec.frame_path(index) if index is not None else spec.path, _to_rgba8(renderer, target))


def _to_rgba8(renderer: Renderer, target: str) -> np.ndarray:
    image = renderer.read(target)
    if image.dtype != np.uint8:
        image = np.clip(np.rint(image * 255.0), 0, 255).astype("u1")
    return image


def render_to(ctx, scene: Scene, params: dict[str, Any], spec: OutputSpec, *, size=None, start: float = 0.0,
              frames: int = 1, fps: float = 60.0, target: str = "screen", include_dirs=(), defines=(),
              progress: bool | None = None) -> Renderer:
    renderer = Renderer(ctx, scene, size, include_dirs=include_dirs, defines=defines, params=params, strict=True)
    renderer.read(target)  # an unknown --target fails before any frame is rendered
    bar = Progress(frames, "render", progress)
    if spec.is_sequence:
        writer = SequenceWriter(spec)
        try:
            for i in render_frames(renderer, frames, fps, start):
                writer.put(i, _to_rgba8(renderer, target))
                bar.update(i + 1)
        finally:
            writer.close()
    elif spec.is_animation:
        images = []
        for i in render_frames(renderer, frames, fps, start):
            images.append(_to_rgba8(renderer, target))
            bar.update(i + 1)
        write_animation(spec.path, images, fps)
    else:
        for i in render_frames(renderer, frames, fps, start):
            bar.update(i + 1)
        write_image(renderer, spec, target)
    return renderer
