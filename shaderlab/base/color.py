"""Colour spaces of targets and outputs. No GL.

An 8-bit target (the screen, `rgba8`, `r8`) holds what its shader wrote as display values,
sRGB-encoded (Shadertoy's and glslViewer's convention: the value written is the value shown).
A float target (`rgba16f`, `rgba32f`, ...) holds linear light (or data). Supersampling and motion
blur average in linear light: 8-bit samples are decoded with the sRGB curve (IEC 61966-2-1),
averaged, and encoded again. EXR files are linear; PNGs of 8-bit targets are sRGB. Alpha is
never encoded.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["srgb_to_linear", "linear_to_srgb", "srgb_to_linear_8bit", "TONEMAPS", "tonemap", "is_8bit"]


def srgb_to_linear(value: np.ndarray) -> np.ndarray:
    """The sRGB decoding curve: encoded values in [0, 1] to linear light (float32)."""
    v = np.asarray(value, "f4")
    decoded: np.ndarray = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4).astype("f4")
    return decoded


def linear_to_srgb(value: np.ndarray) -> np.ndarray:
    """The sRGB encoding curve: linear light (clipped to [0, 1]) to encoded values (float32)."""
    v = np.clip(np.asarray(value, "f4"), 0.0, 1.0)
    encoded: np.ndarray = np.where(v <= 0.0031308, v * 12.92, 1.055 * v ** (1.0 / 2.4) - 0.055).astype("f4")
    return encoded


@lru_cache(maxsize=1)
def srgb_to_linear_8bit() -> np.ndarray:
    """Linear light of each 8-bit sRGB code value: decoding a sample is one table look-up."""
    return srgb_to_linear(np.arange(256, dtype="f4") / 255.0)


def decode_8bit(image: np.ndarray) -> np.ndarray:
    """An (h, w, 4) uint8 image of an 8-bit target as linear float32 (alpha as a fraction)."""
    out = np.empty(image.shape, "f4")
    out[..., :3] = srgb_to_linear_8bit()[image[..., :3]]
    out[..., 3] = image[..., 3] * np.float32(1.0 / 255.0)
    return out


def encode_linear(image: np.ndarray) -> np.ndarray:
    """Linear float32 (h, w, 4) to sRGB-encoded float32 values in [0, 1] (alpha as it is)."""
    out = np.empty(image.shape, "f4")
    out[..., :3] = linear_to_srgb(image[..., :3])
    out[..., 3] = np.clip(image[..., 3], 0.0, 1.0)
    return out


def _reinhard(x: np.ndarray) -> np.ndarray:
    mapped: np.ndarray = x / (1.0 + x)
    return mapped


def _aces(x: np.ndarray) -> np.ndarray:
    # Narkowicz's fit of the ACES filmic curve (2015)
    mapped: np.ndarray = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    return mapped


TONEMAPS = {"clip": lambda x: np.clip(x, 0.0, 1.0), "reinhard": _reinhard, "aces": _aces}
"""Tone curves for writing linear light to an 8/16-bit file: clip, Reinhard x/(1+x), ACES (Narkowicz)."""


def tonemap(image: np.ndarray, curve: str, exposure: float = 1.0) -> np.ndarray:
    """Linear float (h, w, 4) through a tone curve and the sRGB encoding: display values in [0, 1]."""
    rgb = np.maximum(np.asarray(image[..., :3], "f4") * np.float32(exposure), 0.0)
    out = np.empty(image.shape[:2] + (4,), "f4")
    out[..., :3] = linear_to_srgb(TONEMAPS[curve](rgb))
    out[..., 3] = np.clip(image[..., 3], 0.0, 1.0) if image.shape[-1] == 4 else 1.0
    return out


def is_8bit(fmt: str) -> bool:
    return fmt in ("rgba8", "r8")
