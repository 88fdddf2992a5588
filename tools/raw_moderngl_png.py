#!/usr/bin/env python3
"""The naive Python floor of one PNG: moderngl through EGL, one draw of a Shadertoy-style shader,
read-back, numpy flip and Pillow's PNG encoder; what a hand-written script does.

    python tools/raw_moderngl_png.py SHADER.glsl WIDTHxHEIGHT OUT.png

tools/bench.py's startup section runs it as a whole process beside `shaderlab render` of the same
shader at the same size, alternating, so the two figures share the machine's state.
"""

from __future__ import annotations

import sys

import moderngl
import numpy as np
from PIL import Image

VERTEX = """#version 330
in vec2 in_pos;
void main() { gl_Position = vec4(in_pos, 0.0, 1.0); }
"""
PROLOG = """#version 330
uniform vec3 iResolution;
uniform float iTime;
out vec4 shaderlab_out;
"""
EPILOG = """
void main() { mainImage(shaderlab_out, gl_FragCoord.xy); }
"""


def main() -> int:
    shader, size, out = sys.argv[1], sys.argv[2], sys.argv[3]
    w, h = (int(v) for v in size.split("x"))
    ctx = moderngl.create_context(standalone=True, backend="egl")
    with open(shader, encoding="utf-8") as f:
        program = ctx.program(vertex_shader=VERTEX, fragment_shader=PROLOG + f.read() + EPILOG)
    if "iResolution" in program:
        program["iResolution"].value = (w, h, 1.0)
    if "iTime" in program:
        program["iTime"].value = 0.0
    quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
    vao = ctx.vertex_array(program, [(quad, "2f", "in_pos")])
    fbo = ctx.simple_framebuffer((w, h), components=4)
    fbo.use()
    vao.render(moderngl.TRIANGLE_STRIP)
    pixels = np.frombuffer(fbo.read(components=4), dtype=np.uint8).reshape(h, w, 4)[::-1]
    Image.fromarray(pixels, "RGBA").save(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
