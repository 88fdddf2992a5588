#!/usr/bin/env bash
# Set up, then run the guardrails (ruff lint and format check, mypy on the GL-free modules) and the test suite
# headless (window tests under Xvfb). Extra arguments go to pytest, e.g. -m "not gl" for the unit tier.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
.venv/bin/ruff check shaderlab tests tools
.venv/bin/ruff format --check shaderlab tests tools
.venv/bin/mypy
# -noreset: Xvfb otherwise resets when its last client disconnects, and a window test that opens its
# display during that reset fails with "X11: Failed to open display" (the window tests open and close many)
exec xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" .venv/bin/python -m pytest "$@"
