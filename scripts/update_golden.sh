#!/usr/bin/env bash
# Rebuilds convexstitch and regenerates the golden panoramas of the regression tests
# (tests/golden/<set>.png) from sample_images/<set>, with the same command as
# tests/app/golden_test.cc. Each set is stitched twice and the two runs must be identical
# (the pipeline is deterministic); thresholds.json is not touched.
#   scripts/update_golden.sh              all sets
#   scripts/update_golden.sh roofs graf   only these
# Environment: BUILD_DIR (default build), JOBS (default nproc).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"
sets=("$@")
if [ ${#sets[@]} -eq 0 ]; then sets=(arches roofs graf); fi

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$jobs" --target convexstitch_cli
cli="$build/app/convexstitch"
[ -x "$cli" ] || { echo "update_golden: convexstitch not found in $build" >&2; exit 1; }

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for set in "${sets[@]}"; do
  [ -d "sample_images/$set" ] || { echo "update_golden: no sample_images/$set" >&2; exit 1; }
  "$cli" stitch "sample_images/$set" -o "$tmp/$set.png" --quiet --report "$tmp/$set.json"
  "$cli" stitch "sample_images/$set" -o "$tmp/$set.again.png" --quiet
  if ! cmp -s "$tmp/$set.png" "$tmp/$set.again.png"; then
    echo "update_golden: two runs on $set differ; not updating" >&2
    exit 1
  fi
  mv "$tmp/$set.png" "tests/golden/$set.png"
  size="$(python3 -c 'import json, sys
p = json.load(open(sys.argv[1]))["panoramas"][0]
print("%dx%d %s/%s" % (p["width"], p["height"], p["model"], p["projection"]))' "$tmp/$set.json")"
  echo "$set: $size, $(stat -c %s "tests/golden/$set.png") bytes"
done
echo "Updated tests/golden/. Review the images, then run: ctest --test-dir $build -R '^golden/'"
