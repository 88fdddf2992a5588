"""Reading a 3D target: uint8 for an 8-bit format, as for 2D targets; float32 when asked."""

from __future__ import annotations

import numpy as np
import pytest

import shaderlab

FILL = """layout(local_size_x = 1, local_size_y = 1, local_size_z = 1) in;
void main() {
    ivec3 p = ivec3(gl_GlobalInvocationID);
    imageStore(grid, p, vec4(p, 255.0) / 255.0);
}
"""

SCENE = """
size = [4, 4]

[[targets]]
name = "grid"
kind = "3d"
size = [5, 3, 2]
format = "rgba8"
filter = "nearest"

[[passes]]
kind = "compute"
program = "fill.comp.glsl"
writes = "grid"
when = "once"

[[passes]]
kind = "fullscreen"
program = "show.glsl"
reads = ["grid"]
"""


def _expected() -> np.ndarray:
    """Texel (x, y, z) holds (x, y, z, 255); arrays are (nz, ny, nx, 4)."""
    z, y, x = np.meshgrid(np.arange(2), np.arange(3), np.arange(5), indexing="ij")
    return np.stack([x, y, z, np.full(x.shape, 255)], -1).astype(np.uint8)


@pytest.mark.compute
def test_an_rgba8_3d_target_reads_as_uint8_and_as_float_when_asked(ctx, tmp_path):
    (tmp_path / "fill.comp.glsl").write_text(FILL)
    (tmp_path / "show.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = texture(grid, vec3(0.5)); }\n")
    scene = shaderlab.Scene.from_toml(SCENE, base_dir=tmp_path)
    with shaderlab.open(scene, ctx=ctx) as lab:
        lab.step()
        plain = lab.read("grid")
        assert plain.dtype == np.uint8 and plain.shape == (2, 3, 5, 4)
        np.testing.assert_array_equal(plain, _expected())
        as_float = lab.read("grid", "float32")
        assert as_float.dtype == np.float32
        np.testing.assert_allclose(as_float, _expected() / 255.0, atol=1e-6)
        np.testing.assert_array_equal(lab.read("grid", "uint8"), _expected())
