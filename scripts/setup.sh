#!/usr/bin/env bash
# Quick start, step 1: install what is missing, build, and run the main job on a bundled
# sample. Prints where the outputs are.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
scripts/install-freecad.sh   # the Caustic Design workbench, where FreeCAD finds it
# The main job: design a water surface from its caustic (the paper's reconstruction, smooth
# case: the default method, Gauss-Newton, about 5 s on two cores), then export it as a part.
./build/bin/caustic info samples/reconstruction/smooth.json
# --force: a second setup.sh replaces the first one's design.
./build/bin/caustic design samples/reconstruction/smooth.json -o out/smooth --force \
  --reference samples/reconstruction/smooth_truth.json \
  --solid --thickness 10 --step out/smooth/part.step --stl out/smooth/part.stl
echo
echo "outputs: $(pwd)/out/smooth/ (surface.json, caustic.png, target.png, difference.png,"
echo "         convergence.png, summary.json; part.step and part.stl, the lens blank)"
