"""RenderOptions: checked once, frozen, hashable and picklable; render, open and Lab take it or keywords."""

from __future__ import annotations

import math
import pickle

import pytest
from lab_scenes import CLOCK_SCALE, clock_scene

import shaderlab
from shaderlab import RenderOptions


@pytest.mark.parametrize(
    "keywords, message",
    [
        (dict(time=float("nan")), r"time: expected a finite number of seconds, found nan"),
        (dict(time=float("inf")), r"time: expected a finite number of seconds, found inf"),
        (dict(time="1"), r"time: expected a finite number"),
        (dict(fps=0), r"fps: expected a finite number greater than 0"),
        (dict(fps=float("nan")), r"fps: expected a finite number greater than 0"),
        (dict(size=(0, 4)), r"size: expected \(width, height\)"),
        (dict(size=(4.5, 4)), r"size: expected \(width, height\)"),
        (dict(frames=0), r"frames: expected a whole number from 1"),
        (dict(ssaa=17), r"ssaa: expected a whole number from 1 to 16"),
        (dict(shutter=-0.5), r"shutter: expected a fraction of a frame of 0 or more"),
        (dict(motion_samples=4), r"motion_samples: motion blur needs a shutter"),
        (dict(mouse=(1, 2, 3)), r"mouse: expected \(x, y\) or \(x, y, click_x, click_y\)"),
        (dict(keys=["NOPE"]), r"keys: unknown key 'NOPE'"),
        (dict(camera={"fov": 200}), r"camera fov: expected a value between 0 and 180"),
        (dict(camera={"positon": (0, 0, 1)}), r"camera positon: unknown key 'positon' \(did you mean 'position'\?\)"),
        (dict(params=[("a", 1)]), r"params: expected a mapping"),
        (dict(tile=(0, 8)), r"tile: expected \(width, height\)"),
        (dict(audio_channel=7), r"audio_channel: expected a channel number 0-3"),
    ],
)
def test_each_bad_value_is_a_usage_error_naming_the_option(keywords, message):
    with pytest.raises(shaderlab.UsageError, match=message):
        RenderOptions(**keywords)


def test_the_api_refuses_a_nan_time_as_the_command_line_does(tmp_path):
    with pytest.raises(shaderlab.UsageError, match="time: expected a finite number"):
        shaderlab.render(clock_scene(tmp_path), time=float("nan"))


def test_options_are_frozen_hashable_and_survive_pickling():
    options = RenderOptions(
        size=(16, 8), time=1.5, params={"k": [1, 2, 3]}, camera={"position": "0,0,4"}, defines={"FAST": True}
    )
    copy = pickle.loads(pickle.dumps(options))
    assert copy == options and hash(copy) == hash(options)
    assert options.params["k"] == (1, 2, 3) and options.camera["position"] == (0.0, 0.0, 4.0)
    assert options.defines == (("FAST", "1"),)
    with pytest.raises(AttributeError):
        options.time = 2.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        options.params["k"] = 0  # type: ignore[index]


def test_a_changed_copy_is_checked_again():
    options = RenderOptions(time=1.0)
    assert options.replace(time=2.0).time == 2.0 and options.time == 1.0
    with pytest.raises(shaderlab.UsageError, match="time"):
        options.replace(time=math.inf)


def test_render_and_open_take_options_or_keywords_with_the_same_clock(ctx, tmp_path):
    scene = clock_scene(tmp_path)
    fps, frames, start = 10.0, 3, 0.25
    last = start + (frames - 1) / fps  # the time of the last frame rendered
    options = RenderOptions(time=start, fps=fps, frames=frames)
    from_options = shaderlab.render(scene, options, target="clock", ctx=ctx)
    from_keywords = shaderlab.render(scene, target="clock", ctx=ctx, time=start, fps=fps, frames=frames)
    for image in (from_options, from_keywords):
        assert image[0, 0, 0] * CLOCK_SCALE == pytest.approx(last, abs=1e-5)
        assert image[0, 0, 1] == frames - 1
    with shaderlab.open(scene, options, ctx=ctx, time=1.0) as lab:  # a keyword replaces that field
        assert lab.options.time == 1.0 and lab.options.fps == fps
        assert float(lab.step().read("clock")[0, 0, 0]) * CLOCK_SCALE == pytest.approx(1.0, abs=1e-5)


def test_an_unknown_keyword_lists_the_options(tmp_path):
    with pytest.raises(shaderlab.UsageError, match=r"unknown option 'szie' \(did you mean 'size'\?\).*fps"):
        shaderlab.open(clock_scene(tmp_path), szie=(4, 4))


def test_render_options_is_public():
    assert "RenderOptions" in shaderlab.__all__ and shaderlab.RenderOptions is RenderOptions
