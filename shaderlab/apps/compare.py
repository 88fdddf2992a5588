"""Compare two scenes or shaders rendered with the same options: PSNR or SSIM, and a difference image.

`compare(a, b, ...)` renders A, then B at A's size, fps and frame count (options the caller gives
apply to both), and measures B against A. A teacher checks a student's shader against a reference
one; `shaderlab compare` is the same function with an exit code against a threshold.

PSNR is over the RGB channels (alpha is left out): `10 log10(L^2 / MSE)`, L the data range (255
for 8-bit images), infinite for identical images. SSIM is Wang, Bovik, Sheikh and Simoncelli
(2004): an 11x11 Gaussian window with sigma 1.5, K1 = 0.01, K2 = 0.03, the mean of the SSIM map
over the pixels where the window fits, averaged over R, G and B; the same as scikit-image's
`structural_similarity(..., gaussian_weights=True, sigma=1.5, use_sample_covariance=False)`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import UsageError

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Comparison", "compare", "psnr", "ssim", "read_image", "is_image_file", "METRICS", "DEFAULT_MIN"]

METRICS = ("psnr", "ssim")
DEFAULT_MIN = {"psnr": 35.0, "ssim": 0.95}
DIFF_GAIN = 4.0


def _rgb(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim == 2:
        image = image[..., None]
    if image.ndim != 3:
        raise UsageError(f"compare: expected an image of shape (h, w) or (h, w, channels), found {image.shape}")
    return image[..., :3].astype(np.float64)


def _check_pair(x: np.ndarray, y: np.ndarray) -> None:
    if x.shape != y.shape:
        raise UsageError(f"compare: the images differ in shape, {x.shape} and {y.shape}")


def psnr(x: np.ndarray, y: np.ndarray, data_range: float = 255.0) -> float:
    """Peak signal-to-noise ratio in dB of y against x over RGB; inf when they are equal."""
    a, b = _rgb(x), _rgb(y)
    _check_pair(a, b)
    mse = float(np.mean((a - b) ** 2))
    return math.inf if mse == 0.0 else 10.0 * math.log10(data_range**2 / mse)


def _gaussian(size: int = 11, sigma: float = 1.5) -> np.ndarray:
    x = np.arange(size, dtype=np.float64) - (size - 1) / 2.0
    g: np.ndarray = np.exp(-(x**2) / (2.0 * sigma**2))
    normalised: np.ndarray = g / g.sum()
    return normalised


def _filter_valid(image: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The separable filter g x g over a 2D image, only where the window fits ('valid')."""
    from numpy.lib.stride_tricks import sliding_window_view

    rows = sliding_window_view(image, g.size, axis=0) @ g
    filtered: np.ndarray = sliding_window_view(rows, g.size, axis=1) @ g
    return filtered


def ssim_map(x: np.ndarray, y: np.ndarray, data_range: float = 255.0) -> np.ndarray:
    """The SSIM map of one channel (2D arrays), (h - 10, w - 10)."""
    g = _gaussian()
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    mx, my = _filter_valid(x, g), _filter_valid(y, g)
    sxx = _filter_valid(x * x, g) - mx * mx
    syy = _filter_valid(y * y, g) - my * my
    sxy = _filter_valid(x * y, g) - mx * my
    ssim_values: np.ndarray = ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sxx + syy + c2))
    return ssim_values


def ssim(x: np.ndarray, y: np.ndarray, data_range: float = 255.0) -> float:
    """Mean structural similarity (Wang et al. 2004) of y against x, averaged over R, G, B."""
    a, b = _rgb(x), _rgb(y)
    _check_pair(a, b)
    if a.shape[0] < 11 or a.shape[1] < 11:
        raise UsageError(f"compare: SSIM needs images of at least 11x11 pixels, found {a.shape[1]}x{a.shape[0]}")
    return float(np.mean([ssim_map(a[..., c], b[..., c], data_range).mean() for c in range(a.shape[2])]))


IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".npy")


def is_image_file(value: Any) -> bool:
    """True for a path (str or Path) to an image or .npy file: compared as it is, not rendered."""
    return isinstance(value, (str, Path)) and Path(value).suffix.lower() in IMAGE_SUFFIXES


def read_image(path: str | Path) -> np.ndarray:
    """An image file as (h, w, 4) uint8 RGBA, or a .npy array as float32 (row 0 at the top)."""
    from ..base.errors import SceneError

    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: file not found")
    try:
        if path.suffix.lower() == ".npy":
            array: np.ndarray = np.load(path).astype(np.float32)
            return array
        from PIL import Image

        with Image.open(path) as image:
            return np.asarray(image.convert("RGBA"))
    except (OSError, ValueError) as err:
        raise SceneError(f"{path}: cannot read the image: {err}") from None


def _data_range(image: np.ndarray) -> float:
    return 255.0 if np.asarray(image).dtype == np.uint8 else 1.0


def difference_image(x: np.ndarray, y: np.ndarray, data_range: float, gain: float = DIFF_GAIN) -> np.ndarray:
    """|x - y| per RGB channel, times `gain`, as an opaque 8-bit RGBA image."""
    a, b = np.asarray(x), np.asarray(y)
    a, b = (a[..., None] if a.ndim == 2 else a), (b[..., None] if b.ndim == 2 else b)
    _check_pair(a, b)
    diff = np.abs(a[..., :3].astype(np.float32) - b[..., :3].astype(np.float32))
    levels = np.minimum(diff * np.float32(gain * 255.0 / data_range) + np.float32(0.5), np.float32(255.0))
    image = np.empty(a.shape[:2] + (4,), np.uint8)
    image[..., :3] = levels.astype(np.uint8)  # one channel (a grey image) fills all three
    image[..., 3] = 255
    return image


@dataclass
class Comparison:
    """B measured against A: `value` of `metric` (PSNR in dB, or SSIM), the two images and `diff`
    (|A - B| times 4, 8-bit RGBA). Shows A | B | diff in Jupyter."""

    metric: str
    value: float
    a: np.ndarray
    b: np.ndarray
    diff: np.ndarray
    data_range: float = 255.0
    names: tuple[str, str] = ("A", "B")

    @property
    def psnr(self) -> float:
        return psnr(self.a, self.b, self.data_range)

    @property
    def ssim(self) -> float:
        return ssim(self.a, self.b, self.data_range)

    def passes(self, minimum: float | None = None) -> bool:
        """True when `value` is at least `minimum` (default: 35 dB for PSNR, 0.95 for SSIM)."""
        return self.value >= (DEFAULT_MIN[self.metric] if minimum is None else float(minimum))

    def __float__(self) -> float:
        return float(self.value)

    def __str__(self) -> str:
        if self.metric == "psnr":
            return f"psnr {self.value:.2f} dB" if math.isfinite(self.value) else "psnr inf dB (identical)"
        return f"ssim {self.value:.4f}"

    def save_diff(self, path: str | Path) -> Path:
        """Write the difference image as a PNG (atomically)."""
        from ..outputs.files import write_png

        write_png(Path(path), self.diff)
        return Path(path)

    def _repr_png_(self) -> bytes:
        import io

        from PIL import Image

        def rgba8(image: np.ndarray) -> np.ndarray:
            rgb = _rgb(image) * (255.0 / self.data_range)
            if rgb.shape[2] == 1:
                rgb = np.repeat(rgb, 3, axis=2)
            out: np.ndarray = np.clip(np.rint(rgb), 0, 255).astype(np.uint8)
            return out

        h = self.diff.shape[0]
        gap = np.full((h, 4, 3), 255, np.uint8)
        strip = np.concatenate([rgba8(self.a), gap, rgba8(self.b), gap, self.diff[..., :3]], axis=1)
        buffer = io.BytesIO()
        Image.fromarray(strip, "RGB").save(buffer, format="PNG")
        return buffer.getvalue()

    def __repr__(self) -> str:
        return f"<shaderlab.Comparison {self.names[1]} against {self.names[0]}: {self}>"


