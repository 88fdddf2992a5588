"""Reading targets back: 2D targets through their framebuffers, 3D ones whole, single texels, and
the float accumulation of a multi-sample frame (summed on the GPU, read once)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..scene.model import FORMATS
from .resources import TargetGL

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["read_front", "read_image", "read_volume", "read_texel", "Accumulator"]

_ACCUMULATE_FRAGMENT = """#version 330 core
// Adds one sample of a target to its float accumulation (additive blending), in linear light.
uniform sampler2D source;
uniform int decode;  // 1: an 8-bit target, which holds sRGB-encoded values (IEC 61966-2-1)
uniform int opaque;  // 1: the screen of a scene shown opaque
out vec4 sum;
void main() {
    vec4 c = texelFetch(source, ivec2(gl_FragCoord.xy), 0);
    if (decode == 1) {
        c.rgb = mix(c.rgb / 12.92, pow((c.rgb + 0.055) / 1.055, vec3(2.4)), greaterThan(c.rgb, vec3(0.04045)));
    }
    if (opaque == 1) c.a = 1.0;
    sum = c;
}
"""
_ACCUMULATE_VERTEX = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""


def read_front(tgl: TargetGL, into: bytearray | None = None) -> Any:
    """Texels of a 2D target through its framebuffer (glReadPixels).

    Not texture.read(): on llvmpipe glGetTexImage of a float texture can
    return texels from before the last draw (seen in the tests); ReadPixels
    waits for the draw.
    """
    comps, dtype, _, _ = FORMATS[tgl.target.format]
    fb = tgl.framebuffers[tgl.front_index]
    if into is not None:
        fb.read_into(into, components=comps, dtype=dtype)
        return into
    return fb.read(components=comps, dtype=dtype)


def read_image(tgl: TargetGL, opaque: bool, as_float: bool) -> np.ndarray:
    """A 2D target with row 0 at the top: uint8 (h, w, 4), or float32 for float targets/as_float;
    `opaque`: alpha set to one (the screen of a scene without alpha)."""
    comps, dtype, _, _ = FORMATS[tgl.target.format]
    raw = read_front(tgl)
    w, h = tgl.size
    data = np.frombuffer(raw, {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype]).reshape(h, w, comps)[::-1]
    if dtype == "f1" and not as_float:
        if comps != 4:
            data = np.concatenate([data, np.zeros((h, w, 4 - comps), "u1")], axis=-1)
            data[..., 3] = 255
        data = np.array(data)  # a writable copy: the readback buffer may be a read-only view
        if opaque:
            data[..., 3] = 255
        return data
    data = data.astype("f4") / (255.0 if dtype == "f1" else 1.0)
    if comps != 4:
        pad = np.zeros((h, w, 4 - comps), "f4")
        pad[..., -1] = 1.0
        data = np.concatenate([data, pad], axis=-1)
    data = np.ascontiguousarray(data)
    if opaque:
        data[..., 3] = 1.0
    return data


def read_volume(ctx: Any, tgl: TargetGL, as_float: bool) -> np.ndarray:
    """A 3D target (nz, ny, nx, c): uint8 for 8-bit formats (as 2D targets), float32 for float
    ones or with `as_float` (8-bit values in [0, 1])."""
    comps, dtype, _, _ = FORMATS[tgl.target.format]
    nx, ny, nz = tgl.size
    ctx.finish()  # glGetTexImage may not wait for the compute writes on every driver
    data = np.frombuffer(tgl.front.read(), {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype])
    data = data.reshape(nz, ny, nx, comps)
    if dtype == "f1" and not as_float:
        return np.array(data)  # a writable copy of the readback
    data = data.astype("f4")
    return data / 255.0 if dtype == "f1" else data


def read_texel(ctx: Any, tgl: TargetGL, x: int, y: int, z: int | None, back: bool) -> tuple[float, ...]:
    """One texel as four floats (8-bit formats in [0, 1]); (x, y) with row 0 at the bottom, as gl_FragCoord."""
    comps, dtype, _, _ = FORMATS[tgl.target.format]
    kind = {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype]
    index = (1 - tgl.front_index) if back and tgl.target.ping_pong else tgl.front_index
    if tgl.target.kind == "3d":
        ctx.finish()
        nx, ny, nz = tgl.size
        volume = np.frombuffer(tgl.textures[index].read(), kind).reshape(nz, ny, nx, comps)
        texel = volume[z or 0, y, x]
    else:
        raw = tgl.framebuffers[index].read(viewport=(x, y, 1, 1), components=comps, dtype=dtype)
        texel = np.frombuffer(raw, kind)[:comps]
    values = [float(v) / (255.0 if dtype == "f1" else 1.0) for v in texel]
    values += [0.0, 0.0, 1.0][len(values) - 1 :] if len(values) < 4 else []
    return tuple(values[:4])


class Accumulator:
    """Float sums of 2D targets across the samples of a multi-sample frame, in linear light: each
    sample is added on the GPU (additive blending), and the mean is read back once."""

    def __init__(self, ctx: Any):
        self.ctx = ctx
        self.sums: dict[str, tuple[Any, Any, TargetGL, int]] = {}  # name: (texture, framebuffer, target, samples)
        self.program: tuple[Any, Any] | None = None  # the program and its vertex array

    def add(self, name: str, tgl: TargetGL, first: bool, opaque: bool) -> None:
        """Add the target's current contents to its sum (`first`: start a new sum); `opaque`: as the
        screen of a scene without alpha."""
        import moderngl

        ctx = self.ctx
        entry = self.sums.get(name)
        if entry is None or entry[2] is not tgl:
            if entry is not None:
                entry[1].release(), entry[0].release()
            texture = ctx.texture(tgl.size, 4, dtype="f4")
            entry = (texture, ctx.framebuffer(color_attachments=[texture]), tgl, 0)
        if self.program is None:
            program = ctx.program(vertex_shader=_ACCUMULATE_VERTEX, fragment_shader=_ACCUMULATE_FRAGMENT)
            self.program = (program, ctx.vertex_array(program, []))
        program, vao = self.program
        texture, fbo, _, count = entry
        fbo.use()
        if first:
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            count = 0
        tgl.front.use(location=0)
        program["source"].value = 0
        program["decode"].value = 1 if FORMATS[tgl.target.format][1] == "f1" else 0
        program["opaque"].value = 1 if opaque else 0
        ctx.enable_only(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        vao.render(4, vertices=3)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.enable_only(0)
        self.sums[name] = (texture, fbo, tgl, count + 1)

    def mean(self, name: str) -> np.ndarray:
        """The mean of the samples added for `name`: float32 (h, w, 4), linear, row 0 at the top."""
        texture, fbo, tgl, count = self.sums[name]
        w, h = tgl.size
        data = np.frombuffer(fbo.read(components=4, dtype="f4"), "f4").reshape(h, w, 4)[::-1]
        mean: np.ndarray = np.ascontiguousarray(data) * np.float32(1.0 / max(count, 1))
        return mean

    def release_sums(self) -> None:
        """Release every sum (their targets are about to go)."""
        for texture, fbo, _, _ in self.sums.values():
            fbo.release(), texture.release()
        self.sums = {}

    def release(self) -> None:
        self.release_sums()
        if self.program is not None:
            self.program[1].release(), self.program[0].release()
            self.program = None
