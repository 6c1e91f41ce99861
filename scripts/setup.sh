#!/usr/bin/env bash
# Quick start, step 1: install what is missing, build, and run the main job on a bundled
# sample. Prints where the outputs are.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
scripts/install-freecad.sh   # the Caustic Design workbench, where FreeCAD finds it
mkdir -p out/water
./build/bin/caustic info samples/water/scene.json --surface samples/water/ripple_surface.json
./build/bin/caustic render samples/water/scene.json --surface samples/water/ripple_surface.json \
  -o out/water/caustic.exr
echo
echo "outputs: $(pwd)/out/water/caustic.exr (linear W/mm^2) and $(pwd)/out/water/caustic.png"
