"""Every reader of a user file (scene TOML, GLSL, PNG, .npy, OBJ, PLY) given random bytes, or a valid
file cut short: it returns a value or raises ShaderlabError naming the file, never anything else;
and the same files swapped in under a running lab never end it (the last good state stays)."""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import shaderlab
from shaderlab.scene.model import Target
from shaderlab.scene.textures import load_texture

FOLDER = Path(tempfile.mkdtemp(prefix="shaderlab-files-"))
CORE = Path(__file__).resolve().parent.parent / "scenes" / "core"


def _png() -> bytes:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.arange(4 * 4 * 4, dtype="u1").reshape(4, 4, 4), "RGBA").save(buffer, format="PNG")
    return buffer.getvalue()


def _npy() -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.linspace(0, 1, 4 * 4 * 4, dtype="f4").reshape(4, 4, 4))
    return buffer.getvalue()


def _ply() -> bytes:
    header = (
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
    verts = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1]], "<f4").tobytes()
    return header.encode() + verts + bytes([3]) + np.array([0, 2, 1], "<i4").tobytes()


VALID = {
    "mesh.obj": b"v 0 0 0\nv 1 0 0\nv 0 0 1\nvt 0 0\nvn 0 1 0\nf 1/1/1 3/1/1 2/1/1\n",
    "mesh.ply": _ply(),
    "image.png": _png(),
    "array.npy": _npy(),
    "shader.glsl": b"void mainImage(out vec4 c, in vec2 p) { c = vec4(p, 0.0, 1.0); }\n",
    "scene.toml": b'size = [4, 4]\n[params.k]\ndefault = 0.5\n[[passes]]\nkind = "fullscreen"\nprogram = "shader.glsl"\n',
}


def read(name: str, data: bytes) -> None:
    """Run the reader of `name`'s kind on `data`."""
    path = FOLDER / name
    path.write_bytes(data)
    if name.endswith((".obj", ".ply")):
        shaderlab.mesh.load_mesh(path)
    elif name.endswith((".png", ".npy")):
        load_texture(path, Target("t", format="rgba32f" if name.endswith(".npy") else "rgba8"))
    elif name.endswith(".glsl"):
        (FOLDER / "shader.glsl").write_bytes(data)
        shaderlab.plan(shaderlab.load_scene(path), (4, 4))  # expands and assembles; errors land in the plan
    else:
        (FOLDER / "shader.glsl").write_bytes(VALID["shader.glsl"])
        shaderlab.load_scene(path)


@pytest.mark.parametrize("name", sorted(VALID))
def test_valid_files_read(name):
    read(name, VALID[name])


@pytest.mark.parametrize("name", sorted(VALID))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_and_truncated_bytes_raise_only_shaderlab_errors(name, data):
    valid = VALID[name]
    choice = data.draw(st.sampled_from(["truncated", "random", "flipped"]))
    if choice == "truncated":
        blob = valid[: data.draw(st.integers(0, len(valid) - 1))]
    elif choice == "random":
        blob = data.draw(st.binary(max_size=300))
    else:
        at = data.draw(st.integers(0, len(valid) - 1))
        blob = valid[:at] + bytes([valid[at] ^ data.draw(st.integers(1, 255))]) + valid[at + 1 :]
    try:
        read(name, blob)
    except shaderlab.ShaderlabError as err:
        assert name.split(".")[0] in str(err) or "<" in str(err) or "shader" in str(err), str(err)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(["mesh.obj", "image.png"]), data=st.data())
def test_garbage_swapped_in_mid_session_keeps_the_lab_running(ctx, tmp_path_factory, kind, data):
    folder = tmp_path_factory.mktemp("swap")
    for name in ("mesh.vert.glsl", "mesh.frag.glsl", "gradient.glsl"):
        (folder / name).write_text((CORE / name).read_text())
    (folder / "mesh.obj").write_bytes(VALID["mesh.obj"])
    (folder / "image.png").write_bytes(VALID["image.png"])
    (folder / "show.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = texture(image, p / 8.0); }\n")
    (folder / "scene.toml").write_text(
        'size = [8, 8]\n[camera]\nposition = [0, 3, 0.01]\n[[targets]]\nname = "image"\nfile = "image.png"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.glsl"\nreads = ["image"]\n'
        '[[passes]]\nkind = "mesh"\nvertex = "mesh.vert.glsl"\nfragment = "mesh.frag.glsl"\n'
        'mesh = { file = "mesh.obj" }\nclear = false\n'
    )
    with shaderlab.open(folder / "scene.toml", ctx=ctx, strict=False, log=lambda m: None) as lab:
        good = lab.step().read().copy()
        valid = VALID[kind]
        blob = data.draw(
            st.one_of(st.binary(min_size=1, max_size=200), st.integers(1, len(valid) - 1).map(lambda n: valid[:n]))
        )
        (folder / kind).write_bytes(blob)
        lab.poll()
        after = lab.step().read()
        if lab.errors:  # the file did not load: the last good contents are still drawn
            assert np.array_equal(after, good) and any(kind in e for e in lab.errors)
        (folder / kind).write_bytes(valid)
        lab.poll()
        assert lab.errors == [] and np.array_equal(lab.step().read(), good)
