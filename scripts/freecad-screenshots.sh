#!/usr/bin/env bash
# Takes the screenshots of docs/freecad.md: FreeCAD's GUI under Xvfb runs the workbench's
# session (tests/plugin/freecad/gui_session.py) on samples/freecad/ring.png with a 16 x 16
# refractor (and, when built with tolerance/, a 100-trial tolerance study of it), and saves
# docs/images/freecad_*.png (reduced to 128 colours to stay small).
# Needs a build (scripts/build.sh); installs the workbench into a temporary HOME.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
home="$(mktemp -d)"
trap 'rm -rf "$home"' EXIT
HOME="$home" "$root/scripts/install-freecad.sh" --build-dir "$root/build" >/dev/null
mkdir -p "$root/docs/images"
HOME="$home" TMPDIR="$home" QTWEBENGINE_DISABLE_SANDBOX=1 \
  CAUSTIC_GUI_TARGET="$root/samples/freecad/ring.png" CAUSTIC_GUI_SHOTS="$root/docs/images" \
  CAUSTIC_GUI_TRIALS=100 \
  CAUSTIC_GUI_PARAMS='{"control_points": 16, "resolution_x": 64, "resolution_y": 64,
                       "samples_per_patch": 256, "iterations": 1500}' \
  xvfb-run -a -s "-screen 0 1280x900x24" freecad "$root/tests/plugin/freecad/gui_session.py"
/usr/bin/python3 - "$root"/docs/images/freecad_*.png <<'PY'
import os, sys
from PIL import Image
for path in sys.argv[1:]:
    Image.open(path).convert("RGB").quantize(colors=128).save(path, optimize=True)
    print("%s: %d KB" % (os.path.relpath(path), os.path.getsize(path) // 1024))
PY
