"""Offline renders of a lab's frames into an output: in this process, in worker processes, or on the farm.

Frame i is at `start + i / fps` with iFrame = i, as in every offline render, so a clip rendered by
one process or by several is the same clip. A scene that keeps state from frame to frame (a
ping-pong target, or a target read before the pass that writes it) renders its frames in order in
this process; a stateless one may render in N worker processes, each with its own headless EGL
context ('spawn' start method: an EGL context does not survive fork).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ..base.errors import RenderError, ShaderlabError, UsageError
from ..base.interrupt import leave_interrupts_to_parent
from ..lab.lab import Lab
from ..outputs.files import (
    OutputSpec,
    PngStream,
    Progress,
    gif_note,
    require_openexr,
)
from ..outputs.video import Encoding, Sink, frame_image, is_8bit, require_ffmpeg

# ------------------------------------------------------------------ workers (one headless context each)

_worker: dict[str, Any] = {}


def _worker_init(options: dict[str, Any], target: str, spec_path: str, encoding: Encoding) -> None:
    leave_interrupts_to_parent()
    try:
        _worker["lab"] = Lab(**options)
        _worker["lab"].averaged = {target}
    except ShaderlabError as err:
        _worker["error"] = str(err)
    _worker.update(target=target, spec=OutputSpec(Path(spec_path)), encoding=encoding)


def _worker_frame(index: int):
    if "error" in _worker:
        return index, None, _worker["error"]
    try:
        lab = _worker["lab"]
        lab.goto(index).step()
        return index, frame_image(lab, _worker["target"], _worker["spec"], _worker["encoding"]), None
    except ShaderlabError as err:
        return index, None, str(err)


def _parallel_frames(options, target, spec, encoding, frames: range, jobs) -> Iterator[tuple[int, np.ndarray]]:
    """The frames in order, rendered by `jobs` spawned processes; at most 2 * jobs frames wait in memory."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=spawn,
        initializer=_worker_init,
        initargs=(options, target, str(spec.path), encoding),
    ) as pool:
        pending = []
        todo = iter(frames)
        try:
            for _ in frames:
                for index in todo:
                    pending.append(pool.submit(_worker_frame, index))
                    if len(pending) >= 2 * jobs:
                        break
                index, image, error = pending.pop(0).result()
                if error is not None:
                    raise RenderError(error)
                yield index, image
        finally:
            for future in pending:
                future.cancel()


def render_to(
    lab,
    spec: OutputSpec,
    *,
    frames: int = 1,
    target: str = "screen",
    jobs: int = 1,
    options: dict[str, Any] | None = None,
    progress: bool | None = None,
    encoding: Encoding | None = None,
    first: int = 0,
    warmup: int | None = None,
    farm: Any = None,
    draw: Any = None,
) -> int:
    """Render frames `first` .. `frames - 1` of a `frames`-frame clip of `lab` into `spec` (PNG,
    sequence, animation, MP4, .npy, raw frames on stdout); every frame keeps its number and time.

    The frames come from the lab's own loop; with jobs > 1 (a stateless scene and the lab's
    `options`) they come from `jobs` worker processes, each running a Lab of its own, and with
    `farm` (a `shaderlab._farm.Farm`) from Ray workers; the output is the same. A stateful scene
    starts `warmup` frames before `first` (the scene's `warmup` key unless given), or at frame 0.
    `draw(i)`, if given, renders frame i instead of `lab.step()` (one process).
    Returns the number of processes used.
    """
    encoding = encoding or Encoding()
    if spec.is_video:
        require_ffmpeg()
    if spec.is_exr:
        require_openexr()
    if encoding.bit_depth == 16 and (spec.is_animation or spec.is_video or spec.suffix != ".png"):
        raise UsageError(f"bit depth 16: {spec.path} is not a PNG; 16 bits are for .png (EXR holds half or float)")
    lab.read_check(target)  # an unknown target fails before any frame is rendered
    lab.averaged = {target}
    srgb = is_8bit(lab, target) or encoding.tonemap is not None
    if not 0 <= first < frames:
        raise UsageError(f"frames: the first frame {first} is not before the end {frames}")
    if lab.tile is not None and spec.suffix == ".png" and not spec.is_sequence:
        _stream_poster(lab, spec, frames, target, encoding, srgb, progress)
        return 1
    stateful = lab.plan.stateful
    if warmup is None:
        warmup = lab.scene.warmup
    if farm is None and jobs > 1 and stateful:
        print(
            f"note: '{lab.scene.name}' keeps state between frames (ping-pong); rendering its frames in order "
            "in one process",
            file=sys.stderr,
        )
        jobs = 1
    jobs = min(jobs, frames - first) if options is not None and draw is None else 1
    note = gif_note(lab.fps) if spec.suffix == ".gif" and frames - first > 1 else None
    if note:
        print(note, file=sys.stderr)
    audio = (lab.audio.path, lab.start + (lab.frame + first) / lab.fps) if lab.audio is not None else None
    sink = Sink(spec, lab.fps, lab.size, target, srgb, audio)
    bar = Progress(frames - first, "render", progress)
    ok = False
    try:
        if farm is not None:
            assert options is not None
            for i, image in farm.frames(options, lab, target, spec, encoding, first, frames, warmup):
                if image is not None:  # None: the worker wrote the frame itself (farm output folder)
                    sink.put(i, image)
            jobs = farm.used
        elif jobs > 1:
            assert options is not None
            for i, image in _parallel_frames(options, target, spec, encoding, range(first, frames), jobs):
                sink.put(i, image)
                bar.update(i + 1 - first)
        else:
            if draw is None:
                start = first if not stateful else 0 if warmup is None else max(0, first - warmup)
                lab.goto(start).step(first - start)  # a stateful scene's frames before the slice, not kept
            every = spec.is_sequence or spec.is_animation or spec.is_video or spec.is_stdout  # else only the last
            for i in range(first, frames):
                if draw is not None:  # the caller renders frame i its own way (a replayed session)
                    draw(i)
                else:
                    lab.step()
                if every or i == frames - 1:
                    sink.put(i, frame_image(lab, target, spec, encoding))
                bar.update(i + 1 - first)
        ok = True
    finally:
        sink.close(ok)
    return jobs


def _stream_poster(lab, spec: OutputSpec, frames: int, target: str, encoding: Encoding, srgb: bool, progress) -> None:
    """A tiled picture to PNG one row of tiles at a time: memory holds one band, never the picture."""
    lab.step(frames - 1)  # a tiled lab is stateless: earlier frames leave nothing behind
    lab.step()
    w, h = lab.size
    stream = PngStream(spec.path, (w, h), encoding.bit_depth, srgb)
    eight = is_8bit(lab, target)
    bands = -(-h // lab.tile[1])
    bar = Progress(bands, "tiles", progress)
    ok = False
    try:
        for done, (_, band) in enumerate(lab.bands(None if eight and encoding.bit_depth == 8 else "float32"), 1):
            stream.write(encoding.display(band, eight)[0])
            bar.update(done)
        ok = True
    finally:
        stream.close(keep=ok)
