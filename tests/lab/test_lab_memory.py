"""Outputs held in memory are refused before the first frame when they cannot fit, with the estimate;
a MemoryError is one line; a tiled poster that will take hours says so."""

from __future__ import annotations

import numpy as np
import pytest
from lab_scenes import gradient_scene

import shaderlab
from shaderlab.base import memory

GIB = 2**30


@pytest.fixture
def one_gib(monkeypatch):
    """The machine as if 1 GiB were available."""
    monkeypatch.setattr(memory, "available_memory", lambda: GIB)


def test_an_array_that_cannot_fit_is_refused_with_its_size_and_estimate(ctx, one_gib):
    estimate = 100000 * 100000 * 4 / GIB  # RGBA, one byte a channel
    with pytest.raises(shaderlab.RenderError) as caught:
        shaderlab.render(gradient_scene(), size=(100000, 100000), ctx=ctx)
    text = str(caught.value)
    assert "100000x100000" in text and f"{estimate:.1f} GiB" in text and "1.0 GiB is available" in text


def test_a_npy_output_that_cannot_fit_fails_in_one_line_before_rendering(ctx, tmp_path, one_gib, capsys):
    path = tmp_path / "huge.npy"
    scene = tmp_path / "gradient.glsl"
    scene.write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(p / iResolution.xy, 0.0, 1.0); }\n")
    code = shaderlab.main(["render", str(scene), "--size", "100000x100000", "-o", str(path)])
    err = capsys.readouterr().err
    estimate = 100000 * 100000 * 4 * 4 / GIB  # float32 RGBA
    assert code != 0 and not path.exists()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and f"{estimate:.1f} GiB" in lines[0]
    assert "huge.npy at 100000x100000" in lines[0]


def test_an_animation_counts_every_frame_it_holds(ctx, tmp_path, one_gib):
    from shaderlab.jobs.render import render_to
    from shaderlab.outputs.files import parse_output

    frames, w, h = 40, 2048, 2048
    estimate = (w * h * 4 + 2 * frames * w * h * 4) / GIB  # the frame read, the RGBA arrays and their images
    with shaderlab.open(gradient_scene(), size=(w, h), ctx=ctx) as lab:
        with pytest.raises(shaderlab.RenderError, match=rf"{frames} frames held .* {estimate:.1f} GiB"):
            render_to(lab, parse_output(str(tmp_path / "clip.gif")), frames=frames)
        assert lab.frame == 0  # refused before any frame rendered


def test_a_memory_error_while_reading_is_one_render_error(ctx, monkeypatch):
    with shaderlab.open(gradient_scene(), size=(8, 8), ctx=ctx) as lab:
        lab.step()

        def no_memory(*args, **kwargs):
            raise MemoryError()

        monkeypatch.setattr(lab.executor, "read", no_memory)
        with pytest.raises(shaderlab.RenderError, match=r"target 'screen' at 8x8: out of memory"):
            lab.read()


def test_a_poster_that_will_take_hours_says_so_after_its_first_band(ctx, tmp_path, monkeypatch, capsys):
    from shaderlab.jobs import render as render_module

    ticks = iter([0.0, 10000.0])  # the clock when the poster starts, and after its first band
    monkeypatch.setattr(render_module, "_clock", lambda: next(ticks, 10000.0))
    scene = tmp_path / "gradient.glsl"
    scene.write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(p / iResolution.xy, 0.0, 1.0); }\n")
    path = tmp_path / "poster.png"
    code = shaderlab.main(["render", str(scene), "--size", "64x64", "--tile", "16x16", "-o", str(path)])
    err = capsys.readouterr().err
    hours = 10000.0 / (16 * 64) * (64 * 64) / 3600  # the first band's seconds per pixel, for every pixel
    assert code == 0 and path.exists()
    assert f"will take about {hours:.1f} hours" in err and "16 tiles" in err


def test_a_small_render_is_not_refused(ctx, one_gib):
    image = shaderlab.render(gradient_scene(), size=(8, 4), ctx=ctx)
    x = (np.arange(8) + 0.5) / 8  # pixel centres
    assert np.abs(image[0, :, 0].astype(float) - np.round(x * 255)).max() <= 1
