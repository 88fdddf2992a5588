"""Offline output of a lab's frames: images, sequences, animations, MP4 (imageio-ffmpeg), .npy, and
parallel frame rendering.

Frame i is at `start + i / fps` with iFrame = i, as in every offline render, so
a clip rendered by one process or by several is the same clip. A scene that
keeps state from frame to frame (a ping-pong target, or a target read before
the pass that writes it) renders its frames in order in this process; a
stateless one may render in N worker processes, each with its own headless EGL
context ('spawn' start method: an EGL context does not survive fork).

Encoding overlaps rendering: PNG sequences use `SequenceWriter` (a worker
thread); MP4 frames go to ffmpeg, a separate process, through a queue and a
feeder thread. The ffmpeg binary comes with imageio-ffmpeg (the `video` extra).
"""

from __future__ import annotations

import math
import queue
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ._errors import RenderError, ShaderlabError, UsageError
from ._output import (
    OutputSpec,
    PngStream,
    Progress,
    SequenceWriter,
    atomic_write,
    gif_note,
    require_openexr,
    write_animation,
    write_exr,
    write_npy,
    write_png,
)

__all__ = [
    "VIDEO_EXTRA_MESSAGE",
    "require_ffmpeg",
    "VideoWriter",
    "frame_count",
    "render_to",
    "Encoding",
    "Animation",
    "animate",
]


@dataclass(frozen=True)
class Encoding:
    """How a target's values become a file's.

    8-bit targets hold sRGB display values: PNGs get them as they are (16 bits: without the 8-bit
    rounding of a supersampled frame), EXR files the linear light they encode. Float targets hold
    linear light: EXR files get it as it is; an 8/16-bit file gets it clipped to [0, 1] as it is
    (data, no colour chunk) unless `tonemap` names a curve (then exposure, curve, sRGB encoding).
    """

    bit_depth: int = 8
    tonemap: str | None = None
    exposure: float = 1.0
    exr_half: bool = True

    def display(self, image: np.ndarray, is_8bit: bool) -> tuple[np.ndarray, bool]:
        """(h, w, 4) values for an 8/16-bit file and whether they are sRGB. `image`: what `read()` gives."""
        if image.dtype == np.uint8:
            if self.bit_depth == 8:
                return image, is_8bit
            image = image.astype("f4") / np.float32(255.0)
        if is_8bit:
            return self._quantize(image), True
        if self.tonemap is not None:
            from ._color import tonemap

            return self._quantize(tonemap(image, self.tonemap, self.exposure)), True
        return self._quantize(np.clip(image, 0.0, 1.0)), False

    def _quantize(self, values: np.ndarray) -> np.ndarray:
        top = 65535.0 if self.bit_depth == 16 else 255.0
        return np.clip(np.rint(values * top), 0, top).astype("u2" if self.bit_depth == 16 else "u1")


def _is_8bit(lab, target: str) -> bool:
    from ._color import is_8bit

    return is_8bit(lab.plan.targets[target].target.format)


def frame_image(lab, target: str, spec: OutputSpec, encoding: Encoding) -> np.ndarray:
    """The lab's current frame of `target` as the output `spec` stores it."""
    if spec.is_exr:
        dtype = "f2" if encoding.exr_half else "f4"
        if lab.tile is not None:  # a poster: filled band by band, never a float32 copy of it whole
            w, h = lab.size
            image = np.empty((h, w, 4), dtype)
            for top, band in lab.bands(linear=True):
                image[top : top + band.shape[0]] = band
            return image
        linear = lab.read_linear(target)
        if linear.ndim != 3:
            raise UsageError(f"target '{target}' is a 3D target: write it as .npy")
        return linear.astype(dtype)
    if spec.is_npy:
        return lab.read(target, "float32")
    eight = _is_8bit(lab, target)
    raw = lab.read(target, None if eight and encoding.bit_depth == 8 else "float32")
    return encoding.display(raw, eight)[0]


VIDEO_EXTRA_MESSAGE = "writing .mp4 needs imageio-ffmpeg (it brings its own ffmpeg): pip install 'shaderlab[video]'"


