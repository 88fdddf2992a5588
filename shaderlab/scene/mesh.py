"""Meshes for mesh passes: generators and OBJ/PLY loading, as interleaved numpy arrays.

A mesh is `(vertices, indices)`: float32 rows of position (3), normal (3), uv (2)
and uint32 triangle indices. GL buffers are made by the renderer.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import SceneError
from ..base.paths import display_path
from .model import MeshSpec

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["plane", "load_mesh", "mesh_for", "read_obj", "read_ply", "write_obj", "vertex_normals"]


def plane(size: tuple[float, float] = (2.0, 2.0), segments: tuple[int, int] = (1, 1)) -> tuple[np.ndarray, np.ndarray]:
    """A plane in x-z centred on the origin, normal +y, uv (0,0) at (-x, -z); 2*nx*nz triangles."""
    nx, nz = segments
    xs = np.linspace(-size[0] / 2, size[0] / 2, nx + 1, dtype="f4")
    zs = np.linspace(-size[1] / 2, size[1] / 2, nz + 1, dtype="f4")
    gx, gz = np.meshgrid(xs, zs)
    u, v = np.meshgrid(np.linspace(0, 1, nx + 1, dtype="f4"), np.linspace(0, 1, nz + 1, dtype="f4"))
    n = gx.size
    verts = np.zeros((n, 8), "f4")
    verts[:, 0], verts[:, 2] = gx.ravel(), gz.ravel()
    verts[:, 4] = 1.0
    verts[:, 6], verts[:, 7] = u.ravel(), v.ravel()
    i = np.arange(nz)[:, None] * (nx + 1) + np.arange(nx)[None, :]
    a, b, c, d = i, i + 1, i + nx + 1, i + nx + 2
    # counter-clockwise seen from +y
    tris = np.stack([a, c, b, b, c, d], axis=-1).reshape(-1, 3)
    return verts, tris.astype("u4")


def vertex_normals(pos: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Unit vertex normals: the sum of the adjacent faces' cross products (counter-clockwise = front)."""
    p64 = np.asarray(pos, "f8")  # float32 coordinates near their limit would overflow in the products
    face = np.cross(p64[tris[:, 1]] - p64[tris[:, 0]], p64[tris[:, 2]] - p64[tris[:, 0]])
    normals = np.zeros_like(p64)
    for k in range(3):
        np.add.at(normals, tris[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    unit: np.ndarray = (normals / np.where(length > 0, length, 1)).astype(np.asarray(pos).dtype)
    return unit


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions, normals and uvs from an OBJ; faces are fanned into triangles."""
    shown = display_path(path)
    pos: list[list[float]] = []
    nrm: list[list[float]] = []
    uvs: list[list[float]] = []
    corners: dict[tuple[int, ...], int] = {}
    verts: list[tuple[int, ...]] = []
    tris: list[list[int]] = []
    try:
        lines = path.read_text("utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise SceneError(f"{shown}: cannot read mesh: {err}") from None
    for number, line in enumerate(lines, 1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        try:
            if parts[0] == "v":
                pos.append([float(x) for x in parts[1:4]])
            elif parts[0] == "vn":
                nrm.append([float(x) for x in parts[1:4]])
            elif parts[0] == "vt":
                uvs.append([float(x) for x in parts[1:3]])
            elif parts[0] == "f":
                face = []
                for corner in parts[1:]:
                    idx = tuple((int(x) if x else 0) for x in (corner.split("/") + ["", ""])[:3])
                    if idx not in corners:
                        corners[idx] = len(verts)
                        verts.append(idx)
                    face.append(corners[idx])
                tris += [[face[0], face[k], face[k + 1]] for k in range(1, len(face) - 1)]
        except (ValueError, IndexError):
            raise SceneError(f"{shown}:{number}: malformed OBJ line '{line.strip()}'") from None
    if not tris:
        raise SceneError(f"{shown}: mesh has no faces")
    out = np.zeros((len(verts), 8), "f4")
    try:
        pos_a = np.array(pos, "f4")
        for i, (vi, ti, ni) in enumerate(verts):
            out[i, 0:3] = pos_a[vi - 1 if vi > 0 else vi]
            if ti:
                out[i, 6:8] = uvs[ti - 1 if ti > 0 else ti]
            if ni:
                out[i, 3:6] = nrm[ni - 1 if ni > 0 else ni]
    except IndexError:
        raise SceneError(f"{shown}: a face refers to a vertex that does not exist") from None
    tris_a = np.array(tris, "u4")
    if not nrm:
        out[:, 3:6] = vertex_normals(out[:, 0:3], tris_a)
    return out, tris_a


def write_obj(path: Path, verts: np.ndarray, tris: np.ndarray) -> None:
    """Write an OBJ with v, vt, vn and f (1-based, same index for all three)."""
    lines = [f"v {x:.6g} {y:.6g} {z:.6g}" for x, y, z in verts[:, 0:3]]
    lines += [f"vt {u:.6g} {v:.6g}" for u, v in verts[:, 6:8]]
    lines += [f"vn {x:.6g} {y:.6g} {z:.6g}" for x, y, z in verts[:, 3:6]]
    lines += [f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}" for a, b, c in (tris + 1)]
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n", "utf-8")
    tmp.replace(path)


def read_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """ASCII or binary little-endian PLY with x y z [nx ny nz] [u v | s t] and triangle/polygon faces."""
    shown = display_path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise SceneError(f"{shown}: cannot read mesh: {err.strerror or err}") from None
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise SceneError(f"{shown}: not a PLY file")
    header = data[:end].decode("ascii", "replace").splitlines()
    body = data[data.index(b"\n", end) + 1 :]
    fmt = next((line.split()[1] for line in header if line.startswith("format")), "ascii")
    elements: list[list[Any]] = []
    current: list[Any] | None = None
    for line in header:
        p = line.split()
        if p and p[0] == "element":
            current = [p[1], int(p[2]), []]
            elements.append(current)
        elif p and p[0] == "property" and current is not None:
            current[2].append(p[1:])
    types = {
        "char": "i1",
        "uchar": "u1",
        "short": "i2",
        "ushort": "u2",
        "int": "i4",
        "uint": "u4",
        "float": "f4",
        "double": "f8",
        "int8": "i1",
        "uint8": "u1",
        "int16": "i2",
        "uint16": "u2",
        "int32": "i4",
        "uint32": "u4",
        "float32": "f4",
        "float64": "f8",
    }
    verts: np.ndarray | None = None
    tris: np.ndarray | None = None
    offset = 0
    tokens: list[str] = body.decode("ascii", "replace").split() if fmt == "ascii" else []
    for name, count, props in elements:
        if name == "vertex":
            names = [p[-1] for p in props]
            if fmt == "ascii":
                arr = np.array(tokens[offset : offset + count * len(props)], "f8").reshape(count, len(props))
                offset += count * len(props)
            else:
                dt = np.dtype([(p[-1], "<" + types[p[0]]) for p in props])
                rec = np.frombuffer(body, dt, count, offset)
                offset += dt.itemsize * count
                arr = np.stack([rec[n].astype("f8") for n in names], axis=1)
            col = {n: arr[:, i] for i, n in enumerate(names)}
            verts = np.zeros((count, 8), "f4")
            for j, key in enumerate(("x", "y", "z", "nx", "ny", "nz")):
                if key in col:
                    verts[:, j] = col[key]
            for j, keys in ((6, ("u", "s", "texture_u")), (7, ("v", "t", "texture_v"))):
                for key in keys:
                    if key in col:
                        verts[:, j] = col[key]
            has_normals = "nx" in col
        elif name == "face":
            faces = []
            if fmt == "ascii":
                for _ in range(count):
                    k = int(tokens[offset])
                    faces.append([int(x) for x in tokens[offset + 1 : offset + 1 + k]])
                    offset += 1 + k
            else:
                ct, it = types[props[0][1]], types[props[0][2]]
                for _ in range(count):
                    k = int(np.frombuffer(body, "<" + ct, 1, offset)[0])
                    offset += np.dtype(ct).itemsize
                    faces.append(np.frombuffer(body, "<" + it, k, offset).tolist())
                    offset += np.dtype(it).itemsize * k
            tris = np.array([[f[0], f[i], f[i + 1]] for f in faces for i in range(1, len(f) - 1)], "u4")
    if verts is None or tris is None or not len(tris):
        raise SceneError(f"{shown}: PLY needs vertex and face elements")
    if not has_normals:
        verts[:, 3:6] = vertex_normals(verts[:, 0:3], tris)
    return verts, tris


def load_mesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An OBJ or PLY file as (vertices, triangles); anything it cannot use is a SceneError naming the file."""
    path = Path(path)
    kind = "PLY" if path.suffix.lower() == ".ply" else "OBJ"
    try:
        verts, tris = read_ply(path) if kind == "PLY" else read_obj(path)
    except SceneError:
        raise
    except OSError as err:
        raise SceneError(f"{display_path(path)}: cannot read mesh: {err.strerror or err}") from None
    except (ValueError, IndexError, KeyError, TypeError, OverflowError, MemoryError) as err:
        # truncated or garbage files: a count larger than the data, a bad number, a missing element
        raise SceneError(f"{display_path(path)}: malformed {kind} file ({type(err).__name__}: {err})") from None
    if len(tris) == 0 or len(verts) == 0:
        raise SceneError(f"{display_path(path)}: mesh has no faces")
    if int(tris.max()) >= len(verts):
        raise SceneError(
            f"{display_path(path)}: a face refers to vertex {int(tris.max())}, but the mesh has {len(verts)} vertices"
        )
    if not np.all(np.isfinite(verts)):
        raise SceneError(f"{display_path(path)}: mesh has NaN or infinite coordinates")
    return verts, tris


def mesh_for(spec: MeshSpec) -> tuple[np.ndarray, np.ndarray]:
    if spec.file is not None:
        return load_mesh(spec.file)
    return plane(spec.size, spec.segments)