def compare(
    a: Any,
    b: Any,
    *,
    metric: str = "psnr",
    size: tuple[int, int] | None = None,
    time: float = 0.0,
    frames: int | None = None,
    fps: float | None = None,
    target: str = "screen",
    dtype: Any = None,
    data_range: float | None = None,
    ctx: Any = None,
    **options: Any,
) -> Comparison:
    """Render scenes (or shaders) `a` and `b` with the same options and measure B against A.

    `a`, `b`: a scene name, a path, a `Scene`, or an image already rendered (a numpy array, or a
    .png/.jpg/.npy file, such as a reference a teacher rendered once).
    The options are `shaderlab.render`'s (`params`, `preset`, `defines`, `textures`, `camera`,
    `mouse`, ...) and apply to both; size, fps and frame count not given are A's. A parameter or
    preset only one of them declares applies to that one (one neither declares is a SceneError).
    """
    from ..base.errors import SceneError, closest
    from ..lab.lab import Lab, headless
    from ..scene.loaders import load_scene
    from ..scene.model import Scene

    if metric not in METRICS:
        raise UsageError(f"compare: unknown metric '{metric}'; expected one of: {', '.join(METRICS)}")
    include_dirs = tuple(options.get("include_dirs", ()))
    scenes = [
        s
        if isinstance(s, (np.ndarray, Scene))
        else read_image(s)
        if is_image_file(s)
        else load_scene(str(s), include_dirs)
        for s in (a, b)
    ]
    declared = [s for s in scenes if isinstance(s, Scene)]
    params = dict(options.pop("params", None) or {})
    for name in params:  # a parameter only one of them declares (a student's extra knob) goes to that one
        if not any(name in s.params for s in declared):
            known = sorted({n for s in declared for n in s.params})
            raise SceneError(
                f"neither scene declares a parameter '{name}'{closest(name, known)}; "
                f"they declare: {', '.join(known) or '(none)'}"
            )
    preset = options.pop("preset", None)
    if preset is not None and not any(preset in s.presets for s in declared):
        raise SceneError(f"neither scene has a preset '{preset}'")
    images: list[np.ndarray] = []
    names: list[str] = []
    given_images = [s for s in scenes if isinstance(s, np.ndarray)]
    if size is None and given_images:  # a scene measured against an image renders at the image's size
        size = (given_images[0].shape[1], given_images[0].shape[0])
    for given, scene in zip((a, b), scenes, strict=True):
        if isinstance(scene, np.ndarray):
            images.append(scene)
            names.append(Path(given).name if is_image_file(given) else "array")
            continue
        own = {k: v for k, v in params.items() if k in scene.params}
        own_preset = preset if preset in scene.presets else None
        context = ctx if ctx is not None else headless()
        with Lab(scene, size=size, time=time, fps=fps, params=own, preset=own_preset, ctx=context, **options) as lab:
            lab.read_check(target)
            size, fps = lab.size, lab.fps
            frames = frames if frames is not None else lab.scene.frames
            lab.step(frames)
            images.append(lab.read(target, dtype))
            names.append(lab.scene.name)
    x, y = images
    if (x.dtype == np.uint8) != (y.dtype == np.uint8):  # an 8-bit image against a float one: both in [0, 1]
        x, y = (v.astype(np.float32) / 255.0 if v.dtype == np.uint8 else v for v in (x, y))
    if x.shape != y.shape:
        raise UsageError(f"compare: {names[0]} is {x.shape} and {names[1]} is {y.shape}; they must match")
    rng = float(data_range) if data_range is not None else _data_range(x)
    value = psnr(x, y, rng) if metric == "psnr" else ssim(x, y, rng)
    return Comparison(metric, value, x, y, difference_image(x, y, rng), rng, (names[0], names[1]))
