"""Reading a lab's targets back: as arrays (uint8 for 8-bit targets, float32 for float ones), in
linear light, as PIL images; a size that cannot fit in memory is refused before the frame renders."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Iterator

from ..base.errors import SceneError, UsageError, closest
from ..base.memory import out_of_memory, require_memory
from .multisample import Multisampling

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Reading"]


class Reading(Multisampling):
    """`read()`, `read_linear()`, `image()`, `frames()` and what they share."""

    def read_linear(self, target: str = "screen") -> np.ndarray:
        """The target as float32 linear light: 8-bit targets decoded from sRGB, float targets as they are."""
        from ..base.color import decode_8bit

        self.read_check(target)
        what = self._require_memory(target, 4)
        try:
            if self.tile is not None:
                self._only_screen(target)
                return self._picture(self.bands(linear=True))
            if self.multisample and self._is_2d(target):
                self._ensure(target)
                return np.array(self._resolved[target])
            image = self.read(target)
            return decode_8bit(image) if image.dtype == np.uint8 else image
        except MemoryError:
            raise out_of_memory(what) from None

    def target_size(self, target: str) -> tuple[int, ...]:
        """The size of a target as made: (w, h), or (w, h, d) for a 3D target."""
        self.read_check(target)
        return self.executor.target_size(target)

    def frames(self, n: int, target: str = "screen", dtype: Any = None) -> Iterator[np.ndarray]:
        """Render `n` frames, yielding `read(target, dtype)` after each."""
        self.read_check(target)
        self.averaged.add(target)  # a multi-sample frame averages it as it renders
        for _ in range(int(n)):
            self.step()
            yield self.read(target, dtype)

    def read_check(self, target: str) -> None:
        """Raise SceneError (with a did-you-mean) when the scene has no target `target`."""
        if target not in self.plan.targets:
            names = list(self.plan.targets)
            raise SceneError(f"no target '{target}'{closest(target, names)}; targets: {', '.join(names)}")

    def read(self, target: str = "screen", dtype: Any = None) -> np.ndarray:
        """The target's pixels, row 0 at the top: (h, w, 4), or (nz, ny, nx, c) for a 3D target.

        dtype None: uint8 for 8-bit targets, float32 for float ones; "float32": values in [0, 1] for
        8-bit targets; "uint8": float targets clipped to [0, 1] and rounded. Renders the first
        frame if none was rendered yet.
        """
        self.read_check(target)
        kind = None if dtype is None else np.dtype(dtype)
        if kind is not None and kind not in (np.dtype("uint8"), np.dtype("float32")):
            raise UsageError(f"read: dtype must be uint8 or float32, found {dtype!r}")
        wide = kind == np.dtype("float32") or (kind is None and not self._is_8bit(target))
        what = self._require_memory(target, 4 if wide else 1)
        if self._last_inputs is None and self.executor.frame_count == 0:
            self.step()
        try:
            return self._read(target, kind)
        except MemoryError:
            raise out_of_memory(what) from None

    def read_shown_bytes(self, target: str = "screen") -> tuple[bytearray, tuple[int, int]] | None:
        """An RGBA8 2D target's bytes as `read()` shows them but in GL's row order (bottom row
        first), with no numpy: ((bytes, (w, h))); None for other targets and for frames that are
        several renders averaged or tiles (read() then). Renders the first frame if none was yet."""
        self.read_check(target)
        spec = self.plan.targets[target]
        if self.tile is not None or self.multisample or spec.target.kind != "2d" or spec.target.format != "rgba8":
            return None
        if self._last_inputs is None and self.executor.frame_count == 0:
            self.step()
        data = bytearray(self.executor.read_raw(target))
        size = self.executor.target_size(target)
        if target == "screen" and not self.scene.alpha:
            data[3::4] = b"\xff" * (len(data) // 4)
        return data, (int(size[0]), int(size[1]))

    def _require_memory(self, target: str, channel_bytes: int) -> str:
        """Refuse (RenderError) a read whose array cannot fit in memory; returns what it reads, in words."""
        size = self._full if self.tile is not None and target == "screen" else self.executor.target_size(target)
        shown = "x".join(str(n) for n in size)
        what = f"target '{target}' at {shown}"
        require_memory(math.prod(size) * 4 * channel_bytes, what)
        return what

    def _read(self, target: str, kind: Any) -> np.ndarray:
        if self.tile is not None:
            self._only_screen(target)
            return self._picture(self.bands(kind))
        if self.multisample and self._is_2d(target):
            self._ensure(target)
            return self._finish(target, self._resolved[target], kind)
        image = self.executor.read(target, as_float=kind == np.dtype("float32"))
        if kind == np.dtype("uint8") and image.dtype != np.uint8:
            image = np.clip(np.rint(image * 255.0), 0, 255).astype("u1")
        return image

    def image(self, target: str = "screen") -> Any:
        """The target as a PIL image (RGBA, 8 bits)."""
        from PIL import Image

        return Image.fromarray(self.read(target, "uint8"), "RGBA")

    def _repr_png_(self) -> bytes:
        import io

        buffer = io.BytesIO()
        self.image().save(buffer, format="PNG")
        return buffer.getvalue()
