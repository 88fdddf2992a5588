#!/usr/bin/env bash
# Set up, then run the guardrails (ruff lint and format check, mypy on the GL-free modules, a strict build of
# the docs site, so a broken link or API reference fails) and the test suite
# headless (window tests under Xvfb), on SHADERLAB_TEST_WORKERS processes (default 2). Extra arguments
# go to pytest, e.g. -m "not gl" for the unit tier.
# A run without a -m/-k selection then runs the GL tier again with Mesa limited to OpenGL 4.1 (what a
# Mac offers): fragment, mesh and compute-fallback paths against the same references; compute-only
# tests skip with the reason. SHADERLAB_GL41=0 leaves that pass out.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh test
.venv/bin/ruff check shaderlab tests tools
.venv/bin/ruff format --check shaderlab tests tools
.venv/bin/mypy
NO_MKDOCS_2_WARNING=1 .venv/bin/mkdocs build --strict --quiet --site-dir site
# -noreset: Xvfb otherwise resets when its last client disconnects, and a window test that opens its
# display during that reset fails with "X11: Failed to open display" (the window tests open and close many)
xvfb() { xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" "$@"; }
# A run that selects tests (-m, -k, a file or a test) is one pytest run, as asked.
case " $* " in *" -m "* | *" -k "* | *" -m="* | *" -k="* | *"::"* | *.py* | *" tests/"*)
  xvfb .venv/bin/python -m pytest "$@"
  exit 0
  ;;
esac
# The whole suite: the tests that open a glfw window in the test process first, on their own (a GLX
# window made current in a process that already has the headless EGL context current fails), then the
# rest on WORKERS processes (pytest-xdist; each test file on one worker, so a module's fixtures, such
# as the farm's Ray cluster, start once).
workers=${SHADERLAB_TEST_WORKERS:-2}
xvfb .venv/bin/python -m pytest -m window_in_process "$@"
xvfb .venv/bin/python -m pytest -n "$workers" --dist loadfile -m "not window_in_process" "$@"
[ "${SHADERLAB_GL41:-1}" = 0 ] && exit 0
echo "--- the GL tier again on OpenGL 4.1 (MESA_GL_VERSION_OVERRIDE=4.1)" >&2
# Only the tests whose results depend on the GL version run again (marker gl_version, tests/conftest.py):
# the GL layer's tests, the techniques' reference images (every scene and preset through GLSL 410 and
# the fragment-kernel path of its compute bakes) and every shipped scene rendered once. The command
# line, the apps, the live window, the notebooks, the farm and the numeric checks of the shaders drive
# the same programs through the same Lab, which the first pass already checked; tests/gl/test_gl_versions.py
# shows, texel for texel, that the fragment-kernel bakes an OpenGL 4.1 context runs equal the compute bakes.
MESA_GL_VERSION_OVERRIDE=4.1 MESA_GLSL_VERSION_OVERRIDE=410 xvfb .venv/bin/python -m pytest -q -m "gl_version and not slow" \
  -p no:cacheprovider -n "$workers" --dist loadfile
