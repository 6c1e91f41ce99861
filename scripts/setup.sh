#!/usr/bin/env bash
# Quick start, step 1: install what is missing (the packages for building and running
# caustic; the test suite's own, FreeCAD among them, come with scripts/test.sh), build, and
# run the main job on a bundled sample. Prints how long each phase took and where the
# outputs are. Works from any working folder; the outputs go to out/ in the checkout.
set -euo pipefail
cd "$(dirname "$0")/.."

phase_start=$SECONDS
phase() {  # phase NAME: how long the phase that just ended took
  echo "setup: $1 took $((SECONDS - phase_start)) s" >&2
  phase_start=$SECONDS
}

echo "setup: packages (a fresh Debian 12 machine: several minutes)" >&2
scripts/install-deps.sh --main
phase packages
echo "setup: build (build/; about 10 minutes on 2 cores from scratch)" >&2
scripts/build.sh
phase build
if command -v freecadcmd >/dev/null 2>&1; then
  scripts/install-freecad.sh   # the Caustic Design workbench, where FreeCAD finds it
  phase "FreeCAD workbench"
else
  echo "setup: FreeCAD is not installed; the workbench is left out" \
       "(apt-get install freecad, then scripts/install-freecad.sh)" >&2
fi

scripts/main-job.sh out/smooth
phase "main job"
echo
echo "outputs: $(pwd)/out/smooth/ (surface.json, caustic.png, target.png, difference.png,"
echo "         convergence.png, summary.json; part.step and part.stl, the lens blank)"
