#!/usr/bin/env bash
# Quick start, step 2: the whole test suite through ctest (installs and builds first when
# needed, so that it also runs on a fresh machine and a clean clone), then the same suite
# under AddressSanitizer and UndefinedBehaviorSanitizer and a minute of each fuzzer
# (scripts/test-checks.sh; CHECKS=0 leaves them out). Arguments go to the first ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
scripts/install-deps.sh
scripts/build.sh
(cd build && ctest --output-on-failure -j "${JOBS:-$(nproc)}" "$@")
# The quick start's main job as a new user runs it (scripts/setup.sh): from a fresh working
# folder that holds no out/, so that a relative output folder with missing parents is made.
work="$(mktemp -d)"
echo "test.sh: the quick start's main job in $work" >&2
(cd "$work" && "$root/scripts/main-job.sh" out/smooth)
rm -rf "$work"
if [ "${CHECKS:-1}" != 0 ]; then
  scripts/test-checks.sh
fi
