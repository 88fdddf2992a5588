"""Offline renders of a lab's frames into an output: in this process, in worker processes, or on the farm.

Frame i is at `start + i / fps` with iFrame = i, as in every offline render, so a clip rendered by
one process or by several is the same clip. A scene that keeps state from frame to frame (a
ping-pong target, or a target read before the pass that writes it) renders its frames in order in
this process; a stateless one may render in N worker processes, each with its own headless EGL
context ('spawn' start method: an EGL context does not survive fork).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator, Mapping

from ..base.errors import UsageError
from ..base.memory import out_of_memory, require_memory
from ..base.paths import display_path
from ..lab.lab import Lab
from ..lab.options import RenderOptions, portable_scene, scene_and_options
from ..outputs.files import OutputSpec, PngStream, gif_note, require_openexr
from ..outputs.video import Encoding, Sink, frame_image, frame_png, is_8bit, require_ffmpeg
from .pool import run_in_processes
from .progress import Progress

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


# ------------------------------------------------------------------ workers (one headless context each)

_worker: dict[str, Any] = {}


def _worker_init(scene: Any, options: RenderOptions, target: str, spec_path: str, encoding: Encoding) -> None:
    _worker["lab"] = Lab(scene, options, watch=False)
    _worker["lab"].averaged = {target}
    _worker.update(target=target, spec=OutputSpec(Path(spec_path)), encoding=encoding)


def _worker_frame(index: int) -> tuple[int, np.ndarray]:
    lab = _worker["lab"]
    lab.goto(index).step()
    return index, frame_image(lab, _worker["target"], _worker["spec"], _worker["encoding"])


def _parallel_frames(
    scene: Any, options: RenderOptions, target: str, spec: OutputSpec, encoding: Encoding, frames: range, jobs: int
) -> Iterator[tuple[int, np.ndarray]]:
    """The frames in order, rendered by `jobs` spawned processes; at most 2 * jobs frames wait in memory."""
    initargs = (scene, options, target, str(spec.path), encoding)
    return run_in_processes(_worker_init, initargs, _worker_frame, frames, jobs)


def render_to(
    lab: Lab,
    spec: OutputSpec,
    *,
    frames: int = 1,
    target: str = "screen",
    jobs: int = 1,
    options: RenderOptions | Mapping[str, Any] | None = None,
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
    `options`: a RenderOptions, or `shaderlab.open`'s keywords with "scene") they come from `jobs`
    worker processes, each running a Lab of its own with those options, and with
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
    what = _require_output_memory(lab, spec, target, encoding, frames - first)
    stateful = lab.plan.stateful
    if warmup is None:
        warmup = lab.scene.warmup
    if farm is None and jobs > 1 and stateful:
        print(
            f"note: '{lab.scene.name}' keeps state between frames (ping-pong); rendering its frames in order "
            "in one process (each frame starts from the state the frame before left; a state saved with "
            "--save-state lets a later render --resume from it, but making it takes those frames)",
            file=sys.stderr,
        )
        jobs = 1
    jobs = min(jobs, frames - first) if options is not None and draw is None else 1
    if options is not None:
        scene, options = scene_and_options(options, lab._source)
    note = gif_note(lab.fps) if spec.suffix == ".gif" and frames - first > 1 else None
    if note:
        print(note, file=sys.stderr)
    audio = (lab.audio.path, lab.start + (lab.frame + first) / lab.fps) if lab.audio is not None else None
    sink = Sink(spec, lab.fps, lab.size, target, srgb, audio, png_level=encoding.png_level)
    bar = Progress(frames - first, "render", progress)
    ok = False
    try:
        if farm is not None:
            assert isinstance(options, RenderOptions)
            for i, image in farm.frames(scene, options, lab, target, spec, encoding, first, frames, warmup):
                if image is not None:  # None: the worker wrote the frame itself (farm output folder)
                    sink.put(i, image)
            jobs = farm.used
        elif jobs > 1:
            assert isinstance(options, RenderOptions)
            parallel = _parallel_frames(
                portable_scene(scene), options, target, spec, encoding, range(first, frames), jobs
            )
            for i, image in parallel:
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
                    png = frame_png(lab, target, encoding) if spec.suffix == ".png" and not every else None
                    if png is not None:
                        sink.put_png(png)
                    else:
                        sink.put(i, frame_image(lab, target, spec, encoding))
                bar.update(i + 1 - first)
        ok = True
    except MemoryError:
        raise out_of_memory(what) from None
    finally:
        sink.close(ok)
    return jobs


def _require_output_memory(lab: Lab, spec: OutputSpec, target: str, encoding: Encoding, count: int) -> str:
    """Refuse (RenderError, with the estimate) an output whose frames cannot fit in memory: the
    frame being read, and for an animation every frame it holds until it is written (the RGBA
    arrays and the images made of them). Returns the output in words."""
    size = lab.size if target == "screen" else lab.target_size(target)
    wide = spec.is_npy or spec.is_exr or encoding.bit_depth == 16 or not is_8bit(lab, target)
    frame_bytes = math.prod(size) * 4 * (4 if wide else 1)
    held = 2 * count * math.prod(size) * 4 if spec.is_animation else 0
    shown = "x".join(str(n) for n in size)
    frames = f", {count} frames held until it is written" if spec.is_animation else ""
    what = f"{display_path(spec.path)} at {shown}{frames}"
    require_memory(frame_bytes + held, what)
    return what


def _stream_poster(
    lab: Lab, spec: OutputSpec, frames: int, target: str, encoding: Encoding, srgb: bool, progress: bool | None
) -> None:
    """A tiled picture to PNG one row of tiles at a time: memory holds one band, never the picture."""
    lab.step(frames - 1)  # a tiled lab is stateless: earlier frames leave nothing behind
    lab.step()
    w, h = lab.size
    stream = PngStream(spec.path, (w, h), encoding.bit_depth, srgb)
    eight = is_8bit(lab, target)
    assert lab.tile is not None, "a poster is tiled"
    bands = -(-h // lab.tile[1])
    bar = Progress(bands, "tiles", progress)
    ok = False
    began = _clock()
    try:
        for done, (_, band) in enumerate(lab.bands(None if eight and encoding.bit_depth == 8 else "float32"), 1):
            stream.write(encoding.display(band, eight)[0])
            bar.update(done)
            if done == 1 and bands > 1:
                _warn_if_long(lab, band.shape[0] * w, _clock() - began)
        ok = True
    except MemoryError:
        raise out_of_memory(f"{display_path(spec.path)} at {w}x{h}") from None
    finally:
        stream.close(keep=ok)


_clock = time.monotonic
LONG_POSTER_S = 3600.0
"""A tiled poster estimated to take longer than this gets a note on stderr after its first band."""


def _warn_if_long(lab: Lab, pixels_done: int, seconds: float) -> None:
    """A note when the whole picture, at the first band's seconds per pixel, will take hours."""
    w, h = lab.size
    estimate = seconds / max(pixels_done, 1) * w * h
    if estimate > LONG_POSTER_S and lab.tile is not None:
        tiles = -(-w // lab.tile[0]) * -(-h // lab.tile[1])
        print(
            f"note: the {w}x{h} poster ({w * h / 1e6:.0f} megapixels in {tiles} tiles) will take about "
            f"{estimate / 3600:.1f} hours at the first band's rate ({seconds:.1f} s for "
            f"{pixels_done / 1e6:.1f} megapixels); Ctrl-C stops it",
            file=sys.stderr,
        )