def require_ffmpeg():
    """Return the imageio_ffmpeg module, or raise UsageError naming the `video` extra."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise UsageError(VIDEO_EXTRA_MESSAGE) from None
    return imageio_ffmpeg


def frame_count(duration: float, fps: float) -> int:
    """Frames in a clip of `duration` seconds: the frame times start, start + 1/fps, ... stay below the end."""
    return max(1, math.ceil(duration * fps - 1e-9))


class VideoWriter:
    """H.264 MP4 (yuv420p, plays everywhere) through imageio-ffmpeg; frames are fed from a worker thread.

    Odd sizes are padded by one edge row/column, since yuv420p needs even sizes.
    The file appears only when `close()` succeeds (atomic move of a temporary).
    """

    def __init__(
        self, path: Path, fps: float, size: tuple[int, int], depth: int = 8, audio: tuple[Path, float] | None = None
    ):
        ffmpeg = require_ffmpeg()
        self.path = Path(path)
        self.fps = fps
        self.frames = 0
        self.audio = audio  # (track, time of the first frame): muxed in as AAC when the video is done
        self.size = size
        self.padded = (size[0] + size[0] % 2, size[1] + size[1] % 2)
        self.tmp = self.path.with_name(f".{self.path.name}.tmp.mp4")
        self.error: BaseException | None = None
        self.queue: queue.Queue = queue.Queue(maxsize=depth)
        self._frames = ffmpeg.write_frames(
            str(self.tmp),
            self.padded,
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=8,
            macro_block_size=1,
            ffmpeg_log_level="error",
        )
        self._frames.send(None)
        self.thread = threading.Thread(target=self._run, name="mp4-writer", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while True:
            image = self.queue.get()
            if image is None:
                return
            if self.error is None:
                try:
                    self._frames.send(image)
                except BaseException as err:
                    self.error = err

    def put(self, index: int, image: np.ndarray) -> None:
        if self.error is not None:
            raise RenderError(f"cannot write {self.path}: {self.error}")
        rgb = np.ascontiguousarray(image[..., :3])
        pad_y, pad_x = self.padded[1] - rgb.shape[0], self.padded[0] - rgb.shape[1]
        if pad_x or pad_y:
            rgb = np.pad(rgb, ((0, pad_y), (0, pad_x), (0, 0)), mode="edge")
        self.queue.put(rgb)
        self.frames += 1

    def close(self, keep: bool = True) -> None:
        self.queue.put(None)
        self.thread.join()
        try:
            self._frames.close()
        except BaseException as err:
            self.error = self.error or err
        if keep and self.error is None:
            try:
                if self.audio is not None:
                    from ._audio import mux_audio

                    track, start = self.audio
                    atomic_write(self.path, lambda tmp: mux_audio(self.tmp, track, start, self.frames / self.fps, tmp))
                else:
                    atomic_write(self.path, lambda tmp: Path(self.tmp).replace(tmp))
            except OSError as err:
                self.error = err
        if Path(self.tmp).exists():
            Path(self.tmp).unlink()
        if keep and self.error is not None:
            raise RenderError(f"cannot write {self.path}: {self.error}")


class _Sink:
    """Where the frames of one output go, in frame order."""

    def __init__(
        self,
        spec: OutputSpec,
        fps: float,
        size: tuple[int, int],
        target: str,
        srgb: bool = True,
        audio: tuple[Path, float] | None = None,
    ):
        self.spec, self.fps = spec, fps
        self.srgb = srgb
        self.images: list[np.ndarray] = []
        self.last: np.ndarray | None = None
        self.writer = None
        if spec.is_stdout:
            self.writer = _StdoutWriter()
        elif spec.is_sequence:
            self.writer = SequenceWriter(spec, srgb=srgb)
        elif spec.is_video:
            self.writer = VideoWriter(spec.path, fps, size, audio=audio)

    def put(self, index: int, image: np.ndarray) -> None:
        if isinstance(self.writer, SequenceWriter):
            self.writer.put(index, image)
        elif self.writer is not None:
            self.writer.put(index, _rgba8(image))
        elif self.spec.is_animation:
            self.images.append(_rgba8(image))
        else:
            self.last = image

    def close(self, ok: bool) -> None:
        if isinstance(self.writer, VideoWriter):
            self.writer.close(keep=ok)
        elif self.writer is not None:
            self.writer.close()
        if not ok:
            return
        if self.spec.is_animation:
            write_animation(self.spec.path, self.images, self.fps)
        elif self.writer is None and self.last is not None:
            if self.spec.is_npy:
                write_npy(self.spec.path, self.last)
            elif self.spec.is_exr:
                write_exr(self.spec.path, self.last, half=self.last.dtype == np.float16)
            else:
                write_png(self.spec.path, self.last, srgb=self.srgb)


class _StdoutWriter:
    """`-o -`: each frame's RGBA8 bytes (row 0 at the top) on standard output, in frame order."""

    def put(self, index: int, image: np.ndarray) -> None:
        try:
            sys.stdout.buffer.write(np.ascontiguousarray(image).tobytes())
            sys.stdout.buffer.flush()
        except ValueError as err:  # a closed pipe (BrokenPipeError) ends the command quietly: exit 141
            raise RenderError(f"cannot write frame {index} to standard output: {err}") from None

    def close(self) -> None:
        pass


