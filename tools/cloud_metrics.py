"""Image metrics of the cloud scenes shared by the benchmarks and the reference tools: the tone map
the scenes show, PSNR of tone-mapped radiance, and what a temporal scene shows from its history."""

from __future__ import annotations

import numpy as np


def tone_mapped(radiance: np.ndarray) -> np.ndarray:
    """What volumetric/tonemap.frag.glsl shows (exposure 1): ACES filmic, then sRGB, in [0, 1], float."""
    x = np.maximum(radiance[..., :3].astype("f8"), 0.0)
    a = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    return np.where(a > 0.0031308, 1.055 * a ** (1.0 / 2.4) - 0.055, a * 12.92)


def psnr(radiance: np.ndarray, reference: np.ndarray) -> float:
    """PSNR in dB of the tone-mapped, sRGB-encoded radiance (float, before 8-bit rounding), peak 1."""
    mse = float(np.mean((tone_mapped(radiance) - tone_mapped(reference)) ** 2))
    return 10.0 * np.log10(1.0 / max(mse, 1e-12))


def upsample_bilinear(image: np.ndarray, size) -> np.ndarray:
    """image (h, w, c) resampled to size (width, height) as a GL linear filter with clamp-to-edge
    reads it at each output pixel's centre (what volumetric/tonemap.frag.glsl's TONEMAP_UPSAMPLE
    does to the half-resolution history), in float64."""
    h, w = image.shape[:2]

    def axis(n_out: int, n_in: int):
        u = (np.arange(n_out) + 0.5) * n_in / n_out - 0.5
        i0 = np.floor(u).astype(int)
        f = u - i0
        return np.clip(i0, 0, n_in - 1), np.clip(i0 + 1, 0, n_in - 1), f

    y0, y1, fy = axis(size[1], h)
    x0, x1, fx = axis(size[0], w)
    img = image.astype("f8")
    rows = img[y0] * (1.0 - fy)[:, None, None] + img[y1] * fy[:, None, None]
    return rows[:, x0] * (1.0 - fx)[None, :, None] + rows[:, x1] * fx[None, :, None]


def shown_at(history: np.ndarray, size) -> np.ndarray:
    """The linear radiance a temporal scene shows at `size` (width, height) from its `history`
    target: the history itself, or, where it is smaller than the output, upsampled as its tone map
    reads it."""
    if history.shape[:2] == (size[1], size[0]):
        return history
    return upsample_bilinear(history, size)


def parse_size(text: str, example: str) -> tuple[int, int]:
    """A tool's --size WIDTHxHEIGHT, or exit with one line naming the value."""
    try:
        size = tuple(int(v) for v in text.lower().split("x"))
        if len(size) != 2 or min(size) < 1:
            raise ValueError
    except ValueError:
        raise SystemExit(f"error: --size '{text}': expected WIDTHxHEIGHT, e.g. {example}") from None
    return size[0], size[1]
