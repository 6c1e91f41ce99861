#!/usr/bin/env bash
# Keeps what a fuzzing run found: merges (libFuzzer -merge=1: the fewest inputs that reach
# every feature) the kept inputs of each target with build-check/fuzz/<target>/new and
# writes tests/fuzz/corpus/<target>.tar.gz again. Run after scripts/test-checks.sh, or after
# a longer run of its fuzzers (docs/robustness.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
B=${B:-build-check}
for t in ${TARGETS:-scene surface image}; do
  work=$(mktemp -d)
  mkdir -p "$work/$t"
  ASAN_OPTIONS=detect_leaks=0 "$B/bin/caustic_fuzz_$t" -merge=1 -max_len=16384 "$work/$t" \
    "$B/fuzz_corpus/$t" "$B/fuzz/$t/new" >"$work/merge.log" 2>&1
  tar --sort=name --mtime=@0 --owner=0 --group=0 --numeric-owner -C "$work" -cf - "$t" |
    gzip -n -9 >"tests/fuzz/corpus/$t.tar.gz"
  echo "$t: $(ls "$work/$t" | wc -l) inputs kept"
  rm -rf "$work"
done
