"""The lab's clock: seek() moves the next frame's time, reset() goes back to the start."""

from __future__ import annotations

import pytest
from lab_scenes import CLOCK_SCALE, clock_scene

import shaderlab


def _shown_time(lab) -> float:
    return float(lab.read("clock")[0, 0, 0]) * CLOCK_SCALE


def test_time_right_after_seek_is_the_sought_time(ctx, tmp_path):
    with shaderlab.open(clock_scene(tmp_path), time=0.5, fps=30.0, ctx=ctx) as lab:
        lab.step(3)
        lab.seek(2.0)
        assert lab.time == pytest.approx(2.0, abs=1e-12)
        lab.step()
        assert lab.time == pytest.approx(2.0, abs=1e-12)
        assert _shown_time(lab) == pytest.approx(2.0, abs=1e-5)


def test_reset_after_seek_renders_frame_zero_at_the_start(ctx, tmp_path):
    start, fps = 0.5, 30.0
    with shaderlab.open(clock_scene(tmp_path), time=start, fps=fps, ctx=ctx) as lab:
        lab.step(3).seek(2.0).step(2)
        lab.reset()
        assert lab.time == pytest.approx(start, abs=1e-12)
        lab.step()
        assert _shown_time(lab) == pytest.approx(start, abs=1e-5)
        assert float(lab.read("clock")[0, 0, 1]) == 0.0  # iFrame of frame 0
        lab.step()
        assert _shown_time(lab) == pytest.approx(start + 1 / fps, abs=1e-5)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "2", None])
def test_seek_refuses_a_time_that_is_not_a_finite_number(ctx, tmp_path, bad):
    with shaderlab.open(clock_scene(tmp_path), ctx=ctx) as lab:
        with pytest.raises(shaderlab.UsageError, match="seek: expected a finite number of seconds"):
            lab.seek(bad)
