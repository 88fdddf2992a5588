"""Output encoders against an independent decoder (Pillow), and atomic writes."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from shaderlab.base.files import atomic_write
from shaderlab.outputs.files import encode_png_fast


@pytest.mark.parametrize("shape", [(1, 1, 4), (7, 13, 4), (64, 48, 4)])
def test_fast_png_decodes_to_the_same_pixels(shape):
    rng = np.random.default_rng(shape[0])
    image = rng.integers(0, 256, shape, dtype=np.uint8)
    decoded = np.asarray(Image.open(io.BytesIO(encode_png_fast(image))))
    assert decoded.shape == shape and np.array_equal(decoded, image)


def test_atomic_write_failure_leaves_old_file(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"good")

    def fail(tmp):
        tmp.write_bytes(b"partial")
        raise RuntimeError("crash mid-write")

    with pytest.raises(RuntimeError):
        atomic_write(target, fail)
    assert target.read_bytes() == b"good"
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"]
