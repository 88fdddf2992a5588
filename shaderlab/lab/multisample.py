"""Frames rendered several times: supersampling (N x N sub-pixel samples), motion blur (samples
across the open shutter) and tiled posters (a picture larger than the driver's textures, cut
into tiles), each averaged in linear light on the GPU. Only stateless scenes can: a scene that
keeps state from frame to frame would see each frame several times."""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any, Iterator

from ..base.errors import UsageError
from ..base.uniforms import FrameInputs
from ..gl.executor import Executor
from ..planning.plan import Plan
from ..scene.model import Scene, stateful_reason
from .options import check_size

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Multisampling", "sample_offsets", "shutter_times", "POSTER_PIXELS", "POSTER_TILE"]


class Multisampling:
    """The Lab's samples and tiles: `_samples` (each render's time offset and sub-pixel offset),
    `averaged` (the 2D targets a multi-sample frame averages), `_resolved` (their averages for the
    current frame), `tile` (a poster's tile size, or None) and `_full` (the whole picture's size)."""

    ctx: Any
    executor: Executor
    plan: Plan
    scene: Scene
    ssaa: int
    shutter: float
    motion_samples: int
    tile: tuple[int, int] | None
    averaged: set[str]
    _full: tuple[int, int]
    _samples: list[tuple[float, tuple[float, float]]]
    _resolved: dict[str, np.ndarray]
    _last_inputs: FrameInputs | None

    if TYPE_CHECKING:

        def step(self, n: int = 1) -> Any: ...

        def read(self, target: str = "screen", dtype: Any = None) -> np.ndarray: ...

        def read_linear(self, target: str = "screen") -> np.ndarray: ...

        def _apply_keys(self, time: float) -> None: ...

    @property
    def multisample(self) -> bool:
        """True when a frame is several renders averaged (supersampling or motion blur)."""
        return len(self._samples) > 1

    def _tiling(self, tile: Any) -> tuple[int, int] | None:
        """The tile size of a poster: the given one, or automatic when the picture is larger than the
        driver's largest texture or POSTER_PIXELS (stateless scenes only; others render whole)."""
        w, h = self._full
        if tile is not None:
            tw, th = check_size(tile) or (w, h)
            return (min(tw, w), min(th, h)) if tw < w or th < h else None
        limit = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE") or 16384)
        if (max(w, h) > limit or w * h > POSTER_PIXELS) and stateful_reason(self.scene) is None:
            return (min(w, POSTER_TILE), min(h, POSTER_TILE))
        return None

    def _check_stateless(self) -> None:
        what = [
            name
            for name, on in (
                (f"ssaa={self.ssaa}", self.ssaa > 1),
                ("motion blur (shutter)", self.motion_samples > 1 or self.shutter > 0),
                (f"a tiled render of {self._full[0]}x{self._full[1]}", self.tile is not None),
            )
            if on
        ]
        if not what:
            return
        reason = stateful_reason(self.scene)
        if reason is not None:
            raise UsageError(
                f"{' and '.join(what)}: scene '{self.scene.name}' keeps state from frame to frame ({reason}), "
                "and these render each frame several times; they need a stateless scene"
            )
        if self.tile is not None:
            for p in self.scene.passes:
                for w in p.writes:
                    t = self.scene.targets.get(w)
                    if p.when != "once" and t is not None and t.kind == "2d" and t.size is None and t.file is None:
                        raise UsageError(
                            f"{what[-1]}: target '{w}' takes its size from the screen, so the picture cannot "
                            "be cut into tiles (a pass reading it would see one tile's part); render it whole"
                        )

    def _draws(self, inputs: FrameInputs, origin: tuple[float, float]) -> Iterator[FrameInputs]:
        """The renders of one frame: each sample's time (motion blur) and sub-pixel offset."""
        for dt, (jx, jy) in self._samples:
            date = inputs.date[:3] + (inputs.date[3] + dt,)
            yield replace(
                inputs,
                time=inputs.time + dt,
                date=date,
                full_size=self._full,
                pixel_offset=(origin[0] + jx, origin[1] + jy),
            )

    def _resolve(self, inputs: FrameInputs, origin: tuple[float, float] = (0.0, 0.0)) -> None:
        """Render every sample of a frame and average the `averaged` 2D targets in linear light."""
        names = [n for n in sorted(self.averaged) if self._is_2d(n)]
        for k, draw in enumerate(self._draws(inputs, origin)):
            self._apply_keys(draw.time)
            self.executor.frame(draw)
            for name in names:  # summed on the GPU in a float target: one readback per frame
                self.executor.accumulate(name, first=k == 0)
        self._resolved = {name: self.executor.read_accumulated(name) for name in names}

    def _is_2d(self, name: str) -> bool:
        spec = self.plan.targets.get(name)
        return spec is not None and spec.target.kind == "2d"

    def _is_8bit(self, name: str) -> bool:
        from ..base.color import is_8bit

        return is_8bit(self.plan.targets[name].target.format)

    def _finish(self, name: str, linear: np.ndarray, kind: Any) -> np.ndarray:
        """An averaged target in the form `read()` gives: 8-bit targets encoded to sRGB again."""
        from ..base.color import encode_linear

        if self._is_8bit(name):
            encoded: np.ndarray = encode_linear(linear)
            if kind == np.dtype("float32"):
                return encoded
            return _to_uint8(encoded)
        if kind == np.dtype("uint8"):
            return _to_uint8(linear)
        return np.array(linear, "f4")

    def _tile_image(self, origin: tuple[float, float], kind: Any, linear: bool) -> np.ndarray:
        """The screen of one tile of the current frame (origin: its lower-left pixel in the picture)."""
        inputs = self._last_inputs
        assert inputs is not None
        self._resolve(inputs, origin)
        image = self._resolved["screen"]
        return image if linear else self._finish("screen", image, kind)

    def bands(self, dtype: Any = None, linear: bool = False) -> Iterator[tuple[int, np.ndarray]]:
        """The screen of the current frame as horizontal bands, top first: (first row, rows).

        A poster never needs the whole picture in memory: each band is one row of tiles (or the
        whole screen when the lab is not tiled). `linear`: float32 linear light (for EXR).
        """
        kind = None if dtype is None else np.dtype(dtype)
        if self.tile is None:
            yield 0, self.read_linear("screen") if linear else self.read("screen", dtype)
            return
        if self._last_inputs is None:
            self.step()
        w, h = self._full
        tw, th = self.tile
        for top in range(0, h, th):
            rows = min(th, h - top)
            band: np.ndarray | None = None
            for left in range(0, w, tw):
                cols = min(tw, w - left)
                image = self._tile_image((float(left), float(h - top - th)), kind, linear)
                if band is None:
                    band = np.empty((rows, w, 4), image.dtype)
                band[:, left : left + cols] = image[:rows, :cols]
            assert band is not None
            yield top, band

    def _only_screen(self, target: str) -> None:
        if target != "screen":
            raise UsageError(
                f"target '{target}': a tiled render ({self._full[0]}x{self._full[1]} in "
                f"{self.tile[0]}x{self.tile[1]} tiles) reads only the screen"  # type: ignore[index]
            )

    def _ensure(self, target: str) -> None:
        """A multi-sample frame's average of `target` (rendering the frame's samples again if needed)."""
        if self._last_inputs is None:
            self.step()
        if target not in self._resolved:
            self.averaged.add(target)
            assert self._last_inputs is not None
            self._resolve(self._last_inputs)

    def _picture(self, bands: Iterator[tuple[int, np.ndarray]]) -> np.ndarray:
        """A tiled frame made whole from its bands (one array, filled band by band)."""
        w, h = self._full
        picture: np.ndarray | None = None
        for top, band in bands:
            if picture is None:
                picture = np.empty((h, w, 4), band.dtype)
            picture[top : top + band.shape[0]] = band
        assert picture is not None
        return picture


