#!/usr/bin/env bash
# Quick start, step 2: the whole test suite through ctest (installs and builds first when
# needed, so that it also runs on a fresh machine and a clean clone).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
cd build
ctest --output-on-failure -j "${JOBS:-$(nproc)}" "$@"
