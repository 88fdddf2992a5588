"""Shared test fixtures: one headless EGL context per session, scene rendering and
reference-image comparison (pygfx/wgpu style: references live in tests/references/,
`pytest --regen-references` rewrites them, a failure writes actual/reference/diff
images to tests/_failures/; the tolerance depends on the renderer, see tests/imaging.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))


# Test tiers. unit: no GL context at all (scenes, planning, uniforms, GLSL text, file readers), seconds;
# gl: renders through EGL (or a window under Xvfb); slow: PSNR, soak and wheel-install tests.
# `pytest -m "not gl"` runs the unit tier, `pytest -m "gl and not slow"` the GL tier, `pytest` all.
UNIT_MODULES = {
    "test_plan",
    "test_scene",
    "test_annotations",
    "test_scene_fuzz",
    "test_glsl",
    "test_output",
    "test_api",
    "test_file_fuzz",
    "test_platform",
    "test_farm_units",
    "test_session",
    "test_debug_planning",
}
SLOW_MODULES = {"test_volumetric_perf", "test_wheel"}
SLOW_TESTS = {"test_reload_soak_keeps_gl_objects_and_memory_flat", "test_density_grid_matches_numpy_integrator"}


def pytest_configure(config):
    config.addinivalue_line("markers", "window_in_process: opens a glfw window in the test process")
    config.addinivalue_line("markers", "gl: needs an OpenGL context (EGL headless, or a window under Xvfb)")
    config.addinivalue_line("markers", "slow: PSNR, soak and install tests (part of the default run)")
    config.addinivalue_line(
        "markers", "compute: needs compute shaders (OpenGL 4.3); skipped, with the reason, on older contexts"
    )


def _tier(item) -> None:
    module = item.module.__name__.rsplit(".", 1)[-1]
    if module not in UNIT_MODULES or "ctx" in getattr(item, "fixturenames", ()):
        item.add_marker(pytest.mark.gl)
    if module in SLOW_MODULES or item.originalname in SLOW_TESTS:
        item.add_marker(pytest.mark.slow)


def pytest_collection_modifyitems(session, config, items):
    for item in items:
        _tier(item)
    """Window tests first: with Mesa, a GLX window context made current in a process that already
    has the headless EGL context current fails with X_GLXMakeCurrent BadAccess (the X error handler
    then ends the process). shaderlab itself never has both in one process; only the test run does."""
    items.sort(key=lambda item: item.get_closest_marker("window_in_process") is None)


def pytest_addoption(parser):
    parser.addoption(
        "--regen-references",
        action="store_true",
        default=False,
        help="rewrite tests/references/*.png from the current renders",
    )


@pytest.fixture(scope="session")
def ctx():
    """The process's shared headless context (the public `shaderlab.headless()`)."""
    import imaging

    import shaderlab

    context = shaderlab.headless()
    imaging.current_renderer = context.info["GL_RENDERER"]
    return context


@pytest.fixture(autouse=True)
def gl_hygiene(request):
    """GL tests start and end with no GL error pending (moderngl/pyglet style)."""
    if "ctx" not in request.fixturenames:
        yield
        return
    context = request.getfixturevalue("ctx")
    if request.node.get_closest_marker("compute") and context.version_code < 430:
        version = f"{context.version_code // 100}.{context.version_code // 10 % 10}"
        pytest.skip(f"compute shaders need OpenGL 4.3; this context is OpenGL {version}")
    before = context.error
    assert before == "GL_NO_ERROR", f"a GL error was pending before the test: {before}"
    yield
    after = context.error
    assert after == "GL_NO_ERROR", f"the test left a GL error: {after}"


@pytest.fixture(scope="session")
def regen(pytestconfig):
    return pytestconfig.getoption("--regen-references")


def pytest_sessionfinish(session, exitstatus):
    import imaging

    summary = imaging.write_regen_summary()
    if summary is not None:
        print(f"\nregenerated references: read {summary} before committing them")
