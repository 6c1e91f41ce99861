#!/usr/bin/env bash
# Quick start, step 2: the whole test suite through ctest (installs and builds first when
# needed, so that it also runs on a fresh machine and a clean clone), then the same suite
# under AddressSanitizer and UndefinedBehaviorSanitizer and a minute of each fuzzer
# (scripts/test-checks.sh; CHECKS=0 leaves them out). Arguments go to the first ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
(cd build && ctest --output-on-failure -j "${JOBS:-$(nproc)}" "$@")
if [ "${CHECKS:-1}" != 0 ]; then
  scripts/test-checks.sh
fi
