#!/usr/bin/env bash
# Creates .venv and installs shaderlab into it, with the system packages that mode needs (as root,
# through apt-get, when they are missing):
#   bash tools/setup.sh demo   the core only (`pip install .`: a plain install, whose start-up has no
#                              editable-install import hook) and what headless EGL rendering needs
#                              (Mesa's EGL and llvmpipe)
#   bash tools/setup.sh test   `pip install -e ".[test]"` (every extra the tests exercise, the docs
#                              tools) plus Xvfb for the window tests, Debian's chromium for the
#                              notebook-view browser test (Playwright is pointed at it and downloads
#                              no browser) and OSMesa for the second headless backend's test
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-test}
case "$mode" in
  demo | test) ;;
  *)
    echo "usage: bash tools/setup.sh [demo|test] (found '$mode')" >&2
    exit 2
    ;;
esac

is_root_with_apt() { [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; }

# apt-get install of the packages not yet installed; the package lists are fetched only when the
# first try fails (a fresh container has none)
apt_install() {
  local need=() pkg
  for pkg in "$@"; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
  done
  [ ${#need[@]} -eq 0 ] && return 0
  if ! is_root_with_apt; then
    echo "warning: missing system packages (${need[*]}); install them as root" >&2
    return 0
  fi
  echo "installing system packages: ${need[*]}" >&2
  (DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${need[@]}" >/dev/null 2>&1) ||
    (apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${need[@]}" >/dev/null)
}

PY=${PYTHON:-python3}
# Debian ships python3 without venv (ensurepip) in python3-venv
if ! "$PY" -c "import ensurepip, venv" >/dev/null 2>&1 && command -v dpkg >/dev/null; then
  apt_install python3 python3-venv
fi

# headless rendering: EGL with Mesa's software rasteriser (llvmpipe) where there is no GPU driver
apt_install libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri

if [ "$mode" = test ]; then
  apt_install xvfb xauth chromium
  # OSMesa: the headless backend tried after EGL (optional; a machine without it skips its test)
  if is_root_with_apt && ! dpkg -s libosmesa6 >/dev/null 2>&1; then
    apt_install libosmesa6 || echo "note: libosmesa6 not installed; the OSMesa test is skipped" >&2
  fi
fi

[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip >/dev/null
if [ "$mode" = demo ]; then
  .venv/bin/python -m pip install -q .
else
  .venv/bin/python -m pip install -q -e ".[test]"
fi
