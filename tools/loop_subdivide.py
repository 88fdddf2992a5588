"""Loop-subdivide a triangle mesh and write it for a mesh pass (paper sec. 1.1).

The paper subdivides its cloud-sea plane in Blender until it has about 100,000
polygons. This tool does the same step with Loop subdivision in numpy (each level:
every triangle becomes four, V' = V + E, F' = 4F; the tests check it against
trimesh's on closed meshes), then gives the result normals and uvs and writes an OBJ or a binary PLY that `mesh = { file = ... }`
loads. For the cloud sea itself the scenes use the core's grid generator
(`generator = "plane"`), which gives the same triangle count without a file.

    python tools/loop_subdivide.py --base plane --size 40 40 --segments 2 2 \
        --iterations 6 -o scenes/meshes/cloud_sea_loop.ply
    python tools/loop_subdivide.py my_mesh.obj --iterations 2 -o my_mesh_smooth.obj
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from shaderlab.mesh import load_mesh, plane, vertex_normals, write_obj  # noqa: E402

BASES = ("plane", "octahedron", "icosahedron", "cube")


def weld(positions: np.ndarray, faces: np.ndarray, decimals: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices at the same position, so that uv or normal seams do not split the surface
    (Loop subdivision would treat a split as a boundary and open a crack)."""
    _, first, inverse = np.unique(np.round(positions, decimals), axis=0, return_index=True, return_inverse=True)
    return positions[first], inverse.reshape(-1)[faces]


def loop_subdivide(
    positions: np.ndarray, faces: np.ndarray, iterations: int, keep_corners: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """`iterations` levels of Loop subdivision (Loop 1987, with Hoppe et al.'s boundary rules).

    Interior: edge points 3/8 (v0 + v1) + 1/8 (v2 + v3), vertices (1 - n beta) v + beta sum(neighbours)
    with Loop's beta = (5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n, the same weights as trimesh.
    Boundary: edge midpoints, vertices 3/4 v + 1/8 (b0 + b1) over the two boundary edges; with
    keep_corners, boundary vertices where the boundary turns by more than 30 degrees stay put,
    so a square plane keeps its square outline and its uvs.

    Written here rather than taken from trimesh.remesh.subdivide_loop, whose boundary rule (trimesh 5.2)
    averages every neighbour that lies on the boundary, also across interior diagonals, which bends
    the outline of a grid plane and folds triangles over at its corners.
    """
    positions = np.asarray(positions, "f8")
    faces = np.asarray(faces, "i8")
    for _ in range(max(0, iterations)):
        positions, faces = _loop_level(positions, faces, keep_corners)
    return positions, faces


def _loop_level(positions: np.ndarray, faces: np.ndarray, keep_corners: bool) -> tuple[np.ndarray, np.ndarray]:
    n_vertices = len(positions)
    # Face edges in order (a, b), (b, c), (c, a), with the corner opposite to each.
    face_edges = np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1).reshape(-1, 2)
    opposite = faces[:, [2, 0, 1]].reshape(-1)
    edges, edge_of = np.unique(np.sort(face_edges, axis=1), axis=0, return_inverse=True)
    edge_of = edge_of.reshape(-1)
    faces_per_edge = np.bincount(edge_of, minlength=len(edges))
    if faces_per_edge.max() > 2:
        raise ValueError("mesh is not manifold: an edge is shared by more than two faces")
    boundary_edge = faces_per_edge == 1

    opposite_sum = np.zeros((len(edges), 3))
    np.add.at(opposite_sum, edge_of, positions[opposite])
    ends = positions[edges[:, 0]] + positions[edges[:, 1]]
    edge_points = np.where(boundary_edge[:, None], 0.5 * ends, 0.375 * ends + 0.125 * opposite_sum)

    valence = np.bincount(edges.ravel(), minlength=n_vertices).astype("f8")
    neighbour_sum = np.zeros_like(positions)
    np.add.at(neighbour_sum, edges[:, 0], positions[edges[:, 1]])
    np.add.at(neighbour_sum, edges[:, 1], positions[edges[:, 0]])
    safe_valence = np.maximum(valence, 1.0)
    beta = (0.625 - (0.375 + 0.25 * np.cos(2.0 * np.pi / safe_valence)) ** 2) / safe_valence
    vertex_points = (1.0 - valence * beta)[:, None] * positions + beta[:, None] * neighbour_sum

    rim = edges[boundary_edge]
    if len(rim):
        rim_sum = np.zeros_like(positions)
        np.add.at(rim_sum, rim[:, 0], positions[rim[:, 1]])
        np.add.at(rim_sum, rim[:, 1], positions[rim[:, 0]])
        rim_count = np.bincount(rim.ravel(), minlength=n_vertices)
        on_rim = rim_count == 2
        smoothed = 0.75 * positions + 0.125 * rim_sum
        if keep_corners:
            mean_neighbour = rim_sum / np.maximum(rim_count, 1)[:, None]
            # A straight boundary has its vertex at the midpoint of its two rim neighbours; at a corner the
            # midpoint falls inside. Compare the offset with the neighbours' distance (sin 30 deg ~ 0.26).
            offset = np.linalg.norm(mean_neighbour - positions, axis=1)
            spread = np.zeros(n_vertices)
            np.add.at(spread, rim[:, 0], np.linalg.norm(positions[rim[:, 1]] - positions[rim[:, 0]], axis=1))
            np.add.at(spread, rim[:, 1], np.linalg.norm(positions[rim[:, 1]] - positions[rim[:, 0]], axis=1))
            corner = on_rim & (offset > 0.13 * spread)
            smoothed[corner] = positions[corner]
        vertex_points[on_rim] = smoothed[on_rim]
        # Vertices where several boundary loops meet (non-manifold fans) are kept where they are.
        pinned = rim_count > 2
        vertex_points[pinned] = positions[pinned]

    mid = (edge_of + n_vertices).reshape(-1, 3)  # edge points of (a, b), (b, c), (c, a)
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    new_faces = np.concatenate(
        [np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1), np.stack([c, ca, bc], 1), np.stack([ab, bc, ca], 1)]
    )
    return np.concatenate([vertex_points, edge_points]), new_faces


