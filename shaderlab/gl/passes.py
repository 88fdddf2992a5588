"""What one pass sets and draws besides its program: its own uniform values (sizes, units), the
values of a pass that draws part of a larger picture (a poster tile, a sub-pixel sample), and
compute kernels run as fragment shaders where compute shaders are missing (OpenGL < 4.3)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..base.uniforms import FrameInputs
from ..planning.plan import PassPlan
from ..scene.model import FORMATS, ComputePass, MeshPass
from .programs import Program
from .resources import Slab, TargetGL

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["static_values", "view_values", "follows_screen", "run_fragment_kernel"]

_IDENTITY = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def follows_screen(targets: dict[str, TargetGL], name: str) -> bool:
    """True for the screen and the 2D targets whose size is a scale of it (no size, no file)."""
    if name == "screen":
        return True
    t = targets[name].target
    return t.kind == "2d" and t.size is None and t.file is None


def static_values(
    p: PassPlan, prog: Program, targets: dict[str, TargetGL]
) -> tuple[dict[str, Any], tuple[int, ...], bool]:
    """A pass's own uniform values (the size it writes, its channels' units and sizes), the
    texture units of the unbound channels the program samples (they get the black texture), and
    whether the pass draws the view (a poster tile's origin and a sample's offset apply to it)."""
    spec = p.spec
    size = targets[spec.writes[0]].size
    values: dict[str, Any] = {}
    values["iResolution"] = (float(size[0]), float(size[1]), float(size[2]) if len(size) > 2 else 1.0)
    values["u_resolution"] = values["iResolution"][:2]
    values["uUVTransform"] = (1.0, 1.0, 0.0, 0.0)
    values["uFragCoordOffset"] = (0.0, 0.0)  # a sub-pixel sample or a tile sets its own (view_values)
    for b in p.bindings:
        tgl = targets[b.target]
        values[b.uniform] = b.unit
        values[f"{b.uniform}Resolution"] = (float(tgl.size[0]), float(tgl.size[1]))  # glslViewer's u_texNResolution
    for channel, target in enumerate(p.channels):
        if target is not None:
            values[f"iChannel{channel}"] = p.units[target]
    for channel, unit in p.black_channels:
        values[f"iChannel{channel}"] = unit
    if "iChannelResolution" in prog.uniforms:
        resolutions = np.zeros((4, 3), "f4")
        for channel, target in enumerate(p.channels):
            if target is not None:
                resolutions[channel] = (targets[target].size + (1,))[:3]
        values["iChannelResolution"] = resolutions
    if isinstance(spec, MeshPass):
        values["uModel"] = _IDENTITY
    compute = isinstance(spec, ComputePass)
    if compute:
        values["uImageSize"] = tuple(size) + (1,) * (3 - len(size))
    black = tuple(unit for channel, unit in p.black_channels if f"iChannel{channel}" in prog.uniforms)
    return values, black, not compute and not p.once and all(follows_screen(targets, w) for w in spec.writes)


def view_values(
    p: PassPlan,
    values: dict[str, Any],
    size: tuple[int, ...],
    screen: tuple[int, int],
    inputs: FrameInputs,
    common: dict[str, Any],
) -> dict[str, Any]:
    """A pass's values when it draws part of a larger picture or a sub-pixel sample: the whole
    picture's resolution, gl_FragCoord's offset, vUV's transform and (mesh passes) a projection
    that puts the picture's part on this target."""
    scale = (size[0] / screen[0], size[1] / screen[1])
    full = inputs.full_size or screen
    whole = (full[0] * scale[0], full[1] * scale[1])  # the picture in this target's pixels
    offset = (inputs.pixel_offset[0] * scale[0], inputs.pixel_offset[1] * scale[1])
    values = dict(values)
    values["iResolution"] = (float(whole[0]), float(whole[1]), 1.0)
    values["u_resolution"] = values["iResolution"][:2]
    values["uFragCoordOffset"] = offset
    values["uUVTransform"] = (size[0] / whole[0], size[1] / whole[1], offset[0] / whole[0], offset[1] / whole[1])
    projection = common.get("uProjection")
    if isinstance(p.spec, MeshPass) and projection is not None:
        # clip-space affine map from the picture's NDC to this target's: x_t = a x + b w
        a = (whole[0] / size[0], whole[1] / size[1])
        b = (a[0] - 1.0 - 2.0 * offset[0] / size[0], a[1] - 1.0 - 2.0 * offset[1] / size[1])
        to_target = np.eye(4)
        to_target[0, 0], to_target[1, 1] = a
        to_target[0, 3], to_target[1, 3] = b
        # pyrr's matrices are row-vector (clip = p @ P): the column-vector map applies as its transpose
        values["uProjection"] = (np.asarray(projection, "f8") @ to_target.T).astype("f4")
    return values


def run_fragment_kernel(prog: Program, tgl: TargetGL, slab: Slab | None) -> None:
    """A compute kernel planned as a fragment shader (OpenGL < 4.3): drawn over a 2D target's
    framebuffer, or over a 3D target's z slices stacked in a 2D slab, copied in through a pixel
    buffer. The slab starts as a copy of the target, so a texel the kernel does not write keeps
    its value, as with compute."""
    back = tgl.textures[tgl.back_index]
    base = prog.uniforms.get("shaderlab_slice_base")
    if tgl.target.kind != "3d":
        if base is not None:
            base.value = 0
        tgl.framebuffers[tgl.back_index].use()
        prog.vao.render(4, vertices=3)
        return
    assert slab is not None, "a 3D target needs its slab"
    nx, ny, nz = tgl.size
    comps, dtype, _, texel_bytes = FORMATS[tgl.target.format]
    slice_bytes = nx * ny * texel_bytes
    back.read_into(slab.volume)
    for first in range(0, nz, slab.depth):
        count = min(slab.depth, nz - first)
        if slab.depth == nz:
            slab.texture.write(slab.volume)
        else:
            slab.texture.write(
                slab.volume.read(size=count * slice_bytes, offset=first * slice_bytes),
                viewport=(0, 0, nx, ny * count),
            )
        if base is not None:
            base.value = first
        slab.framebuffer.viewport = (0, 0, nx, ny * count)
        slab.framebuffer.use()
        prog.vao.render(4, vertices=3)
        slab.framebuffer.read_into(slab.pixels, viewport=(0, 0, nx, ny * count), components=comps, dtype=dtype)
        back.write(slab.pixels, viewport=(0, 0, first, nx, ny, count))