def _rgba8(image: np.ndarray) -> np.ndarray:
    if image.dtype == np.uint16:
        return (image >> 8).astype("u1")
    if image.dtype != np.uint8:
        image = np.clip(np.rint(image * 255.0), 0, 255).astype("u1")
    return image


# ------------------------------------------------------------------ workers (one headless context each)

_worker: dict[str, Any] = {}


def _worker_init(options: dict[str, Any], target: str, spec_path: str, encoding: Encoding) -> None:
    from ._lab import Lab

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
    srgb = _is_8bit(lab, target) or encoding.tonemap is not None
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
    sink = _Sink(spec, lab.fps, lab.size, target, srgb, audio)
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
    eight = _is_8bit(lab, target)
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


# ------------------------------------------------------------------ inline animations (Lab.animate)


class Animation:
    """An encoded clip that shows itself inline in Jupyter: an MP4 `<video>` (with imageio-ffmpeg) or a
    GIF `<img>`, both as data URIs, so the notebook keeps it without any file beside it.

    `data` is the file's bytes, `format` "mp4" or "gif", `frames`, `fps` and `size` what it holds.
    `save(path)` writes it (atomically); the suffix must match the format.
    """

    def __init__(self, data: bytes, format: str, frames: int, fps: float, size: tuple[int, int]):
        self.data, self.format, self.frames, self.fps, self.size = data, format, frames, fps, size

    @property
    def mimetype(self) -> str:
        return "video/mp4" if self.format == "mp4" else "image/gif"

    def data_uri(self) -> str:
        import base64

        return f"data:{self.mimetype};base64," + base64.b64encode(self.data).decode("ascii")

    def _repr_html_(self) -> str:
        w, h = self.size
        if self.format == "mp4":
            return (
                f'<video width="{w}" height="{h}" controls autoplay loop muted playsinline '
                f'src="{self.data_uri()}"></video>'
            )
        return f'<img width="{w}" height="{h}" src="{self.data_uri()}" alt="animation, {self.frames} frames"/>'

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        if path.suffix.lower() != f".{self.format}":
            raise UsageError(f"{path}: this animation is {self.format.upper()}; save it as a .{self.format} file")
        atomic_write(path, lambda tmp: tmp.write_bytes(self.data))
        return path

    def __repr__(self) -> str:
        return f"<shaderlab.Animation {self.format} {self.size[0]}x{self.size[1]} {self.frames} frames at {self.fps:g} fps>"


def animate(lab, seconds: float = 4.0, fps: float | None = None, format: str | None = None) -> Animation:
    """`seconds` of fixed-step frames from the lab's next frame on, at `fps` (default: the lab's).

    Frame i is at the lab's next time plus i / fps, iFrame counting on from the lab's frame; the lab
    is left after the clip. MP4 when imageio-ffmpeg is installed, else GIF; `format` forces one.
    """
    import tempfile
    from dataclasses import replace

    from ._lab import offline_inputs

    fps = float(lab.fps if fps is None else fps)
    if not fps > 0 or not math.isfinite(fps):
        raise UsageError(f"animate: fps must be a number greater than 0, found {fps!r}")
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise UsageError(f"animate: seconds must be a number greater than 0, found {seconds!r}")
    if format is None:
        try:
            require_ffmpeg()
            format = "mp4"
        except UsageError:
            format = "gif"
    if format not in ("mp4", "gif"):
        raise UsageError(f"animate: format must be 'mp4' or 'gif', found {format!r}")
    count = frame_count(seconds, fps)
    t0 = lab.start + lab.frame / lab.fps
    first = lab.frame
    with tempfile.TemporaryDirectory(prefix="shaderlab-animate-") as folder:
        path = Path(folder) / f"clip.{format}"
        writer = VideoWriter(path, fps, lab.size) if format == "mp4" else None
        images: list[np.ndarray] = []
        ok = False
        try:
            for i in range(count):
                inputs = offline_inputs(t0, fps, i, lab.scene.mouse)
                lab.draw(replace(inputs, frame=first + i))
                image = lab.read("screen", "uint8")
                if writer is not None:
                    writer.put(i, image)
                else:
                    images.append(image)
            ok = True
        finally:
            if writer is not None:
                writer.close(keep=ok)
        if writer is None:
            write_animation(path, images, fps)
        data = path.read_bytes()
    lab.seek(t0 + count / fps)
    return Animation(data, format, count, fps, lab.size)
