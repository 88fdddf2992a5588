"""Polygon cloud sea (paper sec. 1): mesh counts, Loop subdivision, Unity gradient noise against
numpy, relief parallax mapping against the analytic offset, the camera path, reference images."""

from __future__ import annotations

import importlib.util
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from imaging import assert_image_reasonable, assert_matches_reference, render

ROOT = Path(__file__).resolve().parent.parent.parent
SCENES = ROOT / "scenes"
TEST_SCENES = Path(__file__).resolve().parent.parent / "scenes" / "cloudsea"


def _tool():
    spec = importlib.util.spec_from_file_location("loop_subdivide", ROOT / "tools" / "loop_subdivide.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("loop_subdivide", module)
    spec.loader.exec_module(module)
    return module


def _gl_rows(image: np.ndarray) -> np.ndarray:
    """Renderer.read gives row 0 at the top; index [y, x] with y = gl_FragCoord.y - 0.5 instead."""
    return image[::-1]


# --------------------------------------------------------------------------- mesh


@pytest.mark.parametrize("scene", ["cloud_sea", "cloud_sea_flat", "cloud_sea_landscape"])
def test_sea_plane_has_at_least_100k_triangles(scene):
    from shaderlab import load_scene
    from shaderlab.mesh import plane

    doc = tomllib.loads((SCENES / f"{scene}.toml").read_text())
    while "passes" not in doc:  # an extending scene inherits its passes: read the base file itself
        doc = tomllib.loads((SCENES / f"{doc['extends']}.toml").read_text())
    sea = next(p for p in doc["passes"] if p.get("vertex", "").endswith("sea.vert.glsl"))
    nx, nz = sea["mesh"]["segments"]
    assert 2 * nx * nz >= 100_000
    loaded = next(
        p
        for p in load_scene(SCENES / f"{scene}.toml").passes
        if getattr(p, "vertex", None) and p.vertex.name == "sea.vert.glsl"
    )
    verts, tris = plane(loaded.mesh.size, loaded.mesh.segments)
    assert len(tris) == 2 * nx * nz
    assert len(verts) == (nx + 1) * (nz + 1)


def _edge_faces(faces: np.ndarray) -> dict[tuple[int, int], int]:
    counts: dict[tuple[int, int], int] = {}
    for a, b, c in faces.tolist():
        for e in ((a, b), (b, c), (c, a)):
            key = (min(e), max(e))
            counts[key] = counts.get(key, 0) + 1
    return counts


@pytest.mark.parametrize(
    "base, v0, e0, f0", [("octahedron", 6, 12, 8), ("icosahedron", 12, 30, 20), ("cube", 8, 18, 12)]
)
def test_loop_subdivision_counts_and_closed_surface(base, v0, e0, f0):
    tool = _tool()
    positions, faces = tool.base_mesh(base)
    assert (len(positions), len(faces)) == (v0, f0)
    v, e, f = v0, e0, f0
    for level in (1, 2, 3):
        v, e, f = v + e, 2 * e + 3 * f, 4 * f  # each edge splits in two, each face adds three inner edges
        new_positions, new_faces = tool.loop_subdivide(positions, faces, level)
        assert (len(new_positions), len(new_faces)) == (v, f)
        edges = _edge_faces(new_faces)
        assert len(edges) == e
        assert set(edges.values()) == {2}, "every edge must be shared by exactly two faces"
        assert len(new_positions) - len(edges) + len(new_faces) == 2, "Euler characteristic of a sphere"
        directed = {(a, b) for tri in new_faces.tolist() for a, b in zip(tri, tri[1:] + tri[:1], strict=False)}
        assert len(directed) == 3 * len(new_faces), "orientation must stay consistent"
        assert np.all(np.isfinite(new_positions))


@pytest.mark.parametrize("base", ["octahedron", "icosahedron", "cube"])
def test_loop_subdivision_matches_trimesh_on_closed_meshes(base):
    """trimesh is an independent implementation of the same interior rules."""
    trimesh = pytest.importorskip("trimesh")
    tool = _tool()
    positions, faces = tool.base_mesh(base)
    ours, _ = tool.loop_subdivide(positions, faces, 2)
    theirs, _ = trimesh.remesh.subdivide_loop(positions, faces, 2)

    def ordered(p):
        return p[np.lexsort(np.round(p, 9).T)]

    np.testing.assert_allclose(ordered(ours), ordered(np.asarray(theirs)), atol=1e-12)


def test_loop_subdivision_keeps_a_square_plane_flat_and_square():
    tool = _tool()
    positions, faces = tool.base_mesh("plane", (4.0, 2.0), (3, 2))
    new_positions, new_faces = tool.loop_subdivide(positions, faces, 3)
    assert len(new_faces) == 2 * 3 * 2 * 4**3
    assert np.all(new_positions[:, 1] == 0.0)
    np.testing.assert_allclose(new_positions.min(0), [-2.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(new_positions.max(0), [2.0, 0.0, 1.0], atol=1e-12)
    for corner in ([-2, -1], [2, -1], [-2, 1], [2, 1]):
        assert np.min(np.linalg.norm(new_positions[:, [0, 2]] - corner, axis=1)) < 1e-12
    p = new_positions
    normal_y = np.cross(p[new_faces[:, 1]] - p[new_faces[:, 0]], p[new_faces[:, 2]] - p[new_faces[:, 0]])[:, 1]
    assert np.all(normal_y > 0), "no triangle may fold over"
    assert abs(normal_y.sum() / 2 - 8.0) < 1e-9, "the triangles tile the 4 x 2 square exactly"


def test_tool_writes_a_mesh_the_core_loads(tmp_path):
    from shaderlab.mesh import load_mesh

    tool = _tool()
    for name in ("octa.obj", "octa.ply"):
        out = tmp_path / name
        assert tool.main(["--base", "octahedron", "--iterations", "2", "-o", str(out)]) == 0
        verts, tris = load_mesh(out)
        assert len(tris) == 8 * 16
        assert len(np.unique(verts[:, 0:3].round(5), axis=0)) == 6 + 12 + 48  # V2 = V1 + E1, V1 = 6 + 12, E1 = 48
        # Normals of a convex solid about the origin point outward.
        assert np.all(np.einsum("ij,ij->i", verts[:, 0:3], verts[:, 3:6]) > 0)


def test_shipped_loop_plane_file():
    """scenes/meshes/cloud_sea_loop.ply: a 2 x 2 grid (9 vertices, 16 edges, 8 faces) after 6 levels."""
    from shaderlab.mesh import load_mesh

    path = SCENES / "meshes" / "cloud_sea_loop.ply"
    assert path.stat().st_size < 2 * 2**20
    verts, tris = load_mesh(path)
    v, e, f = 9, 16, 8
    for _ in range(6):
        v, e, f = v + e, 2 * e + 3 * f, 4 * f
    assert (len(verts), len(tris)) == (v, f)
    np.testing.assert_allclose(verts[:, 6:8].min(0), [0, 0], atol=1e-6)
    np.testing.assert_allclose(verts[:, 6:8].max(0), [1, 1], atol=1e-6)
    # Planar uv: u = (x + 20) / 40, v = (z + 20) / 40 for the 40 x 40 plane.
    np.testing.assert_allclose(verts[:, 6], (verts[:, 0] + 20) / 40, atol=1e-5)
    np.testing.assert_allclose(verts[:, 7], (verts[:, 2] + 20) / 40, atol=1e-5)


def test_loop_plane_file_renders_like_the_grid(ctx, tmp_path):
    """The cloud sea on the tool's mesh: without vertex displacement both meshes are the same flat
    plane with the same uvs, so the images agree up to rasterisation."""
    text = (SCENES / "cloud_sea.toml").read_text()
    grid = 'mesh = { generator = "plane", size = [40.0, 40.0], segments = [224, 224] }'
    assert grid in text
    mesh_file = (SCENES / "meshes" / "cloud_sea_loop.ply").as_posix()
    scene = tmp_path / "loop_sea.toml"
    scene.write_text(text.replace(grid, f'mesh = {{ file = "{mesh_file}" }}'))
    sets = {"wave_height": "0.0"}
    from_file = render(ctx, scene, size=(96, 54), sets=sets).read("screen")
    from_grid = render(ctx, "cloud_sea", size=(96, 54), sets=sets).read("screen")
    assert_image_reasonable(from_file)
    diff = np.abs(from_file[..., :3].astype(int) - from_grid[..., :3].astype(int))
    assert diff.mean() < 0.5 and diff.max() <= 24


# --------------------------------------------------------------------------- gradient noise


def _frac(x):
    return x - np.floor(x)


def unity_dir(p: np.ndarray) -> np.ndarray:
    """unity_gradientNoise_dir, HLSL % as np.fmod."""
    p = np.fmod(p, 289.0)
    x = np.fmod((34.0 * p[..., 0] + 1.0) * p[..., 0], 289.0) + p[..., 1]
    x = np.fmod((34.0 * x + 1.0) * x, 289.0)
    x = _frac(x / 41.0) * 2.0 - 1.0
    g = np.stack([x - np.floor(x + 0.5), np.abs(x) - 0.5], axis=-1)
    return g / np.linalg.norm(g, axis=-1, keepdims=True)


def unity_noise(p: np.ndarray) -> np.ndarray:
    ip, fp = np.floor(p), _frac(p)

    def corner(dx, dy):
        o = np.array([dx, dy], "f8")
        return np.sum(unity_dir(ip + o) * (fp - o), axis=-1)

    d00, d01, d10, d11 = corner(0, 0), corner(0, 1), corner(1, 0), corner(1, 1)
    fp = fp * fp * fp * (fp * (fp * 6.0 - 15.0) + 10.0)
    lerp = lambda a, b, t: a + (b - a) * t  # noqa: E731
    return lerp(lerp(d00, d01, fp[..., 1]), lerp(d10, d11, fp[..., 1]), fp[..., 0])


def unity_node(uv, scale):
    return unity_noise(uv * scale) + 0.5


def unity_octaves(uv, scale, octaves, lacunarity, gain, drift):
    """The layering documented in glsl/lib/gradient_noise.glsl."""
    total, weight_sum, weight, frequency = 0.0, 0.0, 1.0, scale
    for o in range(octaves):
        shift = o * np.array([17.31, 5.79])
        total = total + weight * unity_node(uv + np.asarray(drift) * (1 + 0.5 * o) + shift / frequency, frequency)
        weight_sum += weight
        weight *= gain
        frequency *= lacunarity
    return total / weight_sum


def test_unity_dir_matches_the_documented_hash_by_hand():
    """Two lattice points worked by hand from the node's formula."""
    # p = (0, 0): x = 0 -> 0 -> frac(0) * 2 - 1 = -1 -> (-1 - floor(-0.5), 1 - 0.5) = (0, 0.5) -> (0, 1)
    np.testing.assert_allclose(unity_dir(np.array([0.0, 0.0])), [0.0, 1.0])
    # p = (1, 0): x = 35 % 289 = 35 -> 35 * 1191 = 41685 % 289 = 69 -> frac(69/41) * 2 - 1 = 15/41
    x = 2 * (69 / 41 - 1) - 1
    g = np.array([x - np.floor(x + 0.5), abs(x) - 0.5])
    np.testing.assert_allclose(unity_dir(np.array([1.0, 0.0])), g / np.linalg.norm(g))


@pytest.mark.parametrize("origin", ["0,0", "-301.25,417.5", "5000.5,-2890.125"])
def test_gradient_noise_glsl_equals_numpy(ctx, origin):
    """Tolerances: the lattice gradient (a) must match to 1e-6 (its hash is exact integer arithmetic);
    noise values to 2e-5 (float32 vs float64 arithmetic on values of order 1)."""
    spacing = 95 / 256
    r = render(ctx, TEST_SCENES / "noise_grid.toml", sets={"origin": origin, "spacing": str(spacing)})
    values = _gl_rows(r.read("values", "float32")).astype("f8")
    h, w = values.shape[:2]
    ox, oy = (float(c) for c in origin.split(","))
    y, x = np.mgrid[0:h, 0:w] + 0.5
    p = np.stack([(x - 32) * spacing + ox, (y - 32) * spacing + oy], axis=-1)
    np.testing.assert_allclose(values[..., 3], unity_dir(np.floor(p))[..., 0], atol=1e-6)
    np.testing.assert_allclose(values[..., 0], unity_noise(p), atol=2e-5)
    np.testing.assert_allclose(values[..., 1], unity_node(p / 3.0, 3.0), atol=2e-5)
    np.testing.assert_allclose(values[..., 2], unity_octaves(p / 20.0, 4.0, 5, 2.0, 0.5, (0.25, -0.125)), atol=5e-5)
    assert values[..., 0].std() > 0.1, "the grid must cover varied noise"


def test_height_map_pass_equals_numpy(ctx):
    """The cloud_sea compute pass: h = clamp(0.5 + amplitude * (octaves(uv) - 0.5)) at texel centres,
    drift = time * wind_speed * normalize(wind_dir). Tolerance 5e-5."""
    doc = tomllib.loads((SCENES / "cloud_sea.toml").read_text())
    params = {k: v["default"] for k, v in doc["params"].items()}
    time = 7.5
    r = render(ctx, "cloud_sea", size=(32, 18), time=time)
    height = _gl_rows(r.read("height", "float32"))[..., 0].astype("f8")
    n = height.shape[0]
    y, x = np.mgrid[0:n, 0:n] + 0.5
    uv = np.stack([x / n, y / n], axis=-1)
    wind = np.array(params["wind_dir"], "f8")
    drift = time * params["wind_speed"] * wind / np.linalg.norm(wind)
    noise = unity_octaves(uv, params["noise_scale"], params["noise_octaves"], 2.0, params["noise_gain"], drift)
    expected = np.clip(0.5 + params["amplitude"] * (noise - 0.5), 0.0, 1.0)
    np.testing.assert_allclose(height, expected, atol=5e-5)


# --------------------------------------------------------------------------- relief parallax mapping


@pytest.mark.parametrize("scene", ["cloud_sea", "cloud_sea_landscape"])
def test_flat_height_map_rpm_equals_rpm_off(ctx, scene):
    """amplitude = 0 makes the height map a constant 0.5 (a flat relief at half depth): the search finds
    an offset, but every texel it reads is the same, so the image must equal the one without RPM."""
    sets = {"amplitude": "0.0", "self_shadow": "true"}
    with_rpm = render(ctx, scene, size=(96, 54), sets={**sets, "rpm": "true"}, time=3.0).read("screen")
    without = render(ctx, scene, size=(96, 54), sets={**sets, "rpm": "false"}, time=3.0).read("screen")
    assert_image_reasonable(with_rpm)
    assert np.abs(with_rpm.astype(int) - without.astype(int)).max() <= 1


def test_flat_scene_is_cloud_sea_without_rpm(ctx):
    flat = render(ctx, "cloud_sea_flat", size=(96, 54)).read("screen")
    off = render(ctx, "cloud_sea", size=(96, 54), sets={"rpm": "false"}).read("screen")
    assert np.array_equal(flat, off)


@pytest.mark.parametrize("height, refine", [(0.5, 6), (0.3, 6), (0.77, 10), (1.0, 4), (0.0, 6)])
def test_constant_depth_offset_equals_analytic_parallax(ctx, height, refine):
    """A ray entering along -V meets the plane at depth d = (1 - h) * depth_uv after moving
    -V.xy / V.z * d in uv. Linear search plus `refine` halvings leaves the depth within
    1 / (steps * 2^(refine + 1)) of a layer (steps >= min_steps), which bounds the tolerance."""
    depth_uv, min_steps, max_steps = 0.08, 8, 32
    sets = {
        "test_height": str(height),
        "depth_uv": str(depth_uv),
        "min_steps": str(min_steps),
        "max_steps": str(max_steps),
        "refine_steps": str(refine),
    }
    r = render(ctx, TEST_SCENES / "relief_offset.toml", sets=sets)
    out = _gl_rows(r.read("offset", "float32")).astype("f8")
    h, w = out.shape[:2]
    y, x = np.mgrid[0:h, 0:w] + 0.5
    vxy = np.stack([(x / w * 2 - 1) * 0.65, (y / h * 2 - 1) * 0.65], axis=-1)
    vz = np.sqrt(1 - np.sum(vxy**2, axis=-1))
    depth = 1.0 - height
    expected = -vxy / vz[..., None] * depth * depth_uv
    depth_error = 1.0 / (min_steps * 2 ** (refine + 1))
    tolerance = np.linalg.norm(vxy, axis=-1) / vz * depth_error * depth_uv + 1e-6
    error = np.linalg.norm(out[..., 0:2] - expected, axis=-1)
    assert np.all(error <= tolerance), f"largest error {error.max():.3g}"
    assert np.all(np.abs(out[..., 2] - depth) <= depth_error + 1e-6)
    # A flat relief casts no shadow on itself.
    np.testing.assert_array_equal(out[..., 3], 1.0)


def test_linear_steps_follow_the_view_angle(ctx):
    """With no refinement the hit depth is the middle of the layer that holds the relief depth d:
    (ceil(d n) - 0.5) / n, with n = round(mix(max_steps, min_steps, V.z)) layers.
    d = 0.413 is on no layer boundary for n in 4..40."""
    min_steps, max_steps, depth = 4, 40, 0.413
    sets = {
        "test_height": str(1 - depth),
        "min_steps": str(min_steps),
        "max_steps": str(max_steps),
        "refine_steps": "0",
    }
    out = _gl_rows(render(ctx, TEST_SCENES / "relief_offset.toml", sets=sets).read("offset", "float32"))
    h, w = out.shape[:2]
    y, x = np.mgrid[0:h, 0:w] + 0.5
    vxy = np.stack([(x / w * 2 - 1) * 0.65, (y / h * 2 - 1) * 0.65], axis=-1)
    vz = np.sqrt(1 - np.sum(vxy**2, axis=-1))
    n = np.floor(max_steps + (min_steps - max_steps) * vz + 0.5)
    expected = (np.ceil(depth * n) - 0.5) / n
    # n can differ by one where mix() lands within float rounding of a half; allow those few pixels.
    mismatch = np.abs(out[..., 2] - expected) > 1e-5
    assert mismatch.mean() < 0.01
    assert len(np.unique(n)) > 5, "the grid must cover several step counts"


# --------------------------------------------------------------------------- camera path


def _catmull_rom_reference(points: np.ndarray, times: np.ndarray, t: float) -> np.ndarray:
    """Uniform Catmull-Rom in matrix form, end points repeated (clamped)."""
    if t <= times[0]:
        return points[0]
    if t >= times[-1]:
        return points[-1]
    i = int(np.searchsorted(times, t, side="right") - 1)
    idx = np.clip([i - 1, i, i + 1, i + 2], 0, len(points) - 1)
    s = (t - times[i]) / (times[i + 1] - times[i])
    basis = 0.5 * np.array([[0, 2, 0, 0], [-1, 0, 1, 0], [2, -5, 4, -1], [-1, 3, -3, 1]], "f8")
    return np.array([1, s, s * s, s**3]) @ basis @ points[idx]


def test_camera_path_passes_through_keyframes():
    from shaderlab import load_scene
    from shaderlab.planning.camera import camera_at

    path = SCENES / "cloud_sea_landscape.toml"
    keys = tomllib.loads(path.read_text())["camera"]["keyframes"]
    assert len(keys) >= 4
    camera = load_scene(path).camera
    times = np.array([k["time"] for k in keys], "f8")
    positions = np.array([k["position"] for k in keys], "f8")
    targets = np.array([k["target"] for k in keys], "f8")
    for k in keys:
        state = camera_at(camera, k["time"])
        np.testing.assert_allclose(state.position, k["position"], atol=1e-9)
        np.testing.assert_allclose(state.target, k["target"], atol=1e-9)
    for t in np.linspace(times[0] - 2, times[-1] + 2, 41):
        state = camera_at(camera, float(t))
        np.testing.assert_allclose(state.position, _catmull_rom_reference(positions, times, t), atol=1e-9)
        np.testing.assert_allclose(state.target, _catmull_rom_reference(targets, times, t), atol=1e-9)


def test_flythrough_stays_above_the_mountains(ctx):
    """The baked terrain height (world y = terrain_base + terrain_height * h) under the camera path,
    with a margin of 1.5 world units, so an edit of the terrain parameters cannot fly into a peak."""
    from shaderlab import load_scene
    from shaderlab.planning.camera import camera_at

    path = SCENES / "cloud_sea_landscape.toml"
    doc = tomllib.loads(path.read_text())
    base, height = doc["params"]["terrain_base"]["default"], doc["params"]["terrain_height"]["default"]
    mountains = next(p for p in doc["passes"] if p.get("vertex", "").endswith("terrain.vert.glsl"))
    size_x, size_z = mountains["mesh"]["size"]
    terrain = _gl_rows(render(ctx, "cloud_sea_landscape", size=(32, 18)).read("terrain", "float32"))[..., 0]
    n_v, n_u = terrain.shape
    camera = load_scene(path).camera
    times = [k["time"] for k in doc["camera"]["keyframes"]]
    for t in np.linspace(times[0], times[-1], 200):
        x, y, z = camera_at(camera, float(t)).position
        u, v = x / size_x + 0.5, z / size_z + 0.5
        i0, i1 = int(np.clip(v * n_v - 3, 0, n_v - 1)), int(np.clip(v * n_v + 3, 0, n_v - 1))
        j0, j1 = int(np.clip(u * n_u - 3, 0, n_u - 1)), int(np.clip(u * n_u + 3, 0, n_u - 1))
        ground = base + height * terrain[i0 : i1 + 1, j0 : j1 + 1].max()
        assert y > ground + 1.5, f"camera at t={t:.2f} is {y - ground:.2f} above the terrain"


# --------------------------------------------------------------------------- reference images

REFERENCE_CASES = [
    ("cloud_sea", {}, None, 0.0),
    ("cloud_sea_flat", {}, None, 0.0),
    ("cloud_sea", {}, "fig4", 0.0),
    ("cloud_sea_landscape", {}, None, 0.0),
    ("cloud_sea_landscape", {}, None, 12.0),
]


@pytest.mark.parametrize(
    "scene, sets, preset, time", REFERENCE_CASES, ids=[f"{c[0]}-{c[2] or 'default'}-t{c[3]:g}" for c in REFERENCE_CASES]
)
def test_reference_images(ctx, regen, scene, sets, preset, time):
    """160 x 90 renders; tolerance mean 1.0, max 48 (0-255) for driver rounding along triangle edges."""
    image = render(ctx, scene, size=(160, 90), sets=sets, preset=preset, time=time).read("screen")
    assert_image_reasonable(image)
    name = scene + (f"_{preset}" if preset else "") + (f"_t{time:g}" if time else "")
    assert_matches_reference(image, name, regen, mean_tol=1.0, max_tol=48)


# --------------------------------------------------------------------------- cube-map sky

# OpenGL 4.5 core spec, table 8.19: major axis -> (face, sc, tc, ma)
_CUBE_TABLE = {
    ("x", True): ("px", lambda d: (-d[2], -d[1])),
    ("x", False): ("nx", lambda d: (d[2], -d[1])),
    ("y", True): ("py", lambda d: (d[0], d[2])),
    ("y", False): ("ny", lambda d: (d[0], -d[2])),
    ("z", True): ("pz", lambda d: (d[0], -d[1])),
    ("z", False): ("nz", lambda d: (-d[0], -d[1])),
}


@pytest.mark.parametrize(
    "target, up",
    [
        ("1,0.3,0.6", "0,1,0"),
        ("-1,-0.2,0.4", "0,1,0"),
        ("0.4,0.1,-1", "0,1,0"),
        ("0.3,1,0.2", "0,0,-1"),
        ("0.2,-1,0.3", "0,0,1"),
        ("-0.3,0.2,1", "0,1,0"),
    ],
)
def test_cubemap_sky_follows_the_opengl_face_table(ctx, target, up):
    """Each pixel shows the face texel that GL's cube-map table picks for its view ray (face images
    read from the files, row 0 at the top). Pixels within 0.08 of a quadrant or face edge are skipped."""
    from PIL import Image

    faces = {
        f: np.asarray(Image.open(TEST_SCENES / "cubemap" / f"{f}.png").convert("RGB"))
        for f in ("px", "nx", "py", "ny", "pz", "nz")
    }
    image = _gl_rows(
        render(ctx, TEST_SCENES / "cubemap_sky.toml", size=(48, 48), camera=[f"target={target}", f"up={up}"]).read(
            "screen"
        )
    )
    forward = np.array([float(c) for c in target.split(",")])
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [float(c) for c in up.split(",")])
    right /= np.linalg.norm(right)
    upward = np.cross(right, forward)
    checked = 0
    for y in range(0, 48, 3):
        for x in range(0, 48, 3):
            ndc = (np.array([x, y]) + 0.5) / 48 * 2 - 1  # fov 90: tan(45 deg) = 1
            d = forward + ndc[0] * right + ndc[1] * upward
            axis = int(np.argmax(np.abs(d)))
            face, sc_tc = _CUBE_TABLE[("xyz"[axis], d[axis] > 0)]
            s, t = (np.array(sc_tc(d)) / abs(d[axis]) + 1) / 2
            second = np.sort(np.abs(d))[-2] / abs(d[axis])
            if min(abs(s - 0.5), abs(t - 0.5), 1 - second) < 0.08:
                continue
            expected = faces[face][min(int(t * 4), 3), min(int(s * 4), 3)]
            assert np.abs(image[y, x, :3].astype(int) - expected.astype(int)).max() <= 1, (x, y, face, s, t)
            checked += 1
    assert checked > 100
