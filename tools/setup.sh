#!/usr/bin/env bash
# Creates .venv with shaderlab and its test tools; installs the system packages
# headless GL and window tests need (Mesa EGL/llvmpipe, Xvfb) and the browser the notebook-view
# test drives (Debian's chromium; Playwright is pointed at it, it downloads no browser) when run as root.
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
for pkg in xvfb xauth libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri chromium; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "installing system packages: ${need[*]}" >&2
    (apt-get install -y -q "${need[@]}" >/dev/null 2>&1) || (apt-get update -q >/dev/null && apt-get install -y -q "${need[@]}" >/dev/null)
  else
    echo "warning: missing system packages (${need[*]}); install them as root" >&2
  fi
fi
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip >/dev/null
.venv/bin/python -m pip install -q -e ".[test]"
