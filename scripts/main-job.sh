#!/usr/bin/env bash
# The quick start's main job (scripts/setup.sh runs it; so do the tests and CI, from a
# fresh working folder): design a water surface from its caustic (the paper's
# reconstruction, smooth case: the default method, Gauss-Newton, about 5 s on two cores),
# then export it as a part.
#
# usage: scripts/main-job.sh [OUT_DIR] (default out/smooth, relative to the working folder)
# CAUSTIC names the command (default: build/bin/caustic of this checkout).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
caustic="${CAUSTIC:-$root/build/bin/caustic}"
out="${1:-out/smooth}"
sample="$root/samples/reconstruction"
"$caustic" info "$sample/smooth.json"
# --force: a second run replaces the first one's design.
"$caustic" design "$sample/smooth.json" -o "$out" --force \
  --reference "$sample/smooth_truth.json" \
  --solid --thickness 10 --step "$out/part.step" --stl "$out/part.stl"
missing=()
for f in surface.json caustic.png target.png difference.png convergence.png summary.json \
         part.step part.stl; do
  [ -s "$out/$f" ] || missing+=("$f")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "main-job.sh: $out: not written: ${missing[*]}" >&2
  exit 1
fi
