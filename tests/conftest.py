"""Shared test fixtures: one headless EGL context per session, scene rendering and
reference-image comparison (pygfx/wgpu style: references live in tests/references/,
`pytest --regen-references` rewrites them, a failure writes actual/reference/diff
images to tests/_failures/; the tolerance depends on the renderer, see tests/imaging.py)."""

from __future__ import annotations

import os
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# Ray reads these when it is first imported, and more than one test module imports it: set them for the
# whole run (a test cluster without tokens, no usage reports, every node on 127.0.0.1)
os.environ.update(
    {"RAY_AUTH_MODE": "disabled", "RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
)
sys.path.insert(0, str(Path(__file__).resolve().parent))

# The shader-test plugin (fixtures shaderlab_ctx, shaderlab_lab, shaderlab_render; assert_image).
# An installed shaderlab registers it through its pytest11 entry point; registering the module a
# second time under its own name would be an error, so it is named here only when that did not happen.
if os.environ.get("PYTEST_DISABLE_PLUGIN_AUTOLOAD") or not any(
    ep.value == "shaderlab.testing" for ep in entry_points(group="pytest11")
):
    pytest_plugins = ["shaderlab.testing"]
GL_FIXTURES = {"ctx", "shaderlab_ctx"}


# Test tiers, by folder: tests/<layer>/ mirrors shaderlab/<layer>/. The layers below the GL layer
# (base, source, scene, planning, outputs) are the unit tier: no GL context at all, seconds; a test
# there that makes a context fails (see `_no_gl_in_unit_tests`). Every other folder is the gl tier:
# it renders through EGL (or a window under Xvfb). slow: PSNR, soak and wheel-install tests.
# `pytest -m "not gl"` runs the unit tier, `pytest -m "gl and not slow"` the GL tier, `pytest` all.
UNIT_FOLDERS = {"base", "source", "scene", "planning", "outputs"}
SLOW_MODULES = {"test_volumetric_perf", "test_wheel"}
SLOW_TESTS = {"test_reload_soak_keeps_gl_objects_and_memory_flat", "test_density_grid_matches_numpy_integrator"}
# gl_version: the tests whose results depend on the OpenGL version, run again on OpenGL 4.1 by
# tools/test.sh: the GL layer's own tests (compute bakes as fragment kernels, the backends), the
# reference images of the techniques (every scene and preset through GLSL 410 and its fragment-path
# bakes) and every shipped scene rendered once (the scenes without a reference image compile there).
GL_VERSION_FOLDERS = {"gl"}
GL_VERSION_TESTS = {"test_render_gives_the_pixels_of_the_command_line"}


def pytest_configure(config):
    if config.getoption("--regen-references"):
        config.option.shaderlab_update = True
    config.addinivalue_line("markers", "window_in_process: opens a glfw window in the test process")
    config.addinivalue_line("markers", "gl: needs an OpenGL context (EGL headless, or a window under Xvfb)")
    config.addinivalue_line("markers", "slow: PSNR, soak and install tests (part of the default run)")
    config.addinivalue_line("markers", "gl_version: results depend on the OpenGL version (run again on 4.1)")
    config.addinivalue_line(
        "markers", "compute: needs compute shaders (OpenGL 4.3); skipped, with the reason, on older contexts"
    )


def _is_unit(item) -> bool:
    folder = Path(str(item.fspath)).parent.name
    return folder in UNIT_FOLDERS and "ctx" not in getattr(item, "fixturenames", ())


def _tier(item) -> None:
    module = item.module.__name__.rsplit(".", 1)[-1]
    if not _is_unit(item):
        item.add_marker(pytest.mark.gl)
    if module in SLOW_MODULES or item.originalname in SLOW_TESTS:
        item.add_marker(pytest.mark.slow)
    folder = Path(str(item.fspath)).parent.name
    if (
        folder in GL_VERSION_FOLDERS
        or item.originalname in GL_VERSION_TESTS
        or (folder == "techniques" and "reference" in item.originalname)
    ):
        item.add_marker(pytest.mark.gl_version)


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
        help="rewrite tests/references/*.png from the current renders (also those of assert_image)",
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
    if not GL_FIXTURES & set(request.fixturenames):
        yield
        return
    context = request.getfixturevalue("shaderlab_ctx")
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


@pytest.fixture(autouse=True)
def _no_gl_in_unit_tests(request, monkeypatch):
    """A unit-tier test that opens a GL context fails here instead of passing in the wrong tier."""
    if request.node.get_closest_marker("gl") is None:
        import moderngl

        def refuse(*args, **kwargs):
            raise AssertionError(
                f"{request.node.nodeid} makes a GL context but sits in a unit folder ({', '.join(sorted(UNIT_FOLDERS))}); "
                "move it to the folder of the layer it renders through"
            )

        for name in ("create_context", "create_standalone_context"):
            monkeypatch.setattr(moderngl, name, refuse)
    yield
