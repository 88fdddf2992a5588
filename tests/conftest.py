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


def pytest_configure(config):
    config.addinivalue_line("markers", "window_in_process: opens a glfw window in the test process")


def pytest_collection_modifyitems(session, config, items):
    """Window tests first: with Mesa, a GLX window context made current in a process that already
    has the headless EGL context current fails with X_GLXMakeCurrent BadAccess (the X error handler
    then ends the process). shaderlab itself never has both in one process; only the test run does."""
    items.sort(key=lambda item: item.get_closest_marker("window_in_process") is None)


def pytest_addoption(parser):
    parser.addoption("--regen-references", action="store_true", default=False,
                     help="rewrite tests/references/*.png from the current renders")


@pytest.fixture(scope="session")
def ctx():
    import imaging
    from shaderlab._context import headless_context

    context = headless_context()
    imaging.current_renderer = context.info["GL_RENDERER"]
    return context


@pytest.fixture(scope="session")
def regen(pytestconfig):
    return pytestconfig.getoption("--regen-references")


def pytest_sessionfinish(session, exitstatus):
    import imaging

    summary = imaging.write_regen_summary()
    if summary is not None:
        print(f"\nregenerated references: read {summary} before committing them")
