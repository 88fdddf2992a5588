"""The render farm's caller bakes once for all its workers (Lab._bake, Lab._preload; the executor's
`baked` and `preload`): which `once` targets are shipped, that a preloaded lab renders from the
shipped texels instead of baking, and that it bakes again where it must. The scene,
tests/scenes/farm/baked.toml: a 2D table from `seed`, a volume baked from the table, a bake that
reads iTime (never shipped) and a view of all three. Expected texels are computed here in numpy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import shaderlab

pytestmark = pytest.mark.gl

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "farm" / "baked.toml"


def table(seed: float) -> np.ndarray:
    """bake_table.comp.glsl in numpy, (y, x, rgba) as uint8 texels."""
    y, x = np.mgrid[0:4, 0:8]
    rgba = np.stack([x / 7.0, y / 3.0, np.full(x.shape, seed), np.ones(x.shape)], axis=-1)
    return np.round(rgba * 255.0).astype(np.uint8)


def volume(tab: np.ndarray) -> np.ndarray:
    """bake_volume.comp.glsl in numpy from the table's texels, (z, y, x, rgba) float32."""
    t = tab.astype(np.float64) / 255.0
    out = np.zeros((4, 4, 4, 4))
    for z in range(4):
        for y in range(4):
            for x in range(4):
                tx = t[y, 2 * x]
                out[z, y, x] = (tx[0], tx[1], tx[2] * (z + 1) * 0.25, 1.0)
    return out.astype(np.float32)


def open_lab(**options):
    return shaderlab.open(SCENE, watch=False, **options)


def test_time_independent_bakes_are_shipped_with_the_texels_numpy_predicts():
    with open_lab(params={"seed": 0.6}) as lab:
        baked = lab._bake()
        assert lab.frame == 0  # baking renders no frame
    assert sorted(baked) == ["table", "volume"]  # `clock` reads iTime: its worker bakes it then
    got_table = np.frombuffer(baked["table"], np.uint8).reshape(4, 8, 4)
    np.testing.assert_array_equal(got_table, table(0.6))  # GL order: row 0 is y = 0
    got_volume = np.frombuffer(baked["volume"], np.float32).reshape(4, 4, 4, 4)
    np.testing.assert_allclose(got_volume, volume(table(0.6)), atol=1e-6)


def test_a_preloaded_lab_renders_from_the_shipped_texels_and_bakes_the_rest():
    """Texels that no bake of this lab would make (the table zeroed, the volume's blue at 0.75):
    the preloaded lab shows them, so it did not bake them; its iTime bake is its own and matches."""
    with open_lab() as reference:
        reference.goto(5).step()
        expected = reference.read("screen", "float32")
    zero_table = np.zeros((4, 8, 4), np.uint8).tobytes()
    vol = np.zeros((4, 4, 4, 4), np.float32)
    vol[..., 2] = 0.75
    with open_lab() as lab:
        assert lab._preload({"table": zero_table, "volume": vol.tobytes()}) == {"table", "volume"}
        lab.goto(5).step()
        got = lab.read("screen", "float32")
    assert np.all(got[..., 0] == 0.0) and expected[..., 0].max() > 0.5  # red: the table's x
    np.testing.assert_allclose(got[..., 1], 0.75, atol=1 / 255)  # green: the volume's blue
    np.testing.assert_allclose(got[..., 2], expected[..., 2], atol=1 / 255)  # blue: time and clock


def test_shipped_bakes_render_what_a_lab_baking_itself_renders():
    with open_lab(params={"seed": 0.9}) as caller:
        baked = caller._bake()
    with open_lab(params={"seed": 0.9}) as worker, open_lab(params={"seed": 0.9}) as alone:
        worker._preload(baked)
        for lab in (worker, alone):
            lab.goto(3).step(2)
        np.testing.assert_array_equal(worker.read("screen"), alone.read("screen"))


def test_wrong_sizes_are_left_to_their_own_bake_and_a_changed_parameter_bakes_again():
    with open_lab() as lab:
        assert lab._preload({"table": b"\0" * 12, "nothing": b"", "clock": b"\0" * 64}) == set()
        lab.step()
        np.testing.assert_allclose(lab.read("screen", "float32")[..., 0].max(), 1.0, atol=1 / 255)
    vol = np.zeros((4, 4, 4, 4), np.float32).tobytes()
    with open_lab() as lab, open_lab(params={"seed": 0.4}) as fresh:
        lab._preload({"table": table(0.25).tobytes(), "volume": vol})
        lab.set(seed=0.4)  # the table's bake reads seed, the volume's reads the table: both run again
        lab.step()
        fresh.step()
        np.testing.assert_array_equal(lab.read("screen"), fresh.read("screen"))
