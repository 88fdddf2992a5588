"""Small scenes the lab tests render, each with a value numpy or arithmetic predicts."""

from __future__ import annotations

from pathlib import Path

import shaderlab

CLOCK_SCALE = 8.0  # the clock target holds iTime / CLOCK_SCALE (iTime up to 8 s fits [0, 1])

CLOCK = """
title = "clock"
size = [4, 4]

[[targets]]
name = "clock"
size = [1, 1]
format = "rgba32f"

[[passes]]
kind = "fullscreen"
program = "clock.glsl"
writes = "clock"

[[passes]]
kind = "fullscreen"
program = "show.glsl"
reads = ["clock"]
"""


def clock_scene(folder: Path) -> shaderlab.Scene:
    """A scene whose float target `clock` holds (iTime / CLOCK_SCALE, iFrame, 0, 1)."""
    (folder / "clock.glsl").write_text(
        f"void mainImage(out vec4 c, in vec2 p) {{ c = vec4(iTime / {CLOCK_SCALE}, float(iFrame), 0.0, 1.0); }}\n"
    )
    (folder / "show.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = texelFetch(clock, ivec2(0), 0); }\n")
    return shaderlab.Scene.from_toml(CLOCK, base_dir=folder)


def gradient_scene() -> shaderlab.Scene:
    """A stateless scene: red = x / width, green = y / height."""
    return shaderlab.Scene.from_glsl(
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(p / iResolution.xy, 0.0, 1.0); }\n", name="gradient"
    )
