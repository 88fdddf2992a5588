"""The numpy-free PNG encoder: every filter, bit depth, channel count, row order and encoder
decodes (with Pillow, an independent decoder) to the pixels it was given."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from shaderlab.outputs.png import FILTERS, available_encoders, encode_png


def _pixels(h: int, w: int, c: int, dtype: str, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    top = 255 if dtype == "u1" else 65535
    smooth = np.linspace(0, top, w * c).astype(dtype).reshape(1, w, c).repeat(h, 0)
    noise = rng.integers(0, top + 1, (h, w, c)).astype(dtype)
    return np.where(rng.random((h, w, c)) < 0.3, noise, smooth).astype(dtype)


def _decode(png: bytes) -> np.ndarray:
    img = Image.open(io.BytesIO(png))
    img.load()
    return np.asarray(img)


@pytest.mark.parametrize("filter", FILTERS)
@pytest.mark.parametrize("channels", [1, 3, 4])
def test_eight_bit_images_round_trip(filter, channels):
    image = _pixels(13, 17, channels, "u1")
    png = encode_png(image.tobytes(), 17, 13, channels, filter=filter)
    decoded = _decode(png)
    assert np.array_equal(decoded.reshape(image.shape), image)


@pytest.mark.parametrize("filter", FILTERS)
def test_bottom_up_rows_are_flipped(filter):
    image = _pixels(9, 5, 4, "u1", seed=1)
    png = encode_png(image[::-1].tobytes(), 5, 9, 4, bottom_up=True, filter=filter)
    assert np.array_equal(_decode(png), image)


@pytest.mark.parametrize("filter", FILTERS)
def test_sixteen_bit_samples_are_written_big_endian(filter):
    image = _pixels(6, 7, 1, "<u2", seed=2)[..., 0]
    png = encode_png(image.astype("=u2").tobytes(), 7, 6, 1, bit_depth=16, filter=filter)
    assert np.array_equal(_decode(png).astype("u2"), image)


@pytest.mark.parametrize("encoder", available_encoders())
@pytest.mark.parametrize("level", [0, 1, 6, 9])
def test_every_installed_encoder_and_level_writes_the_same_pixels(encoder, level):
    image = _pixels(32, 32, 4, "u1", seed=3)
    assert np.array_equal(_decode(encode_png(image.tobytes(), 32, 32, level=level, encoder=encoder)), image)


def test_higher_levels_are_not_larger_on_a_smooth_image():
    image = _pixels(64, 64, 4, "u1", seed=4)
    sizes = [len(encode_png(image.tobytes(), 64, 64, level=level)) for level in (0, 1, 9)]
    assert sizes[0] > sizes[1] >= sizes[2]


def test_wrong_byte_counts_and_settings_are_refused():
    with pytest.raises(ValueError, match="do not make 4x4 pixels"):
        encode_png(b"\x00" * 10, 4, 4)
    with pytest.raises(ValueError, match="expected one of: none, sub, up"):
        encode_png(b"\x00" * 64, 4, 4, filter="paeth")
    with pytest.raises(ValueError, match="expected 0"):
        encode_png(b"\x00" * 64, 4, 4, level=12)


@pytest.mark.parametrize("filter", ["sub", "up"])
def test_the_big_integer_filters_equal_numpys(filter):
    from shaderlab.outputs import png

    image = _pixels(11, 10, 4, "u1", seed=5).tobytes()
    assert png._filtered_swar(image, filter, 40, 4, 11) == png._filtered_numpy(image, filter, 40, 4, 11)


@pytest.mark.parametrize("filter", FILTERS)
@pytest.mark.parametrize("band_bytes", [1, 100])
def test_rows_filtered_a_band_at_a_time_decode_to_the_image(monkeypatch, filter, band_bytes):
    # bands of one row and of a few rows: `up` carries the row above each band across the seam
    from shaderlab.outputs import png

    image = _pixels(23, 9, 4, "u1", seed=6)
    whole = encode_png(image[::-1].tobytes(), 9, 23, bottom_up=True, filter=filter)
    monkeypatch.setattr(png, "_BAND_BYTES", band_bytes)
    banded = encode_png(image[::-1].tobytes(), 9, 23, bottom_up=True, filter=filter)
    assert np.array_equal(_decode(banded), image)
    assert banded == whole
