"""PNG encoding from raw pixel bytes, without numpy or Pillow: what a plain one-PNG render needs.

The rows come as GL reads them (bottom row first, `bottom_up=True`) or top first. Each row is
filtered, then the whole image is deflated once. The filters work on the image as one big
integer, eight bits a lane (SWAR: "SIMD within a register", Hacker's Delight 2-18), so a filter is
a handful of C-speed big-integer operations rather than a Python loop over bytes:

- `sub`: each byte minus the byte one pixel to its left (the first pixel of a row unchanged);
- `up`: each byte minus the byte above it (the first row unchanged);
- `none`: the bytes as they are.

Deflate comes from the standard library's zlib, or from a faster compatible implementation when
one is installed and asked for (`zlib-ng`, `isal`): all three write standard zlib streams, so the
PNG is the same format whichever wrote it.
"""

from __future__ import annotations

import struct
import sys
import zlib
from functools import lru_cache
from typing import Callable

__all__ = ["encode_png", "FILTERS", "ENCODERS", "available_encoders", "DEFAULT_LEVEL", "DEFAULT_FILTER"]

FILTERS = ("none", "sub", "up")
ENCODERS = ("zlib", "zlib-ng", "isal")
DEFAULT_LEVEL = 6
DEFAULT_FILTER = "up"
_FILTER_BYTE = {"none": 0, "sub": 1, "up": 2}