def _to_uint8(values: np.ndarray) -> np.ndarray:
    """Values in [0, 1] as bytes (clipped, rounded to the nearest)."""
    out: np.ndarray = np.clip(np.rint(values * 255.0), 0, 255).astype("u1")
    return out


POSTER_PIXELS = 4096 * 4096
"""Above this many pixels (or the driver's GL_MAX_TEXTURE_SIZE) a stateless scene renders in tiles."""
POSTER_TILE = 1024


def sample_offsets(n: int) -> list[tuple[float, float]]:
    """The n x n sub-pixel sample positions, relative to the pixel centre, in [-0.5, 0.5).

    A rotated grid: sample (i, j) sits at ((n i + j + 0.5) / n^2, (n j + n - 1 - i + 0.5) / n^2) in
    the pixel, so every one of the n x n cells holds one sample and every one of the n^2 columns and
    rows too (n-rooks); n = 2 is the classic RGSS pattern.
    """
    return [
        ((n * i + j + 0.5) / (n * n) - 0.5, (n * j + (n - 1 - i) + 0.5) / (n * n) - 0.5)
        for j in range(n)
        for i in range(n)
    ]


def shutter_times(shutter_seconds: float, samples: int) -> list[float]:
    """Time offsets of the motion samples: the midpoints of `samples` equal parts of the open shutter."""
    return [shutter_seconds * (k + 0.5) / samples for k in range(samples)] if shutter_seconds > 0 else [0.0]


def _sample_pattern(ssaa: int, shutter_seconds: float, motion: int) -> list[tuple[float, tuple[float, float]]]:
    offsets = sample_offsets(ssaa) if ssaa > 1 else [(0.0, 0.0)]
    return [(dt, offset) for dt in shutter_times(shutter_seconds, motion) for offset in offsets]
