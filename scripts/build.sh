#!/usr/bin/env bash
# Configures and builds caustic in build/ with every Debian-packaged feature required.
# CUDA is used when nvcc is found (CAUSTIC_WITH_CUDA=AUTO); the build and the tests work
# without a GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release \
  -DCAUSTIC_WITH_OPENIMAGEIO=ON -DCAUSTIC_WITH_CAD=ON -DCAUSTIC_WITH_PYTHON=ON -DCAUSTIC_WITH_NLOPT=ON -DCAUSTIC_WITH_MPI=ON \
  -DPython3_EXECUTABLE=/usr/bin/python3 "$@"
cmake --build build -j "$JOBS"
