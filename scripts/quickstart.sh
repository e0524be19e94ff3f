#!/usr/bin/env bash
# The README's first Quick-start command: installs dependencies, builds, and stitches every set
# in sample_images/ into out/<set>.jpg (with a JSON report per set and out/summary.json).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)" --target convexstitch_cli
build/app/convexstitch batch sample_images -o out --format jpg --threads "$(nproc)"
echo "quickstart: panoramas written to out/ ($(ls out/*.jpg | tr '\n' ' '))"