def _compressor(encoder: str) -> Callable[[bytearray, int], bytes]:
    if encoder == "zlib":
        return zlib.compress
    if encoder == "zlib-ng":
        from zlib_ng import zlib_ng

        return zlib_ng.compress  # type: ignore[no-any-return]
    if encoder == "isal":
        from isal import isal_zlib

        # ISA-L has levels 0-3; map 0-9 onto them so one --png-level means the same effort everywhere
        return lambda data, level: isal_zlib.compress(data, min(3, (level + 2) // 3))  # type: ignore[no-any-return]
    raise ValueError(f"unknown PNG encoder '{encoder}'; expected one of: {', '.join(ENCODERS)}")


def available_encoders() -> list[str]:
    """The encoders `encode_png` can use here: zlib always, zlib-ng and isal where installed."""
    found = ["zlib"]
    for name, module in (("zlib-ng", "zlib_ng"), ("isal", "isal")):
        try:
            __import__(module)
            found.append(name)
        except ImportError:
            pass
    return found


@lru_cache(maxsize=8)
def _masks(nbytes: int) -> tuple[int, int]:
    """(the high bit of every byte, the other seven bits of every byte) over nbytes bytes."""
    high = int.from_bytes(b"\x80" * nbytes, "big")
    return high, ((1 << (8 * nbytes)) - 1) ^ high


@lru_cache(maxsize=8)
def _row_starts(stride: int, bpp: int, height: int) -> int:
    """All ones except the first pixel of every row: what `sub` keeps of the pixel to the left."""
    return int.from_bytes((b"\x00" * bpp + b"\xff" * (stride - bpp)) * height, "big")


def _lanes_minus(x: int, y: int, nbytes: int) -> int:
    """Byte-wise (x - y) mod 256 of two nbytes-long big integers, with no borrow between bytes."""
    high, low = _masks(nbytes)
    return ((x | high) - (y & low)) ^ ((x ^ y ^ high) & high)


def _filtered_swar(image: bytes, filter: str, stride: int, bpp: int, height: int) -> bytes:
    total = stride * height
    value = int.from_bytes(image, "big")
    if filter == "sub":
        left = (value >> (8 * bpp)) & _row_starts(stride, bpp, height)
        value = _lanes_minus(value, left, total)
    else:
        value = _lanes_minus(value, value >> (8 * stride), total)
    return value.to_bytes(total, "big")


def _filtered_numpy(image: bytes, filter: str, stride: int, bpp: int, height: int) -> bytes:
    import numpy as np

    rows = np.frombuffer(image, np.uint8).reshape(height, stride)
    out = rows.copy()
    if filter == "sub":
        np.subtract(rows[:, bpp:], rows[:, :-bpp], out=out[:, bpp:])
    else:
        np.subtract(rows[1:], rows[:-1], out=out[1:])
    return out.tobytes()


# rows are filtered a band of about this many bytes at a time: the same bytes as the whole image at
# once, while the big integers (or arrays) in flight stay small beside the image
_BAND_BYTES = 1 << 18


def _filtered_rows(
    view: memoryview, filter: str, stride: int, bpp: int, height: int, bottom_up: bool, sixteen: bool
) -> bytearray:
    """The image's rows top first, each behind its filter-type byte and filtered, as deflate takes them."""
    tag = _FILTER_BYTE[filter]
    out = bytearray(height * (stride + 1))
    # numpy when a caller has loaded it already (sequences, the API); never imported for this
    filtered = _filtered_numpy if "numpy" in sys.modules else _filtered_swar
    band_rows = max(1, _BAND_BYTES // max(stride, 1))
    above = b""  # the row above the band, for `up`
    for top in range(0, height, band_rows):
        count = min(band_rows, height - top)
        if bottom_up:
            band = b"".join(view[(height - 1 - i) * stride : (height - i) * stride] for i in range(top, top + count))
        else:
            band = bytes(view[top * stride : (top + count) * stride])
        if sixteen and sys.byteorder == "little":  # PNG samples are big-endian
            import array

            swapped = array.array("H", band)
            swapped.byteswap()
            band = swapped.tobytes()
        rows = band
        if filter != "none" and stride:
            if filter == "up" and above:
                rows = filtered(above + band, filter, stride, bpp, count + 1)[stride:]
            else:
                rows = filtered(band, filter, stride, bpp, count)
            above = band[-stride:]
        for i in range(count):
            at = (top + i) * (stride + 1)
            out[at] = tag
            out[at + 1 : at + 1 + stride] = rows[i * stride : (i + 1) * stride]
    return out


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def encode_png(
    data: bytes | bytearray | memoryview,
    width: int,
    height: int,
    channels: int = 4,
    bit_depth: int = 8,
    *,
    bottom_up: bool = False,
    level: int = DEFAULT_LEVEL,
    filter: str = DEFAULT_FILTER,
    encoder: str = "zlib",
    srgb: bool = True,
) -> bytes:
    """PNG bytes of `height` rows of `width` pixels of `channels` (1-4: grey, grey+alpha, RGB, RGBA)
    samples of `bit_depth` bits (8, or 16 in native byte order as GL reads them).

    `level`: deflate effort 0-9; `filter`: one of FILTERS; `encoder`: one of ENCODERS (installed);
    `srgb`: add the sRGB and gAMA chunks (display values) or not (data).
    """
    if filter not in FILTERS:
        raise ValueError(f"unknown PNG filter '{filter}'; expected one of: {', '.join(FILTERS)}")
    if not 0 <= level <= 9:
        raise ValueError(f"PNG compression level {level}: expected 0 (none) to 9 (smallest)")
    sample = bit_depth // 8
    stride = width * channels * sample
    view = memoryview(data).cast("B")
    if len(view) != stride * height:
        raise ValueError(f"{len(view)} bytes do not make {width}x{height} pixels of {channels}x{bit_depth} bits")
    rows = _filtered_rows(view, filter, stride, channels * sample, height, bottom_up, sample == 2)
    color_type = {1: 0, 2: 4, 3: 2, 4: 6}[channels]
    head = b"\x89PNG\r\n\x1a\n" + _chunk(
        b"IHDR", struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    )
    if srgb:  # sRGB, rendering intent perceptual; gAMA as the PNG spec recommends beside it
        head += _chunk(b"sRGB", b"\x00") + _chunk(b"gAMA", struct.pack(">I", 45455))
    return head + _chunk(b"IDAT", _compressor(encoder)(rows, level)) + _chunk(b"IEND", b"")
