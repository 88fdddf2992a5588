"""Cube maps: faces from six images or one cross-layout image, and the GLSL of a cube *buffer* pass.

Faces are in GL order +x, -x, +y, -y, +z, -z, each with the standard skybox
orientation (GL's cube-map table: the top row of a face image is row 0 of
the face). A horizontal cross is 4x3 faces:

        +y
    -x  +z  +x  -z
        -y

and a vertical cross 3x4 puts -z under -y, turned by 180 degrees. No GL
here: the renderer uploads the arrays these functions return.

A pass that writes a cube target runs Shadertoy's
`mainCubemap(out vec4 fragColor, in vec2 fragCoord, in vec3 rayOri, in vec3 rayDir)`
once per texel of all six faces (drawn stacked in one n x 6n image, then
copied into the faces).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, cast

from ..base.errors import SceneError
from ..base.paths import display_path
from .model import Target
from .textures import load_texture

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["load_cube_faces", "CUBE_EPILOG"]

# direction of face texel (sc, tc) in [-1, 1]^2, from GL's cube-map selection table
_FACE_DIRECTIONS = (
    "vec3(1.0, -tc, -sc)",
    "vec3(-1.0, -tc, sc)",
    "vec3(sc, 1.0, tc)",
    "vec3(sc, -1.0, -tc)",
    "vec3(sc, -tc, 1.0)",
    "vec3(-sc, -tc, -1.0)",
)

CUBE_EPILOG = (
    """void main() {
    float n = iResolution.x;
    int face = int(gl_FragCoord.y / n);
    vec2 fragCoord = vec2(gl_FragCoord.x, gl_FragCoord.y - float(face) * n);
    vec2 st = fragCoord / n * 2.0 - 1.0;
    float sc = st.x, tc = st.y;
    vec3 dir = face == 0 ? %s : face == 1 ? %s : face == 2 ? %s : face == 3 ? %s : face == 4 ? %s : %s;
    fragColor = vec4(0.0);
    mainCubemap(fragColor, fragCoord, vec3(0.0), normalize(dir));
}"""
    % _FACE_DIRECTIONS
)


def load_cube_faces(target: Target) -> list[np.ndarray]:
    """Six (n, n, c) arrays, row 0 = top of each face image, for a cube target with `files` or a cross `file`."""
    flat = replace(target, kind="2d", size=None, scale=None, vflip=False, files=None)
    if target.files is not None:
        faces = [load_texture(path, flat) for path in target.files]
        shapes = {f.shape for f in faces}
        if len(shapes) != 1 or faces[0].shape[0] != faces[0].shape[1]:
            sizes = ", ".join(
                f"{display_path(p)} {f.shape[1]}x{f.shape[0]}" for p, f in zip(target.files, faces, strict=True)
            )
            raise SceneError(f"target '{target.name}': cube faces must be square and all the same size; found {sizes}")
    else:
        cross_file = cast(Path, target.file)  # a cube target without `files` has a `file`
        image = load_texture(cross_file, flat)
        h, w = image.shape[:2]
        where = f"{display_path(cross_file)} (target '{target.name}')"
        if w * 3 == h * 4 and w % 4 == 0:
            n = w // 4
            cells = {0: (1, 2), 1: (1, 0), 2: (0, 1), 3: (2, 1), 4: (1, 1), 5: (1, 3)}
            faces = [image[r * n : (r + 1) * n, c * n : (c + 1) * n] for r, c in (cells[i] for i in range(6))]
        elif w * 4 == h * 3 and w % 3 == 0:
            n = w // 3
            cells = {0: (1, 2), 1: (1, 0), 2: (0, 1), 3: (2, 1), 4: (1, 1)}
            faces = [image[r * n : (r + 1) * n, c * n : (c + 1) * n] for r, c in (cells[i] for i in range(5))]
            faces.append(image[3 * n : 4 * n, n : 2 * n][::-1, ::-1])
        else:
            raise SceneError(
                f"{where}: a cube map from one image must be a 4x3 (horizontal) or 3x4 "
                f"(vertical) cross of square faces; found {w}x{h}"
            )
    n = faces[0].shape[0]
    if target.size is not None and target.size[0] != n:
        raise SceneError(f"target '{target.name}': faces are {n}x{n} but the target declares size {list(target.size)}")
    return [np.ascontiguousarray(f) for f in faces]
