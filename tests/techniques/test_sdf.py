"""Geometric clouds (paper sec. 2): the SDF library evaluated in a shader against numpy, the
sphere tracer against an analytic sphere, the phantom history against its formula (eq. 5 as
intended) and reference images of every scene."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from imaging import REFERENCES, assert_image_reasonable, reference_tolerance, render

from shaderlab.testing import assert_image

SCENES = Path(__file__).resolve().parent.parent / "scenes" / "sdf"
VALUES = SCENES / "sdf_values.toml"
K = 0.2


def _values(ctx, k=K, span=0.5, b=0.3):
    r = render(ctx, VALUES, sets={"k": str(k), "span": str(span), "b_value": str(b)})
    values = r.read("values", "float32")[::-1]  # row 0 at the bottom, as the shader wrote it
    r.close()
    return values


@pytest.fixture(scope="module")
def values(ctx):
    return _values(ctx)


# ------------------------------------------------------------------ numpy references


def smin_polynomial(a, b, k):
    if k <= 0:
        return np.minimum(a, b)
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b * (1 - h) + a * h - k * h * (1 - h)


def smin_cubic(a, b, k):
    h = np.maximum(k - np.abs(a - b), 0.0) / k
    return np.minimum(a, b) - h**3 * k / 6.0


def smin_exponential(a, b, k):
    return -k * np.log2(np.exp2(-a / k) + np.exp2(-b / k))


# ------------------------------------------------------------------ smooth minimum


def test_smin_strength_zero_is_min_exactly(ctx):
    v = _values(ctx, k=0.0)[0].astype("f8")
    a, b = v[:, 0], v[:, 1]
    assert np.array_equal(v[:, 2], np.minimum(a, b))  # k = 0 through the guarded division
    assert np.array_equal(v[:, 3], np.minimum(a, b))


def test_smin_is_min_outside_the_blend_width(values):
    for row, channel in ((0, 2), (1, 2)):  # polynomial, cubic
        v = values[row].astype("f8")
        a, b = v[:, 0], v[:, 1]
        outside = np.abs(a - b) >= K * (1 + 1e-5)
        assert outside.sum() > 100 and (~outside).sum() > 100
        assert np.array_equal(v[outside, channel], np.minimum(a, b)[outside])


def test_smin_matches_numpy_inside_the_blend(values):
    v0, v1 = values[0].astype("f8"), values[1].astype("f8")
    a, b = v0[:, 0], v0[:, 1]
    np.testing.assert_allclose(v0[:, 2], smin_polynomial(a, b, K), atol=2e-6)
    np.testing.assert_allclose(v1[:, 2], smin_cubic(a, b, K), atol=2e-6)
    np.testing.assert_allclose(v1[:, 3], smin_exponential(a, b, K), atol=2e-5)


def test_smin_dip_at_equal_arguments(values):
    v = values[2].astype("f8")
    c = v[:, 0]
    np.testing.assert_allclose(v[:, 1], c - K / 4, atol=2e-6)  # polynomial: k/4
    np.testing.assert_allclose(v[:, 2], c - K / 6, atol=2e-6)  # cubic: k/6
    np.testing.assert_allclose(v[:, 3], c - K, atol=2e-5)  # exponential: k * log2(2)


def test_smin_derivative_is_continuous_across_the_blend_edge(values):
    v0, v1 = values[0].astype("f8"), values[1].astype("f8")
    a, b = v0[:, 0], v0[:, 1]
    step = a[1] - a[0]
    # Analytic d/da: polynomial h (iq's weight), cubic 1 - h^2/2 below b and h^2/2 above.
    h_poly = np.clip(0.5 + 0.5 * (b - a) / K, 0, 1)
    h_cubic = np.maximum(K - np.abs(a - b), 0.0) / K
    d_cubic = np.where(a < b, 1 - h_cubic**2 / 2, h_cubic**2 / 2)
    for measured, analytic in ((v0[:, 2], h_poly), (v1[:, 2], d_cubic)):
        slope = np.diff(measured) / step  # one-sided differences between neighbouring pixels
        mid = 0.5 * (analytic[1:] + analytic[:-1])
        assert np.max(np.abs(slope - mid)) < 5e-3
        # Across |a - b| = k the slope changes only by what the curvature gives over a step.
        for edge in (b[0] - K, b[0] + K):
            i = int(np.searchsorted(a, edge))
            assert abs(slope[i] - slope[i - 2]) < 0.05
    # The hard min (k = 0) has a slope jump of 1 at a = b, which the test above would catch.
    hard = np.diff(v0[:, 3]) / step
    i = int(np.searchsorted(a, b[0]))
    assert abs(hard[i + 1] - hard[i - 2]) == pytest.approx(1.0, abs=1e-3)


# ------------------------------------------------------------------ distance functions


def _box(p, half):
    q = np.abs(p) - half
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


def test_distance_functions_match_numpy(values):
    p = [values[row][:, :3].astype("f8") for row in range(3, 8)]
    half = np.array([0.5, 0.8, 0.3])
    np.testing.assert_allclose(values[3][:, 3], np.linalg.norm(p[0], axis=1) - 0.8, atol=1e-5)
    np.testing.assert_allclose(values[4][:, 3], _box(p[1], half), atol=1e-5)
    np.testing.assert_allclose(values[5][:, 3], _box(p[2], half - 0.2) - 0.2, atol=1e-5)
    ring = np.stack([np.hypot(p[3][:, 0], p[3][:, 2]) - 0.9, p[3][:, 1]], axis=1)
    np.testing.assert_allclose(values[6][:, 3], np.linalg.norm(ring, axis=1) - 0.25, atol=1e-5)
    n = np.array([0.3, 1.0, -0.2]) / np.linalg.norm([0.3, 1.0, -0.2])
    np.testing.assert_allclose(values[7][:, 3], p[4] @ n - 0.25, atol=1e-5)
    # The rounded box keeps its outer size: off the rounded edges, in front of a face, the
    # distance is the plain distance to that face of the unrounded box.
    q = np.abs(p[2]) - (half - 0.2)
    in_front_of_face = np.sum(q > 0, axis=1) == 1
    assert in_front_of_face.sum() > 5
    axis = np.argmax(q, axis=1)
    face_distance = np.abs(p[2])[np.arange(len(axis)), axis] - half[axis]
    np.testing.assert_allclose(values[5][in_front_of_face, 3], face_distance[in_front_of_face], atol=1e-5)


def test_csg_operators(values):
    sphere, box = values[8][:, 0], values[8][:, 1]
    np.testing.assert_allclose(sphere, np.linalg.norm(values[3][:, :3].astype("f8"), axis=1) - 0.8, atol=1e-5)
    assert np.array_equal(values[8][:, 2], np.minimum(sphere, box))  # union (eq. 2)
    assert np.array_equal(values[8][:, 3], np.maximum(sphere, box))  # intersection
    assert np.array_equal(values[9][:, 2], np.maximum(sphere, -box))  # sphere with the box carved out
    # The scattered points reach every case: inside both, inside one only, outside both.
    assert {(bool(s < 0), bool(b < 0)) for s, b in zip(sphere, box, strict=False)} == {
        (True, True),
        (True, False),
        (False, True),
        (False, False),
    }


# ------------------------------------------------------------------ sphere tracer


def _camera_rays(position, target, up, fov, width, height):
    """World-space unit rays through pixel centres, row 0 at the top (built from first principles)."""
    position, target, up = (np.asarray(v, "f8") for v in (position, target, up))
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    tan_half = math.tan(math.radians(fov) / 2)
    xs = ((np.arange(width) + 0.5) / width * 2 - 1) * tan_half * width / height
    ys = (1 - (np.arange(height) + 0.5) / height * 2) * tan_half
    rays = forward + xs[None, :, None] * right + ys[:, None, None] * true_up
    return rays / np.linalg.norm(rays, axis=-1, keepdims=True)


def test_sphere_trace_covers_the_analytic_projection(ctx):
    from shaderlab import load_scene

    scene = load_scene(SCENES / "sphere_trace.toml")
    width, height = scene.size
    cam = scene.camera
    centre, radius = np.array(scene.params["centre"].default), scene.params["radius"].default
    r = render(ctx, SCENES / "sphere_trace.toml")
    trace = r.read("trace", "float32").astype("f8")
    r.close()

    rays = _camera_rays(cam.position, cam.target, cam.up, cam.fov, width, height)
    oc = centre - np.asarray(cam.position)
    along = rays @ oc
    miss2 = oc @ oc - along**2  # squared distance from centre to the ray
    covered = (miss2 < radius**2) & (along > 0)
    traced = trace[..., 0] > 0
    assert covered.sum() > 500

    padded = np.pad(covered, 1, mode="edge")
    neighbours = [padded[1 + dy : 1 + dy + height, 1 + dx : 1 + dx + width] for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    silhouette = np.any(neighbours, axis=0) & ~np.all(neighbours, axis=0)
    wrong = traced != covered
    assert not np.any(wrong & ~silhouette), "pixels off by more than one pixel at the silhouette"
    assert wrong.sum() <= 0.1 * silhouette.sum()

    # Away from the silhouette the hit distance and the normal match the analytic intersection;
    # a hit stops up to epsilon / cos(incidence) short, which grows without bound at grazing rays.
    interior = traced & covered & ~silhouette
    t_exact = along[interior] - np.sqrt(radius**2 - miss2[interior])
    np.testing.assert_allclose(trace[..., 0][interior], t_exact, atol=1e-3)
    hit = np.asarray(cam.position) + rays[interior] * t_exact[:, None]
    normal = (hit - centre) / radius
    cosine = np.sum(trace[..., 1:][interior] * normal, axis=1)
    assert np.all(cosine > 0.9999)


def test_soft_shadow_against_the_penumbra_of_a_sphere(ctx):
    r = render(ctx, SCENES / "soft_shadow.toml")
    x, shade = r.read("shadow", "float32")[0, :, :2].astype("f8").T
    r.close()
    # The estimate iq's shadow converges to: min over the ray of k * (distance to the sphere) / t.
    t = np.linspace(0.01, 10.0, 200001)
    clearance = np.sqrt(x[:, None] ** 2 + (t[None, :] - 2.0) ** 2) - 0.5
    penumbra = np.clip(np.min(8.0 * clearance / t[None, :], axis=1), 0.0, 1.0)
    assert np.all(shade[x < 0.5] == 0.0)  # the ray hits the sphere: umbra
    assert np.all(shade[x > 0.5 + 2.0 / 8.0 * 1.1] == 1.0)  # clearance > t / k all along: lit
    # iq's closest-approach estimate between two samples is a lower bound on the true clearance,
    # so the penumbra is never lighter than the exact one and (measured) at most ~0.075 darker.
    assert np.all(shade <= penumbra + 1e-3)
    assert np.all(shade >= penumbra - 0.1)
    assert np.all(np.diff(shade) >= -1e-6)  # lighter the further the ray passes


# ------------------------------------------------------------------ phantom history

PHANTOM_SIZE = (64, 48)


def _phantom_frames(ctx, sets, frames, change_at=None, change=None):
    """Render phantom_cloud frame by frame; yields (frame, current as float, screen as uint8).
    From frame change_at on, the parameters in `change` apply (as a live slider would set them)."""
    import shaderlab

    renderer = shaderlab.open("phantom_cloud", size=PHANTOM_SIZE, params={k: str(v) for k, v in sets.items()}, ctx=ctx)
    try:
        for i in range(frames):
            if i == change_at:
                renderer.set(**change)
            # The lab's fixed-step loop, as `shaderlab render`: frame i at time i / fps.
            renderer.step()
            yield i, renderer.read("current", "float32").astype("f8"), renderer.read("screen")
    finally:
        renderer.close()


def _last(ctx, sets, frames):
    *_, (_, current, screen) = _phantom_frames(ctx, sets, frames)
    return current, screen


def test_still_scene_is_unchanged_by_the_history(ctx):
    still = {"speed": "0.0", "history_length": "6"}
    _, without = _last(ctx, {**still, "history_mode": "0"}, 8)
    _, harmonic = _last(ctx, {**still, "history_mode": "1"}, 8)
    _, average = _last(ctx, {**still, "history_mode": "2"}, 8)
    assert_image_reasonable(without)
    # Normalised weights: the blend of N equal frames is that frame (up to one 8-bit step of rounding).
    assert np.abs(harmonic.astype("i2") - without.astype("i2")).max() <= 1
    assert np.abs(average.astype("i2") - without.astype("i2")).max() <= 1


def _to_u8(x):
    return np.clip(np.rint(x * 255.0), 0, 255)


def test_moving_scene_blends_the_last_n_frames_with_weights_1_over_i(ctx):
    n = 5
    history = []
    largest_trail = 0.0
    for frame, current, screen in _phantom_frames(ctx, {"history_mode": "1", "history_length": str(n)}, 12):
        history.insert(0, current[..., :3])  # history[0] is the newest (i = 1)
        recent = history[:n]
        weights = 1.0 / np.arange(1, len(recent) + 1)
        expected = np.tensordot(weights / weights.sum(), np.stack(recent), axes=1)
        diff = np.abs(screen[..., :3].astype("f8") - _to_u8(expected))
        assert diff.max() <= 1, f"frame {frame}: history blend off by {diff.max()}"
        largest_trail = max(largest_trail, float(np.abs(expected - current[..., :3]).max()))
    assert largest_trail > 0.1  # the spheres moved, so the blend really differs from the frame


def test_changing_n_mid_run_drops_frames_from_the_old_ring(ctx):
    # Frames 8 and 9 sit in tiles 0 and 1 of the N = 8 ring; with N = 3 they belong in tiles 2
    # and 0, so the blend must skip them and restart from the frames rendered since the change.
    since_change = []
    frames = _phantom_frames(
        ctx, {"history_mode": "1", "history_length": "8"}, 14, change_at=10, change={"history_length": 3}
    )
    for frame, current, screen in frames:
        if frame < 10:
            continue
        since_change.insert(0, current[..., :3])
        recent = since_change[:3]
        weights = 1.0 / np.arange(1, len(recent) + 1)
        expected = np.tensordot(weights / weights.sum(), np.stack(recent), axes=1)
        diff = np.abs(screen[..., :3].astype("f8") - _to_u8(expected))
        assert diff.max() <= 1, f"frame {frame}: blend after changing N off by {diff.max()}"


def test_moving_scene_exponential_average(ctx):
    decay = 0.7
    average = None
    for frame, current, screen in _phantom_frames(ctx, {"history_mode": "2", "ema_decay": str(decay)}, 10):
        now = current[..., :3]
        average = now if average is None else (1 - decay) * now + decay * average
        # The running average is stored in rgba16f each frame, as the target keeps it.
        average = average.astype("f2").astype("f8")
        diff = np.abs(screen[..., :3].astype("f8") - _to_u8(average))
        assert diff.max() <= 1, f"frame {frame}: moving average off by {diff.max()}"


def test_smin_blend_halves_agree_at_strength_zero_and_differ_otherwise(ctx):
    def halves(strength):
        r = render(ctx, "smin_blend", size=(128, 64), sets={"strength": str(strength)})
        image = r.read("screen").astype("i2")
        r.close()
        return image[:, 2:62], image[:, 66:126]  # each half without the divider columns

    left, right = halves(0.0)
    assert np.array_equal(left, right)  # both halves are the hard union, eq. 2
    left, right = halves(0.2)
    assert np.abs(left - right).max() > 50  # the smooth-min neck fills the gap between the spheres


# ------------------------------------------------------------------ reference images


@pytest.mark.parametrize(
    "scene, size, preset",
    [
        ("sdf_primitives", (160, 90), None),
        ("smin_blend", (160, 80), None),
        ("cartoon_cloud", (160, 90), None),
        ("phantom_cloud", (160, 90), None),
        ("phantom_cloud", (160, 90), "exponential"),
    ],
)
def test_reference_images(shaderlab_ctx, shaderlab_lab, scene, size, preset):
    lab = shaderlab_lab(scene, size=size, preset=preset)
    lab.step(lab.scene.frames)
    image = lab.read("screen")
    assert_image_reasonable(image)
    name = scene if preset is None else f"{scene}-{preset}"
    # Same driver: identical; other drivers may move silhouette pixels and round differently.
    mean_tol, max_tol, _ = reference_tolerance(1.5, 96, shaderlab_ctx.info["GL_RENDERER"])
    assert_image(image, name, mean_diff=mean_tol, max_diff=max_tol, references=REFERENCES)  # the shared folder
