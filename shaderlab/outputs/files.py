"""Writing results: PNG (8 or 16 bits), frame sequences, animations (GIF/WebP/APNG), EXR and .npy.

PNGs of display values carry the sRGB chunk; EXR files hold linear light (Rec. 709 / sRGB
primaries, written in the file's chromaticities). A poster's PNG is written band by band
(`PngStream`), so the picture never has to be in memory whole.

Every file is written to a temporary name in the destination folder and moved
into place, so an interrupted render never leaves a partial file and never
destroys an existing good one. Frame sequences are encoded on a worker thread
so encoding overlaps rendering.
"""

from __future__ import annotations

import functools
import os
import re
import struct
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import RenderError, UsageError
from ..base.files import UMASK, atomic_write, new_private_file

if TYPE_CHECKING:
    import queue

    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = [
    "OutputSpec",
    "parse_output",
    "atomic_write",
    "write_png",
    "write_npy",
    "write_exr",
    "PngStream",
    "SequenceWriter",
    "write_animation",
    "ANIMATION_SUFFIXES",
    "gif_delays",
    "gif_note",
    "animation_fps",
    "describe",
]

ANIMATION_SUFFIXES = (".gif", ".webp", ".apng")
VIDEO_SUFFIXES = (".mp4",)  # written by shaderlab._video (the `video` extra)
IMAGE_SUFFIXES = (".png", ".npy", ".exr", ".jpg", ".jpeg", ".bmp", ".tga") + ANIMATION_SUFFIXES + VIDEO_SUFFIXES
EXR_EXTRA_MESSAGE = "writing .exr needs the OpenEXR binding: pip install 'shaderlab[exr]'"
SRGB_CHROMATICITIES = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)  # Rec. 709 primaries, D65 white
_PATTERN = re.compile(r"%0?\d*d")


class OutputSpec:
    def __init__(self, path: Path):
        self.path = path
        self.suffix = path.suffix.lower()
        self.is_sequence = bool(_PATTERN.search(path.name))
        self.is_animation = self.suffix in ANIMATION_SUFFIXES
        self.is_npy = self.suffix == ".npy"
        self.is_exr = self.suffix == ".exr"
        self.is_video = self.suffix in VIDEO_SUFFIXES
        self.is_stdout = str(path) == "-"  # raw RGBA8 frames on standard output (`-o -`)

    def frame_path(self, i: int) -> Path:
        return self.path.with_name(self.path.name % i)


def parse_output(text: str) -> OutputSpec:
    path = Path(text)
    spec = OutputSpec(path)
    if spec.is_stdout:
        return spec
    if spec.suffix not in IMAGE_SUFFIXES:
        raise UsageError(
            f"-o {text}: unknown output type '{spec.suffix or '(none)'}'; expected one of: "
            f"{', '.join(IMAGE_SUFFIXES)} (or a pattern like frames/%04d.png)"
        )
    if spec.is_sequence and (spec.is_animation or spec.is_npy or spec.is_video):
        raise UsageError(f"-o {text}: a %d pattern is for PNG and EXR frame sequences")
    parent = path.parent if str(path.parent) else Path(".")
    if spec.is_sequence and not parent.exists():  # `-o frames/%04d.png` makes its folder
        try:
            parent.mkdir(parents=True)
        except OSError as err:
            raise UsageError(f"-o {text}: cannot create folder '{parent}' ({err.strerror})") from None
    if not parent.is_dir():
        raise UsageError(f"-o {text}: folder '{parent}' does not exist")
    try:  # os.access is always true for root; creating a file is the real test
        fd, probe = new_private_file(parent, ".shaderlab-probe.")
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise UsageError(f"-o {text}: folder '{parent}' is not writable ({err.strerror})") from None
    return spec


def _pil_format(path: Path) -> str:
    return {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".bmp": "BMP", ".tga": "TGA"}[path.suffix.lower()]


