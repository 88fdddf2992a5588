#!/usr/bin/env bash
# Set up, then run the test suite headless (window tests under Xvfb).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
exec xvfb-run -a -s "-screen 0 1280x1024x24" .venv/bin/python -m pytest "$@"
