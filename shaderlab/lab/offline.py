"""Inline animations: `Lab.animate()` renders fixed-step frames into an MP4 or GIF that shows itself
in Jupyter."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import UsageError
from ..base.files import atomic_write
from ..outputs.files import (
    write_animation,
)
from ..outputs.video import VideoWriter, frame_count, require_ffmpeg
from .inputs import offline_inputs

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


# ------------------------------------------------------------------ inline animations (Lab.animate)


class Animation:
    """An encoded clip that shows itself inline in Jupyter: an MP4 `<video>` (with imageio-ffmpeg) or a
    GIF `<img>`, both as data URIs, so the notebook keeps it without any file beside it.

    `data` is the file's bytes, `format` "mp4" or "gif", `frames`, `fps` and `size` what it holds
    (an MP4 of an odd size holds one more edge row or column: H.264 needs even sizes).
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


# `lab` is a Lab, typed as Any because lab.py imports this module (an import back would be a cycle)
def animate(lab: Any, seconds: float = 4.0, fps: float | None = None, format: str | None = None) -> Animation:
    """`seconds` of fixed-step frames from the lab's next frame on, at `fps` (default: the lab's).

    Frame i is at the lab's next time plus i / fps, iFrame counting on from the lab's frame; the lab
    is left after the clip. MP4 when imageio-ffmpeg is installed, else GIF; `format` forces one.
    """
    import tempfile
    from dataclasses import replace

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
    # the lab goes on from the clip's end: its next frame is there, its last shown is one lab frame before
    lab.seek(t0 + count / fps)
    lab._sought = None
    return Animation(data, format, count, fps, writer.padded if writer is not None else lab.size)
