"""GL objects by key: the textures and framebuffers of a target, the slabs that stand in for 3D
targets of fragment kernels, and the vertex and index buffers of meshes.

Each is made from a plan's spec and released by its owner (the executor), never shared between
contexts.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from ..base.errors import RenderError, SceneError, ShaderlabError
from ..planning.plan import PassPlan, Plan, TargetSpec
from ..scene.mesh import mesh_for
from ..scene.model import FORMATS, Target
from ..scene.textures import load_texture

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = [
    "TargetGL",
    "Slab",
    "slab_for",
    "Meshes",
    "build_targets",
    "make_target",
    "check_target_size",
    "memory_budget",
]


class TargetGL:
    """One or two textures (ping-pong) plus framebuffers for 2D targets."""

    def __init__(self, ctx: Any, spec: TargetSpec, size: tuple[int, ...], data: Any):
        """`data`: the texels of the target's file (a cube map: its six faces), or None for zeros."""
        self.spec = spec
        target = spec.target
        self.target, self.size = target, size
        comps, dtype, _, _ = FORMATS[target.format]
        count = 2 if target.ping_pong else 1
        make = {"3d": ctx.texture3d, "cube": ctx.texture_cube}.get(target.kind, ctx.texture)
        raw = data.tobytes() if data is not None and target.kind != "cube" else None
        if target.kind == "cube":  # zeros until written, like a 2D buffer
            raw = (
                b"".join(face.tobytes() for face in data)
                if data is not None
                else bytes(6 * size[0] * size[1] * FORMATS[target.format][3])
            )
        try:
            self.textures = [make(size, comps, raw, dtype=dtype) for _ in range(count)]
        except Exception as err:  # moderngl raises its own Error for out-of-memory/oversize
            raise RenderError(
                f"target '{target.name}': cannot create a {target.kind} texture of size "
                f"{list(size)} ({target.format}): {err}"
            ) from None
        import moderngl

        filt = moderngl.NEAREST if target.filter == "nearest" else moderngl.LINEAR
        self.mipmaps = target.filter == "mipmap"
        for t in self.textures:
            t.filter = (moderngl.LINEAR_MIPMAP_LINEAR if self.mipmaps else filt, filt)
            if self.mipmaps:
                t.build_mipmaps()
            if target.kind == "cube":
                continue  # cube maps are sampled seamlessly, without wrap modes
            repeat = target.wrap == "repeat"
            t.repeat_x = t.repeat_y = repeat
            if target.kind == "3d":
                t.repeat_z = repeat
        self.framebuffers: list[Any] = []
        self.depth: Any = None
        self.depth_framebuffers: list[Any] = []
        self.depth_only: Any = None
        self.face_texture = None
        if target.kind == "2d":
            self.framebuffers = [ctx.framebuffer(color_attachments=[t]) for t in self.textures]
            if data is None:
                for fb in self.framebuffers:  # a buffer starts at zero (Shadertoy's do), not undefined
                    fb.clear(0.0, 0.0, 0.0, 0.0)
        elif target.kind == "cube":
            # a cube buffer pass draws its six faces stacked into one image, then copies them in
            self.face_texture = ctx.texture((size[0], 6 * size[0]), comps, dtype=dtype)
            self.framebuffers = [ctx.framebuffer(color_attachments=[self.face_texture])] * count
        self.front_index = 0
        self.read_buffer: bytearray | None = None

    def with_depth(self, ctx: Any) -> list[Any]:
        """Framebuffers that also have a depth buffer (made on first use by a mesh pass)."""
        if self.depth is None:
            self.depth = ctx.depth_renderbuffer(self.size)
            self.depth_framebuffers = [
                ctx.framebuffer(color_attachments=[t], depth_attachment=self.depth) for t in self.textures
            ]
            self.depth_only = ctx.framebuffer(depth_attachment=self.depth)
        return self.depth_framebuffers

    @property
    def front(self) -> Any:
        return self.textures[self.front_index]

    @property
    def back_index(self) -> int:
        return 1 - self.front_index if self.target.ping_pong else 0

    def swap(self) -> None:
        if self.target.ping_pong:
            self.front_index = 1 - self.front_index

    def after_write(self) -> None:
        """Finish a write into the back texture: copy a cube buffer's faces in, rebuild mipmaps."""
        back = self.textures[self.back_index]
        if self.target.kind == "cube":
            comps, dtype, _, _ = FORMATS[self.target.format]
            data = self.framebuffers[0].read(components=comps, dtype=dtype)
            face_bytes = len(data) // 6
            for face in range(6):
                back.write(face, data[face * face_bytes : (face + 1) * face_bytes])
        if self.mipmaps:
            back.build_mipmaps()

    def reset(self) -> None:
        """Back to the first frame's contents: zero, or the file's texels (when it still loads)."""
        comps, dtype, _, texel = FORMATS[self.target.format]
        texels = int(np.prod(self.size))
        data = None
        if self.target.file is not None and self.target.kind != "cube":
            try:
                data = load_texture(self.target.file, self.target).tobytes()
            except ShaderlabError:
                data = None
        for texture in self.textures:
            if self.target.kind == "cube":
                for face in range(6):
                    texture.write(face, bytes(texels * texel))
            else:
                texture.write(data if data is not None and len(data) == texels * texel else bytes(texels * texel))
            if self.mipmaps:
                texture.build_mipmaps()

    def info(self) -> dict[str, Any]:
        """Kind, size, format, ping-pong and bytes of GPU memory."""
        t = self.target
        texel = FORMATS[t.format][3]
        nbytes = int(np.prod(self.size)) * texel * len(self.textures) * (6 if t.kind == "cube" else 1)
        return dict(kind=t.kind, size=tuple(self.size), format=t.format, ping_pong=t.ping_pong, bytes=nbytes)

    def release(self) -> None:
        for fb in dict.fromkeys(
            self.framebuffers + self.depth_framebuffers + ([self.depth_only] if self.depth_only else [])
        ):
            fb.release()
        if self.face_texture is not None:
            self.face_texture.release()
        for t in self.textures:
            t.release()
        if self.depth is not None:
            self.depth.release()


