#!/usr/bin/env bash
# Set up the core (no extras), then render every demo scene headless into out/ (one PNG each).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh demo
mkdir -p out
for scene in $(.venv/bin/shaderlab list | awk '{print $1}'); do
  echo "render $scene -> out/$scene.png" >&2
  .venv/bin/shaderlab render "$scene" -o "out/$scene.png"
done
