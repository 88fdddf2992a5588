"""A small EXR reader written from the OpenEXR file-layout document, independent of the OpenEXR
library that shaderlab writes with: scan-line files, HALF/FLOAT channels, NO, ZIPS or ZIP
compression. Enough to check what shaderlab writes; not a general reader."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

_LINES_PER_BLOCK = {0: 1, 2: 1, 3: 16}  # NO_COMPRESSION, ZIPS_COMPRESSION, ZIP_COMPRESSION


def read_exr(path: Path) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """(channels by name, each (h, w) float32; header attributes that were parsed)."""
    data = Path(path).read_bytes()
    magic, version = struct.unpack_from("<ii", data, 0)
    assert magic == 20000630, "not an OpenEXR file"
    assert version & 0x200 == 0, "tiled files are not supported here"
    pos = 8
    header: dict[str, object] = {}
    channels: list[tuple[str, int]] = []
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        tend = data.index(b"\0", end + 1)
        kind = data[end + 1 : tend].decode()
        (size,) = struct.unpack_from("<i", data, tend + 1)
        value = data[tend + 5 : tend + 5 + size]
        pos = tend + 5 + size
        if kind == "chlist":
            p = 0
            while value[p] != 0:
                e = value.index(b"\0", p)
                (pixel_type,) = struct.unpack_from("<i", value, e + 1)
                channels.append((value[p:e].decode(), pixel_type))
                p = e + 1 + 16
        elif kind == "box2i":
            header[name] = struct.unpack("<iiii", value)
        elif kind == "compression":
            header[name] = value[0]
        elif kind == "chromaticities":
            header[name] = struct.unpack("<8f", value)
    pos += 1
    x0, y0, x1, y1 = header["dataWindow"]  # type: ignore[misc]
    w, h = x1 - x0 + 1, y1 - y0 + 1
    compression = header["compression"]
    lines = _LINES_PER_BLOCK[compression]  # type: ignore[index]
    blocks = -(-h // lines)
    offsets = struct.unpack_from(f"<{blocks}Q", data, pos)
    bytes_per = {1: 2, 2: 4}
    dtypes = {1: "<f2", 2: "<f4"}
    out = {name: np.zeros((h, w), "f4") for name, _ in channels}
    for offset in offsets:
        y, size = struct.unpack_from("<ii", data, offset)
        raw = data[offset + 8 : offset + 8 + size]
        n = min(lines, y1 + 1 - y)
        expected = n * w * sum(bytes_per[t] for _, t in channels)
        if compression != 0 and size < expected:
            packed = np.frombuffer(zlib.decompress(raw), np.uint8).astype(np.int32)
            # undo the predictor (each byte is stored as the difference to the previous + 128) ...
            restored = (np.cumsum(np.concatenate([packed[:1], packed[1:] - 128])) % 256).astype(np.uint8)
            # ... and the interleaving (even bytes first, then odd bytes)
            half = (len(restored) + 1) // 2
            raw_bytes = np.empty(len(restored), np.uint8)
            raw_bytes[0::2] = restored[:half]
            raw_bytes[1::2] = restored[half:]
            raw = raw_bytes.tobytes()
        p = 0
        for row in range(n):
            for name, pixel_type in channels:  # channels are stored in name order within each line
                count = w * bytes_per[pixel_type]
                out[name][y - y0 + row] = np.frombuffer(raw[p : p + count], dtypes[pixel_type]).astype("f4")
                p += count
    return out, header
