#!/usr/bin/env bash
# The checking half of scripts/test.sh, in build-check/ (clang):
#  1. the test suite again under AddressSanitizer and UndefinedBehaviorSanitizer (any report
#     ends the process and fails its test). Without CUDA (nvcc takes no -fsanitize, and CI
#     has no GPU: bench/run_device.sh runs the kernels under compute-sanitizer), without MPI
#     (Open MPI's own allocations would read as leaks; build/ runs the MPI test) and without
#     the Python module (an instrumented extension needs the sanitizer runtime preloaded into
#     the interpreter); every C++ test and the command-line tests, corpus included, run;
#  2. each libFuzzer target (tests/fuzz) for FUZZ_SECONDS (default 60) from the kept inputs;
#  3. what those runs found, through the command line (tests/fuzz/replay_cli.py).
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
FUZZ_SECONDS=${FUZZ_SECONDS:-60}
B=build-check

CC=clang CXX=clang++ cmake -S . -B $B -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
  -DCAUSTIC_WITH_CUDA=OFF -DCAUSTIC_WITH_PYTHON=OFF -DCAUSTIC_BUILD_BENCHMARKS=OFF \
  -DCAUSTIC_WITH_OPENIMAGEIO=ON -DCAUSTIC_WITH_CAD=ON -DCAUSTIC_WITH_MPI=OFF \
  -DCAUSTIC_SANITIZE=address,undefined -DCAUSTIC_FUZZ=ON
cmake --build $B -j "$JOBS"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:check_initialization_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0}
# Left out here (they run in build/): Style.* (formatting, not behaviour) and DesignSuite.*
# (its scenes must converge within a wall-time limit, which an instrumented build, several
# times slower, is not held to).
(cd $B && ctest --output-on-failure -j "$JOBS" -E '^(Style|DesignSuite)\.')

for t in scene surface image; do
  rm -rf "$B/fuzz/$t" && mkdir -p "$B/fuzz/$t/new" "$B/fuzz/$t/samples"
  # The bundled samples as seeds too (libFuzzer takes folders; names keep their folder).
  case $t in
    scene) files=(samples/*/scene*.json samples/reconstruction/*_free.json) ;;
    surface) files=(samples/*/*surface*.json samples/reconstruction/*_truth.json) ;;
    image) files=(samples/*/*.png samples/reconstruction/*.exr) ;;
  esac
  for f in "${files[@]}"; do cp "$f" "$B/fuzz/$t/samples/${f//\//_}"; done
  seeds=("$B/fuzz_corpus/$t" "tests/corpus/$t" "$B/fuzz/$t/samples")
  echo "fuzz $t: $FUZZ_SECONDS s"
  # -malloc_limit_mb: one allocation of 256 MB from 16 KB of input is a finding. The image
  # target leaves leak checks to the end: libpng's longjmp makes OpenImageIO leak an error
  # string on many inputs (lsan.supp), and a check after each of them costs 30 ms.
  leaks=1
  [ $t = image ] && leaks=0
  "$B/bin/caustic_fuzz_$t" -max_total_time="$FUZZ_SECONDS" -seed=1 -timeout=20 \
    -rss_limit_mb=4096 -malloc_limit_mb=256 -detect_leaks=$leaks -max_len=16384 \
    -print_final_stats=1 -artifact_prefix="$B/fuzz/$t/" \
    "$B/fuzz/$t/new" "${seeds[@]}" >"$B/fuzz/$t/log.txt" 2>&1 ||
    { tail -60 "$B/fuzz/$t/log.txt"; echo "fuzz $t: FAILED (input in $B/fuzz/$t/)"; exit 1; }
  grep -E "^stat::number_of_executed_units|^stat::new_units_added" "$B/fuzz/$t/log.txt" || true
done
python3 tests/fuzz/replay_cli.py "$B/bin/caustic" "$B/fuzz"
