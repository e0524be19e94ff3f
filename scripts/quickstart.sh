#!/usr/bin/env bash
# The README's first Quick-start command: installs dependencies, builds, and runs the demo on
# sample_images/. Output goes to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF
cmake --build build -j "$(nproc)"
mkdir -p out
cli=build/app/convexstitch
# Until the stitching pipeline lands: SIFT matches between the two graf views, then the
# robust homography (M-estimator + ConvexDLT), guarded over the image frame.
$cli match sample_images/graf/graf1.png sample_images/graf/graf3.png -o out/graf1_graf3.txt
$cli homography --image-size 800x640 out/graf1_graf3.txt | tee out/graf1_graf3.json
echo "quickstart: correspondences in out/graf1_graf3.txt, homography in out/graf1_graf3.json"
