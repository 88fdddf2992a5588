"""Property-based: random scene documents either load or raise SceneError, never anything else."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shaderlab.base.errors import SceneError
from shaderlab.scene.loaders import load_scene
from shaderlab.scene.model import FORMATS, PASS_KINDS, Scene
from shaderlab.scene.toml import _parse

FOLDER = Path(tempfile.mkdtemp(prefix="shaderlab-fuzz-"))
(FOLDER / "p.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(1.0); }\n")
(FOLDER / "d.npy").write_bytes(b"")

scalars = st.one_of(
    st.booleans(),
    st.integers(-5, 70000),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.sampled_from(["p.glsl", "d.npy", "t", "screen", "3d", "2d", "rgba8", "once", *PASS_KINDS, *FORMATS]),
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
    max_leaves=8,
)
names = st.sampled_from(["t", "u", "screen", "vol", "k"])


def table(fields: dict):
    return st.fixed_dictionaries({}, optional=fields)


def mostly(valid, weight: int = 12):
    """Valid-looking values most of the time, anything now and then (so validation runs deep)."""
    return st.integers(0, weight).flatmap(lambda i: values if i == 0 else valid)


target = st.fixed_dictionaries(
    {"name": mostly(names, 8)},
    optional={
        "kind": mostly(st.sampled_from(["2d", "3d", "4d"])),
        "size": mostly(st.lists(st.integers(-1, 9), min_size=2, max_size=3)),
        "scale": values,
        "format": mostly(st.sampled_from(list(FORMATS))),
        "filter": values,
        "wrap": values,
        "ping_pong": mostly(st.booleans()),
        "file": st.sampled_from(["d.npy", "x.png"]) | values,
    },
)
pass_ = st.fixed_dictionaries(
    {"kind": mostly(st.sampled_from(PASS_KINDS), 8)},
    optional={
        "program": mostly(st.just("p.glsl"), 6),
        "vertex": mostly(st.just("p.glsl")),
        "fragment": mostly(st.just("p.glsl")),
        "reads": mostly(st.lists(names, max_size=3) | st.dictionaries(names, names, max_size=2)),
        "writes": mostly(names | st.lists(names, max_size=2)),
        "when": mostly(st.sampled_from(["once", "every-frame"])),
        "defines": values,
        "mesh": table({"generator": st.just("plane") | values, "size": values, "segments": values, "file": values})
        | values,
        "clear": values,
        "depth": values,
        "cull": values,
    },
)
param = table(
    {
        "default": mostly(st.floats(-2, 2) | st.booleans() | st.lists(st.floats(0, 1), min_size=3, max_size=3)),
        "range": st.lists(st.floats(-2, 2), max_size=3) | values,
        "doc": values,
        "type": st.sampled_from(["float", "int", "bool", "vec3", "color"]) | values,
    }
)
document = table(
    {
        "title": mostly(st.text(max_size=5)),
        "description": mostly(st.text(max_size=5)),
        "size": mostly(st.lists(st.integers(-2, 5000), min_size=2, max_size=2)),
        "frames": mostly(st.integers(1, 4)),
        "fps": mostly(st.floats(1, 120)),
        "camera": table(
            {
                "position": values,
                "target": values,
                "fov": values,
                "near": values,
                "far": values,
                "keyframes": st.lists(table({"time": values, "position": values, "target": values}), max_size=3),
            }
        )
        | values,
        "params": st.dictionaries(st.sampled_from(["k", "seed", "iTime", "bad name", "g"]), param, max_size=3) | values,
        "presets": st.dictionaries(
            st.text(max_size=4), st.dictionaries(st.sampled_from(["k", "g", "x"]), values, max_size=2), max_size=2
        )
        | values,
        "targets": mostly(st.lists(target, max_size=3)),
        "passes": mostly(st.lists(pass_, min_size=1, max_size=3), 6),
    }
)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(document)
def test_random_documents_load_or_raise_scene_error(doc):
    try:
        scene = _parse(doc, FOLDER / "fuzz.toml", "fuzz.toml", ())
    except SceneError as err:
        assert str(err).startswith("fuzz.toml")
    else:
        assert isinstance(scene, Scene) and scene.passes


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=200) | st.text(max_size=200).map(lambda s: s.encode("utf-8")))
def test_random_bytes_load_or_raise_scene_error(data):
    path = FOLDER / "raw.toml"
    path.write_bytes(data)
    try:
        load_scene(path)
    except SceneError:
        pass


BASE = {
    "title": "t",
    "size": [16, 8],
    "frames": 2,
    "camera": {
        "position": [0, 1, 3],
        "target": [0, 0, 0],
        "fov": 40,
        "keyframes": [
            {"time": 0, "position": [0, 1, 3], "target": [0, 0, 0]},
            {"time": 1, "position": [1, 1, 3], "target": [0, 0, 0]},
        ],
    },
    "params": {
        "k": {"default": 0.5, "range": [0, 1], "doc": "d"},
        "sun": {"default": [0, 1, 0]},
        "n": {"default": 2, "type": "int"},
    },
    "presets": {"p": {"k": 0.25, "n": 1}},
    "targets": [
        {"name": "t", "format": "rgba16f", "ping_pong": True, "scale": 0.5},
        {"name": "vol", "kind": "3d", "size": [4, 4, 4], "format": "r32f"},
    ],
    "passes": [
        {"kind": "compute", "program": "p.glsl", "writes": "vol", "when": "once"},
        {"kind": "fullscreen", "program": "p.glsl", "reads": ["t", "vol"], "writes": "t"},
        {
            "kind": "mesh",
            "vertex": "p.glsl",
            "fragment": "p.glsl",
            "reads": {"src": "t"},
            "mesh": {"generator": "plane", "size": [2, 2], "segments": [4, 4]},
            "clear": False,
        },
    ],
}
DELETE = object()


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


def test_base_document_is_valid():
    scene = _parse(BASE, FOLDER / "fuzz.toml", "fuzz.toml", ())
    assert [p.kind for p in scene.passes] == ["compute", "fullscreen", "mesh"]


@settings(max_examples=400, deadline=None)
@given(st.data())
def test_one_mutation_of_a_valid_scene_loads_or_raises_scene_error(data):
    import copy

    doc = copy.deepcopy(BASE)
    path = data.draw(st.sampled_from([p for p in _paths(doc) if p]))
    value = data.draw(values | st.just(DELETE))
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    if value is DELETE:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    try:
        scene = _parse(doc, FOLDER / "fuzz.toml", "fuzz.toml", ())
    except SceneError as err:
        assert str(err).startswith("fuzz.toml")
    else:
        assert isinstance(scene, Scene)
