"""Mesh files and generated meshes as numpy arrays (no GL): the readers mesh passes use, for tools.

`load_mesh(path)` reads an OBJ or PLY file into (vertices (n, 8) float32: position, normal, uv;
triangles (m, 3) uint32) and raises `SceneError` naming the file for anything it cannot read.
`plane(size, segments)` is the grid generator of `mesh = { generator = "plane" }`;
`vertex_normals(positions, triangles)` are area-weighted normals; `write_obj` writes OBJ.
"""

from .scene.mesh import load_mesh, plane, read_obj, read_ply, vertex_normals, write_obj

__all__ = ["load_mesh", "plane", "read_obj", "read_ply", "vertex_normals", "write_obj"]