def write_png(path: Path, image: np.ndarray, srgb: bool = True, level: int | None = None) -> None:
    """Write an (h, w, 4) uint8 image (uint16: a 16-bit PNG), row 0 at the top; .png through
    shaderlab's encoder (`outputs.png`, deflate `level` 0-9, default 6; the sRGB chunk when `srgb`),
    other formats with Pillow."""
    fmt = _pil_format(path)
    try:
        if fmt == "PNG":
            from .png import DEFAULT_LEVEL, encode_png

            pixels = np.ascontiguousarray(image)
            h, w, c = pixels.shape
            bits = 16 if pixels.dtype == np.uint16 else 8
            chosen = DEFAULT_LEVEL if level is None else level
            data = encode_png(pixels.tobytes(), w, h, c, bits, level=chosen, srgb=srgb)
            atomic_write(path, functools.partial(Path.write_bytes, data=data))
            return
        from PIL import Image

        img = Image.fromarray(np.ascontiguousarray(image), "RGBA")
        if fmt == "JPEG":
            img = img.convert("RGB")
        atomic_write(path, lambda tmp: img.save(tmp, format=fmt))
    except OSError as err:
        raise RenderError(f"cannot write {path}: {err.strerror or err}") from None


def write_npy(path: Path, array: np.ndarray) -> None:
    try:
        atomic_write(path, lambda tmp: np.save(open(tmp, "wb"), np.ascontiguousarray(array, "f4")))
    except OSError as err:
        raise RenderError(f"cannot write {path}: {err.strerror or err}") from None


def require_openexr() -> Any:
    try:
        import OpenEXR
    except ImportError:
        raise UsageError(EXR_EXTRA_MESSAGE) from None
    return OpenEXR


def write_exr(path: Path, image: np.ndarray, half: bool = True) -> None:
    """Write linear float (h, w, 4) as an EXR (RGBA, ZIP, half or float; row 0 at the top)."""
    openexr = require_openexr()
    pixels = np.ascontiguousarray(image, "f2" if half else "f4")
    header = {
        "compression": openexr.ZIP_COMPRESSION,
        "type": openexr.scanlineimage,
        "chromaticities": SRGB_CHROMATICITIES,
    }

    def save(tmp: Path) -> None:
        with openexr.File(header, {"RGBA": pixels}) as exr:
            exr.write(str(tmp))

    try:
        atomic_write(path, save)
    except OSError as err:
        raise RenderError(f"cannot write {path}: {err.strerror or err}") from None
    except Exception as err:  # the binding raises its own errors for a bad path or a full disk
        if isinstance(err, (UsageError, RenderError)):
            raise
        raise RenderError(f"cannot write {path}: {err}") from None


def write_animation(path: Path, frames: list[np.ndarray], fps: float) -> None:
    from PIL import Image

    images = [Image.fromarray(f, "RGBA") for f in frames]
    suffix = path.suffix.lower()
    duration: int | list[int] = gif_delays(len(images), fps) if suffix == ".gif" else max(1, round(1000.0 / fps))

    def save(tmp: Path) -> None:
        if suffix == ".gif":
            rgb = [im.convert("RGB").quantize(colors=255, method=Image.Quantize.MEDIANCUT) for im in images]
            rgb[0].save(tmp, format="GIF", save_all=True, append_images=rgb[1:], duration=duration, loop=0)
        elif suffix == ".webp":
            images[0].save(
                tmp,
                format="WEBP",
                save_all=True,
                append_images=images[1:],
                duration=duration,
                loop=0,
                lossless=True,
                method=0,
            )
        else:
            images[0].save(tmp, format="PNG", save_all=True, append_images=images[1:], duration=duration, loop=0)

    try:
        atomic_write(path, save)
    except OSError as err:
        raise RenderError(f"cannot write {path}: {err.strerror or err}") from None


def _png_chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def _png_head(w: int, h: int, bit_depth: int, srgb: bool) -> bytes:
    head = b"\x89PNG\r\n\x1a\n" + _png_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bit_depth, 6, 0, 0, 0))
    if srgb:  # sRGB, rendering intent perceptual; gAMA as the PNG spec recommends beside it
        head += _png_chunk(b"sRGB", b"\x00") + _png_chunk(b"gAMA", struct.pack(">I", 45455))
    return head


def _png_rows(image: np.ndarray) -> bytes:
    """Filtered scanlines of RGBA uint8 or uint16 rows: 'sub' filter on the big-endian bytes."""
    h, w, c = image.shape
    if image.dtype == np.uint16:
        data = image.astype(">u2").view(np.uint8).reshape(h, w * c * 2)
        bpp = 2 * c
    else:
        data = image.reshape(h, w * c)
        bpp = c
    raw = np.empty((h, data.shape[1] + 1), np.uint8)
    raw[:, 0] = 1  # filter type 1 (sub): difference to the byte one pixel to the left, modulo 256
    raw[:, 1 : bpp + 1] = data[:, :bpp]
    np.subtract(data[:, bpp:], data[:, :-bpp], out=raw[:, bpp + 1 :])
    return raw.tobytes()


