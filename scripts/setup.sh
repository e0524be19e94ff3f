#!/usr/bin/env bash
# Installs every Debian 12 package that convexstitch's build, tests and benchmarks need, then
# the virtual environment build-venv/ (gitignored) with the Python package's build and test
# dependencies from PyPI (nanobind, scikit-build-core, numpy, dask[distributed], pytest).
# Safe to run twice: apt-get and pip skip what is already installed. Run as root (or with sudo).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev            # estimation linear algebra (public dependency)
  libcgal-dev libgmp-dev libmpfr-dev  # convex hulls, minimum rectangles
  libopencv-dev            # features, matching, warping primitives
  libopenimageio-dev openimageio-tools  # all image file I/O and comparison
  nlohmann-json3-dev       # JSON output of the CLI and reports
  libcli11-dev             # command-line parsing of the CLI (header-only)
  libgtest-dev libgmock-dev  # unit tests
  libjpeg-dev libpng-dev   # tests: CMYK JPEGs and palette PNGs that OpenImageIO cannot write
  libbenchmark-dev         # benchmarks
  hugin-tools              # tests: nona renders the Hugin export (stitching/hugin.h)
  libceres-dev             # (optional) nonlinear least squares
  clang-format clang-tidy  # style checks
  clang-14 libfuzzer-14-dev libclang-rt-14-dev  # fuzz targets (scripts/fuzz.sh): libFuzzer, ASan
  python3 python3-matplotlib python3-numpy  # benchmark plots
  python3-dev python3-venv  # the Python package (python/): headers, build-venv/
  ccache                    # compiler cache (scripts/test.sh uses it when present)
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
else
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The Python package's environment: build-venv/ at the repository root.
cd "$(dirname "$0")/.."
venv=build-venv
if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating $venv"
  python3 -m venv "$venv"
fi
python_deps=("nanobind>=2.0" "scikit-build-core>=0.10" "numpy>=1.21" "dask[distributed]>=2023.1"
             "pytest>=7")
if ! "$venv/bin/python" -c "import nanobind, scikit_build_core, numpy, dask.distributed, pytest" \
    2>/dev/null; then
  echo "setup: installing ${python_deps[*]} into $venv"
  "$venv/bin/python" -m pip install -q --upgrade pip
  "$venv/bin/python" -m pip install -q "${python_deps[@]}"
fi