class Slab:
    """A 2D texture holding `depth` z slices of a 3D target stacked along y (as many as the driver's
    texture size allows), its framebuffer, and pixel buffers for the copies in and out (on the GPU)."""

    def __init__(self, ctx: Any, tgl: TargetGL, max_size: int):
        nx, ny, nz = tgl.size
        comps, dtype, _, texel_bytes = FORMATS[tgl.target.format]
        self.depth = max(1, min(nz, max_size // max(ny, 1)))
        self.texture = ctx.texture((nx, ny * self.depth), comps, dtype=dtype)
        self.texture.filter = (0x2600, 0x2600)  # GL_NEAREST: only ever written and read back
        self.framebuffer = ctx.framebuffer(color_attachments=[self.texture])
        self.pixels = ctx.buffer(reserve=nx * ny * self.depth * texel_bytes)
        self.volume = ctx.buffer(reserve=nx * ny * nz * texel_bytes)

    def release(self) -> None:
        self.framebuffer.release()
        self.texture.release()
        self.pixels.release()
        self.volume.release()


def slab_for(ctx: Any, slabs: dict[tuple[Any, ...], Slab], tgl: TargetGL) -> Slab:
    """The slab of a 3D target's shape (made on first use, kept in `slabs` by format and size)."""
    key = (tgl.target.format, tuple(tgl.size))
    slab = slabs.get(key)
    if slab is None:
        info = ctx.info
        limit = int(info.get("GL_MAX_TEXTURE_SIZE") or 4096)
        viewport = info.get("GL_MAX_VIEWPORT_DIMS")
        if viewport:  # a slab is drawn in one viewport, which may be smaller than a texture
            limit = min(limit, int(viewport[1]))
        slab = slabs[key] = Slab(ctx, tgl, limit)
    return slab


def build_targets(ctx: Any, plan: Plan, current: dict[str, TargetGL]) -> tuple[dict[str, TargetGL], list[str]]:
    """The targets of `plan`: each of `current` whose spec did not change, the others made anew,
    and the errors of files that went bad. A target that cannot be made raises (after releasing
    what this call made), except when the file of a target that exists already goes bad (an edit
    mid-session): that target keeps its last good contents, and its error is returned."""
    made: dict[str, TargetGL] = {}
    errors: list[str] = []
    try:
        for name, spec in plan.targets.items():
            old = current.get(name)
            if old is not None and old.spec == spec:
                made[name] = old
                continue
            try:
                made[name] = make_target(ctx, spec)
            except (SceneError, RenderError) as err:
                if (
                    old is None
                    or spec.target.file is None
                    or old.target.name != name
                    or old.spec.target.kind != spec.target.kind
                ):
                    raise
                errors.append(str(err))
                made[name] = old
    except ShaderlabError:
        for name, tgl in made.items():  # nothing half-built survives a failed target
            if current.get(name) is not tgl:
                tgl.release()
        raise
    return made, errors


def make_target(ctx: Any, spec: TargetSpec) -> TargetGL:
    """The GL objects of one target: its file's contents (a texture, the faces of a cube map) or zeros."""
    t, size = spec.target, spec.size
    if t.kind == "cube":
        from ..scene.cubemap import load_cube_faces

        faces = load_cube_faces(t) if t.file is not None or t.files is not None else None
        size = (faces[0].shape[1], faces[0].shape[0]) if faces is not None else size
        assert size is not None
        check_target_size(ctx, t, size)
        return TargetGL(ctx, spec, size, faces)
    data = load_texture(t.file, t) if t.file is not None else None
    if data is not None:
        size = tuple(reversed(data.shape[:-1]))
    assert size is not None
    check_target_size(ctx, t, size)
    return TargetGL(ctx, spec, size, data)


def check_target_size(ctx: Any, t: Target, size: tuple[int, ...]) -> None:
    """A SceneError when a target is larger than the driver allows or than half the memory."""
    limit = ctx.info.get("GL_MAX_3D_TEXTURE_SIZE" if t.kind == "3d" else "GL_MAX_TEXTURE_SIZE")
    if limit and max(size) > limit:
        raise SceneError(
            f"target '{t.name}': size {list(size)} exceeds this driver's maximum {t.kind} texture size {limit}"
        )
    nbytes = int(math.prod(float(n) for n in size)) * FORMATS[t.format][3] * (2 if t.ping_pong else 1)
    budget = memory_budget()
    if nbytes > budget:
        raise SceneError(
            f"target '{t.name}': size {list(size)} ({t.format}) needs "
            f"{nbytes / 2**30:.1f} GiB, more than half of this machine's memory "
            f"({2 * budget / 2**30:.1f} GiB)"
        )


class Meshes:
    """The vertex and index buffers of each mesh a pass draws, by its key (the file or the built-in)."""

    def __init__(self, ctx: Any):
        self.ctx = ctx
        self.entries: dict[Any, list[Any]] = {}  # key: [vertex buffer, index buffer, triangles, digest]

    def vertex_array(self, p: PassPlan, program: Any) -> Any:
        """A vertex array of the pass's mesh for `program` (the mesh's buffers made on first use)."""
        key = p.mesh
        if key in self.entries and self.entries[key][3] != p.mesh_digest:  # the file changed since
            for buffer in self.entries.pop(key)[:2]:
                buffer.release()
        if key not in self.entries:
            assert key is not None, "a mesh pass has a mesh"
            verts, tris = mesh_for(key)
            self.entries[key] = [
                self.ctx.buffer(verts.astype("f4").tobytes()),
                self.ctx.buffer(tris.astype("u4").tobytes()),
                len(tris),
                p.mesh_digest,
            ]
        vbo, ibo, _, _ = self.entries[key]
        parts, names = [], []
        for name, count in (("in_position", 3), ("in_normal", 3), ("in_uv", 2)):
            if name in program:
                parts.append(f"{count}f")
                names.append(name)
            else:
                parts.append(f"{count * 4}x")
        return self.ctx.vertex_array(program, [(vbo, " ".join(parts), *names)], index_buffer=ibo, index_element_size=4)

    def refill(self, plan: Plan, programs: list[Any]) -> list[str]:
        """A mesh file whose content changed is read again into the same buffers (every vertex array on
        them stays valid, `programs`' draw counts follow); one that no longer loads keeps the last good
        mesh, and its error is returned."""
        errors = []
        for p in plan.passes:
            entry = self.entries.get(p.mesh)
            if entry is None or entry[3] == p.mesh_digest or p.mesh is None:
                continue
            try:
                verts, tris = mesh_for(p.mesh)
            except ShaderlabError as err:
                errors.append(str(err))
                continue
            vbo, ibo = entry[0], entry[1]
            vbo.orphan(verts.nbytes)
            vbo.write(verts.astype("f4").tobytes())
            ibo.orphan(tris.nbytes)
            ibo.write(tris.astype("u4").tobytes())
            self.entries[p.mesh] = [vbo, ibo, len(tris), p.mesh_digest]
            for prog in programs:
                if prog.mesh == p.mesh:
                    prog.vao.vertices = len(tris) * 3
        return errors

    def release(self) -> None:
        for vbo, ibo, _, _ in self.entries.values():
            vbo.release(), ibo.release()
        self.entries = {}


def memory_budget() -> int:
    """Half the physical memory: the most one target may take (llvmpipe textures live in RAM)."""
    import os

    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30
