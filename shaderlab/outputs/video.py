"""Frames to files: how a target's values become a file's (`Encoding`), MP4 through imageio-ffmpeg,
raw frames on standard output, and the sink that sends each frame of a clip where its output wants it.

Encoding overlaps rendering: PNG sequences use `SequenceWriter` (a worker thread); MP4 frames go to
ffmpeg, a separate process, through a queue and a feeder thread. The ffmpeg binary comes with
imageio-ffmpeg (the `video` extra).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import RenderError, UsageError
from ..base.files import atomic_write
from ..outputs.files import (
    OutputSpec,
    SequenceWriter,
    even_size,
    write_animation,
    write_exr,
    write_npy,
    write_png,
)

if TYPE_CHECKING:
    import queue

    import numpy as np
else:
    from ..base.lazy import numpy as np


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
    png_level: int | None = None  # deflate effort 0-9; None: 6 for one image, 1 for a sequence's frames

    def display(self, image: np.ndarray, is_8bit: bool) -> tuple[np.ndarray, bool]:
        """(h, w, 4) values for an 8/16-bit file and whether they are sRGB. `image`: what `read()` gives."""
        if image.dtype == np.uint8:
            if self.bit_depth == 8:
                return image, is_8bit
            image = image.astype("f4") / np.float32(255.0)
        if is_8bit:
            return self._quantize(image), True
        if self.tonemap is not None:
            from ..base.color import tonemap

            return self._quantize(tonemap(image, self.tonemap, self.exposure)), True
        return self._quantize(np.clip(image, 0.0, 1.0)), False

    def _quantize(self, values: np.ndarray) -> np.ndarray:
        top = 65535.0 if self.bit_depth == 16 else 255.0
        quantized: np.ndarray = np.clip(np.rint(values * top), 0, top).astype("u2" if self.bit_depth == 16 else "u1")
        return quantized


# `lab: Any`: the Lab lives in a layer above outputs, which cannot import it
def is_8bit(lab: Any, target: str) -> bool:
    from ..base.color import is_8bit

    return is_8bit(lab.plan.targets[target].target.format)


def frame_png(lab: Any, target: str, encoding: Encoding) -> bytes | None:
    """The lab's current frame of an 8-bit target as PNG bytes, straight from the read-back bytes
    (no numpy, no Pillow); None where the frame needs more than that (16 bits, a tone curve, a
    float target, an averaged or tiled frame): `frame_image` then."""
    if encoding.bit_depth != 8 or encoding.tonemap is not None or not is_8bit(lab, target):
        return None
    shown = lab.read_shown_bytes(target)
    if shown is None:
        return None
    data, (w, h) = shown
    from .png import DEFAULT_LEVEL, encode_png

    level = DEFAULT_LEVEL if encoding.png_level is None else encoding.png_level
    return encode_png(data, w, h, 4, bottom_up=True, level=level, srgb=True)


def frame_image(lab: Any, target: str, spec: OutputSpec, encoding: Encoding) -> np.ndarray:
    """The lab's current frame of `target` as the output `spec` stores it."""
    if spec.is_exr:
        dtype = "f2" if encoding.exr_half else "f4"
        if lab.tile is not None:  # a poster: filled band by band, never a float32 copy of it whole
            w, h = lab.size
            image = np.empty((h, w, 4), dtype)
            for top, band in lab.bands(linear=True):
                image[top : top + band.shape[0]] = band
            return image
        linear: np.ndarray = lab.read_linear(target)
        if linear.ndim != 3:
            raise UsageError(f"target '{target}' is a 3D target: write it as .npy")
        return linear.astype(dtype)
    if spec.is_npy:
        data: np.ndarray = lab.read(target, "float32")
        return data
    eight = is_8bit(lab, target)
    raw = lab.read(target, None if eight and encoding.bit_depth == 8 else "float32")
    return encoding.display(raw, eight)[0]


VIDEO_EXTRA_MESSAGE = "writing .mp4 needs imageio-ffmpeg (it brings its own ffmpeg): pip install 'shaderlab[video]'"


def require_ffmpeg() -> Any:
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
        import queue  # with threading: only an MP4 writes on a thread
        import threading

        ffmpeg = require_ffmpeg()
        self.path = Path(path)
        self.fps = fps
        self.frames = 0
        self.audio = audio  # (track, time of the first frame): muxed in as AAC when the video is done
        self.size = size
        self.padded = even_size(size)
        self.tmp = self.path.with_name(f".{self.path.name}.tmp.mp4")
        self.error: BaseException | None = None
        self.queue: queue.Queue[np.ndarray | None] = queue.Queue(maxsize=depth)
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
                    from .audio import mux_audio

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


class Sink:
    """Where the frames of one output go, in frame order."""

    def __init__(
        self,
        spec: OutputSpec,
        fps: float,
        size: tuple[int, int],
        target: str,
        srgb: bool = True,
        audio: tuple[Path, float] | None = None,
        png_level: int | None = None,
    ):
        self.spec, self.fps = spec, fps
        self.png_level = png_level
        self.srgb = srgb
        self.images: list[np.ndarray] = []
        self.last: np.ndarray | None = None
        self.png: bytes | None = None  # a single PNG encoded already (`frame_png`)
        self.writer: StdoutWriter | SequenceWriter | VideoWriter | None = None
        if spec.is_stdout:
            self.writer = StdoutWriter()
        elif spec.is_sequence:
            self.writer = SequenceWriter(spec, srgb=srgb, level=1 if png_level is None else png_level)
        elif spec.is_video:
            self.writer = VideoWriter(spec.path, fps, size, audio=audio)

    def put_png(self, data: bytes) -> None:
        """The clip's one picture as PNG bytes (a single .png output)."""
        self.png = data

    def put(self, index: int, image: np.ndarray) -> None:
        if isinstance(self.writer, SequenceWriter):
            self.writer.put(index, image)
        elif self.writer is not None:
            self.writer.put(index, rgba8(image))
        elif self.spec.is_animation:
            self.images.append(rgba8(image))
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
        elif self.png is not None:
            data = self.png
            try:
                atomic_write(self.spec.path, lambda tmp: tmp.write_bytes(data))
            except OSError as err:
                raise RenderError(f"cannot write {self.spec.path}: {err.strerror or err}") from None
        elif self.writer is None and self.last is not None:
            if self.spec.is_npy:
                write_npy(self.spec.path, self.last)
            elif self.spec.is_exr:
                write_exr(self.spec.path, self.last, half=self.last.dtype == np.float16)
            else:
                write_png(self.spec.path, self.last, srgb=self.srgb, level=self.png_level)


class StdoutWriter:
    """`-o -`: each frame's RGBA8 bytes (row 0 at the top) on standard output, in frame order."""

    def put(self, index: int, image: np.ndarray) -> None:
        try:
            sys.stdout.buffer.write(np.ascontiguousarray(image).tobytes())
            sys.stdout.buffer.flush()
        except ValueError as err:  # a closed pipe (BrokenPipeError) ends the command quietly: exit 141
            raise RenderError(f"cannot write frame {index} to standard output: {err}") from None

    def close(self) -> None:
        pass


def rgba8(image: np.ndarray) -> np.ndarray:
    if image.dtype == np.uint16:
        high_bytes: np.ndarray = (image >> 8).astype("u1")
        return high_bytes
    if image.dtype != np.uint8:
        image = np.clip(np.rint(image * 255.0), 0, 255).astype("u1")
    return image