GIF_MIN_DELAY_MS = 20  # browsers play a GIF frame delay under 20 ms as 100 ms


def gif_delays(count: int, fps: float) -> list[int]:
    """Frame delays in ms for a GIF: whole centiseconds (the format's unit) whose running sum follows
    the clip's clock (30 fps: 30, 40, 30, ...), each at least GIF_MIN_DELAY_MS."""
    step = max(1000.0 / fps, GIF_MIN_DELAY_MS)
    ends = [round((i + 1) * step / 10.0) * 10 for i in range(count)]
    # each delay is a multiple of 10 more than step - 10 >= 10 ms, so at least 20 ms
    return [b - a for a, b in zip([0, *ends[:-1]], ends, strict=True)]


def animation_fps(spec: "OutputSpec", scene: Any) -> float | None:
    """The frame rate for an animation when none is asked for: a GIF of a single file or a Shadertoy
    import (which play at the display's rate, so their 60 fps is no choice of theirs) at the fastest
    rate a GIF plays in real time; None (the scene's) otherwise."""
    fastest = 1000.0 / GIF_MIN_DELAY_MS
    if spec.suffix == ".gif" and getattr(scene, "shadertoy", False) and scene.fps > fastest:
        return fastest
    return None


def gif_note(fps: float) -> str | None:
    """What to tell the user when a GIF cannot play at `fps`."""
    if 1000.0 / fps >= GIF_MIN_DELAY_MS:
        return None
    return (
        f"note: a GIF frame lasts at least {GIF_MIN_DELAY_MS} ms (browsers play shorter delays at 100 ms), so this "
        f"{fps:g} fps clip plays at {1000 / GIF_MIN_DELAY_MS:g} fps; use --fps 50 or less, or .webp/.mp4, for real time"
    )


def even_size(size: tuple[int, int]) -> tuple[int, int]:
    """The size an MP4 holds: yuv420p needs even sizes, so an odd side gains one edge row or column."""
    return (size[0] + size[0] % 2, size[1] + size[1] % 2)


def describe(spec: "OutputSpec", size: tuple[int, ...], frames: int = 1, first: int = 0) -> str:
    """`wrote PATH (WxH, N frames, 12.5 KiB)`: what a writing command prints (a sequence names its
    first and last file; `first`: the number of the first frame of a slice). An MP4 says the size it
    holds, and the rendered size when it was padded to even."""
    shown = "x".join(str(n) for n in size)
    if spec.is_video and len(size) == 2 and even_size((size[0], size[1])) != tuple(size):
        padded = even_size((size[0], size[1]))
        shown = f"{padded[0]}x{padded[1]}, padded from {shown}: H.264 needs even sizes"
    count = f"{frames} frame{'s' if frames != 1 else ''}"
    if spec.is_stdout:
        return f"wrote {count} of raw RGBA8 ({shown}) to standard output"
    if frames > 1 and not (spec.is_sequence or spec.is_animation or spec.is_video):
        count = f"the last of {frames} frames"
    if spec.is_sequence:
        return f"wrote {spec.frame_path(first)} .. {spec.frame_path(first + frames - 1).name} ({shown}, {count})"
    try:
        nbytes = spec.path.stat().st_size
        extra = f", {nbytes / 1024:.1f} KiB" if nbytes < 2**20 else f", {nbytes / 2**20:.1f} MiB"
    except OSError:
        extra = ""
    return f"wrote {spec.path} ({shown}, {count}{extra})"


def encode_png_fast(image: np.ndarray, level: int = 1, srgb: bool = True) -> bytes:
    """PNG bytes of an (h, w, 4) uint8 or uint16 image (row 0 at the top): 'sub' filter, zlib `level`.

    Written here rather than through Pillow because zlib releases the GIL, so
    several of these run in parallel with each other and with rendering; Pillow's
    encoder holds it (measured: 4.5 ms a 512x512 frame in one thread either way,
    but only this one scales with threads). Pillow cannot write 16-bit RGBA either.
    """
    h, w, _ = image.shape
    bit_depth = 16 if image.dtype == np.uint16 else 8
    return (
        _png_head(w, h, bit_depth, srgb)
        + _png_chunk(b"IDAT", zlib.compress(_png_rows(image), level))
        + _png_chunk(b"IEND", b"")
    )