def base_mesh(name: str, size=(2.0, 2.0), segments=(1, 1)) -> tuple[np.ndarray, np.ndarray]:
    """A starting mesh: the core's plane (x-z, normal +y) or a closed solid centred on the origin."""
    if name == "plane":
        verts, tris = plane(tuple(size), tuple(segments))
        return verts[:, 0:3].astype("f8"), tris.astype("i8")
    if name == "octahedron":
        p = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], "f8")
        f = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
        return p, f
    if name == "cube":
        import trimesh

        box = trimesh.creation.box()
        return np.asarray(box.vertices, "f8"), np.asarray(box.faces, "i8")
    if name == "icosahedron":
        import trimesh

        ico = trimesh.creation.icosahedron()
        return np.asarray(ico.vertices, "f8"), np.asarray(ico.faces, "i8")
    raise ValueError(f"unknown base mesh '{name}'; expected one of: {', '.join(BASES)}")


def vertex_attributes(
    positions: np.ndarray, faces: np.ndarray, uv_mode: str, uv_bounds: tuple[np.ndarray, np.ndarray] | None = None
) -> np.ndarray:
    """Interleaved rows position (3), normal (3), uv (2) as the core's mesh loaders return them.

    uv_mode "planar": u along x, v along z over uv_bounds (the input's x-z box, so a shrunken
    boundary keeps the original uv scale); "spherical": longitude/latitude about the origin.
    """
    normals = vertex_normals(positions, faces)
    out = np.zeros((len(positions), 8), "f4")
    out[:, 0:3], out[:, 3:6] = positions, normals
    if uv_mode == "planar":
        low, high = uv_bounds if uv_bounds is not None else (positions.min(0), positions.max(0))
        extent = np.where(high - low > 0, high - low, 1.0)
        out[:, 6] = (positions[:, 0] - low[0]) / extent[0]
        out[:, 7] = (positions[:, 2] - low[2]) / extent[2]
    elif uv_mode == "spherical":
        d = positions / np.maximum(np.linalg.norm(positions, axis=1, keepdims=True), 1e-12)
        out[:, 6] = 0.5 + np.arctan2(d[:, 0], d[:, 2]) / (2 * np.pi)
        out[:, 7] = 0.5 + np.arcsin(np.clip(d[:, 1], -1, 1)) / np.pi
    return out


def write_ply(path: Path, verts: np.ndarray, tris: np.ndarray) -> None:
    """Binary little-endian PLY: x y z nx ny nz u v (float) and uchar/uint triangle lists."""
    header = (
        "\n".join(
            [
                "ply",
                "format binary_little_endian 1.0",
                "comment written by tools/loop_subdivide.py",
                f"element vertex {len(verts)}",
                *[f"property float {n}" for n in ("x", "y", "z", "nx", "ny", "nz", "u", "v")],
                f"element face {len(tris)}",
                "property list uchar uint vertex_indices",
                "end_header",
            ]
        )
        + "\n"
    )
    faces = np.zeros(len(tris), np.dtype([("count", "u1"), ("index", "<u4", (3,))]))
    faces["count"], faces["index"] = 3, tris
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(header.encode("ascii") + np.ascontiguousarray(verts, "<f4").tobytes() + faces.tobytes())
    tmp.replace(path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("input", nargs="?", help="mesh to subdivide (.obj or .ply); or use --base")
    parser.add_argument("--base", choices=BASES, help="start from a built-in mesh instead of a file")
    parser.add_argument(
        "--size",
        type=float,
        nargs=2,
        default=(2.0, 2.0),
        metavar=("X", "Z"),
        help="plane size for --base plane (world units)",
    )
    parser.add_argument(
        "--segments",
        type=int,
        nargs=2,
        default=(1, 1),
        metavar=("NX", "NZ"),
        help="plane grid for --base plane (2*NX*NZ triangles before subdivision)",
    )
    parser.add_argument("--iterations", "-n", type=int, default=1, help="levels of Loop subdivision (x4 faces each)")
    parser.add_argument(
        "--uv",
        choices=("planar", "spherical"),
        default=None,
        help="uv layout of the result (default: planar for planes and files, spherical for solids)",
    )
    parser.add_argument("-o", "--output", required=True, help="output mesh (.obj or .ply)")
    args = parser.parse_args(argv)
    if (args.input is None) == (args.base is None):
        parser.error("give either an input mesh or --base")
    if args.input is not None:
        verts, tris = load_mesh(Path(args.input))
        positions, faces = weld(verts[:, 0:3].astype("f8"), tris.astype("i8"))
        uv_mode = args.uv or "planar"
    else:
        positions, faces = base_mesh(args.base, args.size, args.segments)
        uv_mode = args.uv or ("planar" if args.base == "plane" else "spherical")
    bounds = (positions.min(0), positions.max(0))
    positions, faces = loop_subdivide(positions, faces, args.iterations)
    verts = vertex_attributes(positions, faces, uv_mode, bounds)
    out = Path(args.output)
    if out.suffix.lower() == ".ply":
        write_ply(out, verts, faces.astype("u4"))
    else:
        write_obj(out, verts, faces.astype("u4"))
    print(f"{out}: {len(verts)} vertices, {len(faces)} triangles ({args.iterations} Loop levels)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
