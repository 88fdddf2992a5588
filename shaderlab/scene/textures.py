"""Texture files (PNG/JPEG through Pillow, arrays from .npy) as checked numpy arrays.

No GL here: the renderer uploads what these functions return. Arrays come back
in GL's texel order (first row is the bottom of the image, x fastest).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..base.errors import SceneError
from ..base.paths import display_path
from .model import FORMATS, Target

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["load_texture"]


def load_texture(path: Path, target: Target) -> np.ndarray:
    """Read `path` for `target` in the target's own texel type: uint8 (h, w, c) for rgba8/r8,
    float16 for the 16f formats, float32 for the 32f ones (an 8-bit PNG becomes values in [0, 1]).

    2D arrays and images are flipped so that their first row is the top of the
    picture (as in an output .npy); 3D arrays are (nz, ny, nx[, c]) with y up.
    """
    shown = display_path(path)
    where = f"{shown} (target '{target.name}')"
    if path.suffix.lower() == ".npy":
        try:
            data = np.load(path, allow_pickle=False)
        except Exception as err:  # a damaged header can raise almost anything (EOFError, SyntaxError, ...)
            raise SceneError(f"{where}: cannot read .npy file ({type(err).__name__}: {err})") from None
        if not np.issubdtype(data.dtype, np.floating):
            raise SceneError(f"{where}: expected a float32 array, found dtype {data.dtype}")
        data = data.astype("f4", copy=False)
        dims = 3 if target.kind == "3d" else 2
        if data.ndim == dims:
            data = data[..., None]
        if data.ndim != dims + 1 or not 1 <= data.shape[-1] <= 4 or 0 in data.shape:
            want = "(nz, ny, nx) or (nz, ny, nx, c)" if dims == 3 else "(h, w) or (h, w, c)"
            raise SceneError(f"{where}: expected an array of shape {want} with c <= 4, found shape {data.shape}")
        if not np.all(np.isfinite(data)):
            raise SceneError(f"{where}: array contains NaN or infinite values")
        if dims == 2 and target.vflip:
            data = data[::-1]
    else:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as img:
                img.load()
                mode = {1: "L", 2: "LA", 3: "RGB", 4: "RGBA"}[target.components]
                data = np.asarray(img.convert(mode))
        except (OSError, UnidentifiedImageError, SyntaxError, ValueError, EOFError, MemoryError) as err:
            raise SceneError(f"{where}: cannot read image: {err}") from None
        if target.kind == "3d":
            raise SceneError(f"{where}: a 3d target cannot load a 2D image; give a .npy of shape (nz, ny, nx)")
        if data.ndim == 2:
            data = data[..., None]
        if target.vflip:
            data = data[::-1]
        if target.format not in ("rgba8", "r8"):
            data = data.astype("f4") / 255.0
    size = tuple(reversed(data.shape[:-1]))
    if target.size is not None and tuple(target.size) != size:
        raise SceneError(f"{where}: file has size {list(size)} but the target declares size {list(target.size)}")
    c = target.components
    if data.shape[-1] < c:
        pad = np.zeros(data.shape[:-1] + (c - data.shape[-1],), data.dtype)
        if c == 4:
            pad[..., -1] = 255 if data.dtype == np.uint8 else 1.0
        data = np.concatenate([data, pad], axis=-1)
    elif data.shape[-1] > c:
        data = data[..., :c]
    if target.format in ("rgba8", "r8") and data.dtype != np.uint8:
        data = np.clip(np.rint(data * 255.0), 0, 255).astype("u1")
    elif FORMATS[target.format][1] == "f2":  # the texture takes half floats: bytes of float32 would not fit
        data = data.astype("f2")
    return np.ascontiguousarray(data)