class PngStream:
    """A PNG written band by band (a poster): memory holds one band, never the picture.

    The file is a temporary next to `path` until `close()` moves it into place.
    """

    def __init__(self, path: Path, size: tuple[int, int], bit_depth: int = 8, srgb: bool = True, level: int = 1):
        self.path = Path(path)
        self.size, self.bit_depth = size, bit_depth
        self.rows = 0
        fd, tmp = new_private_file(self.path.parent or ".", f".{self.path.name}.", ".tmp")
        self.tmp = Path(tmp)
        self.file = os.fdopen(fd, "wb")
        self.zip = zlib.compressobj(level)
        try:
            self.file.write(_png_head(size[0], size[1], bit_depth, srgb))
        except OSError as err:
            self.close(keep=False)
            raise RenderError(f"cannot write {self.path}: {err.strerror or err}") from None

    def write(self, rows: np.ndarray) -> None:
        """The next rows (top to bottom), (n, width, 4) uint8 or uint16."""
        assert rows.shape[1] == self.size[0] and (rows.dtype == np.uint16) == (self.bit_depth == 16)
        try:
            data = self.zip.compress(_png_rows(np.ascontiguousarray(rows)))
            if data:
                self.file.write(_png_chunk(b"IDAT", data))
        except OSError as err:
            self.close(keep=False)
            raise RenderError(f"cannot write {self.path}: {err.strerror or err}") from None
        self.rows += rows.shape[0]

    def close(self, keep: bool = True) -> None:
        try:
            if keep:
                assert self.rows == self.size[1], f"{self.rows} of {self.size[1]} rows written"
                self.file.write(_png_chunk(b"IDAT", self.zip.flush()) + _png_chunk(b"IEND", b""))
            self.file.close()
            if keep:
                os.chmod(self.tmp, 0o666 & ~UMASK)
                os.replace(self.tmp, self.path)
        except OSError as err:
            keep = False
            raise RenderError(f"cannot write {self.path}: {err.strerror or err}") from None
        finally:
            if not keep and self.tmp.exists():
                self.tmp.unlink()


class SequenceWriter:
    """Writes numbered PNGs on worker threads while the caller renders the next frames.

    Each file is written atomically; `close()` waits for every queued frame and
    re-raises a write failure, so an interrupted sequence keeps all frames it
    handed over, complete, with no gaps.
    """

    def __init__(self, spec: OutputSpec, workers: int | None = None, depth: int = 8, srgb: bool = True, level: int = 1):
        import queue  # with threading: only a sequence writes frames on threads
        import threading

        self.spec = spec
        self.srgb = srgb
        self.level = level  # deflate effort: 1 keeps encoding ahead of rendering
        self.queue: queue.Queue[tuple[int, np.ndarray] | None] = queue.Queue(maxsize=depth)
        self.error: BaseException | None = None
        count = workers or max(1, min(2, os.cpu_count() or 1))
        self.threads = [threading.Thread(target=self._run, name=f"png-writer-{i}", daemon=True) for i in range(count)]
        for t in self.threads:
            t.start()

    def _run(self) -> None:
        while True:
            item = self.queue.get()
            if item is None:
                return
            if self.error is None:
                index, image = item
                path = self.spec.frame_path(index)
                try:
                    if self.spec.is_exr:
                        write_exr(path, image, half=image.dtype == np.float16)
                        continue
                    data = encode_png_fast(image, level=self.level, srgb=self.srgb)
                    atomic_write(path, functools.partial(Path.write_bytes, data=data))
                except OSError as err:
                    self.error = RenderError(f"cannot write {path}: {err.strerror or err}")
                except BaseException as err:
                    self.error = err

    def put(self, index: int, image: np.ndarray) -> None:
        if self.error is not None:
            raise self.error
        self.queue.put((index, image))

    def close(self) -> None:
        for _ in self.threads:
            self.queue.put(None)
        for t in self.threads:
            t.join()
        if self.error is not None:
            raise self.error
