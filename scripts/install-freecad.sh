#!/usr/bin/env bash
# Installs the Caustic Design workbench where FreeCAD finds it: a folder CausticDesign in the
# user Mod directory (FreeCAD 0.20 on Linux: ~/.local/share/FreeCAD/Mod) whose entries link
# back to this checkout (the workbench's sources, and the built Python module), so that a
# rebuild or an edit needs no reinstall.
#
# usage: scripts/install-freecad.sh [--mod-dir DIR] [--build-dir DIR] [--uninstall]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build"
mod=""
uninstall=0
while [ $# -gt 0 ]; do
  case "$1" in
    --mod-dir) mod="$2"; shift 2 ;;
    --build-dir) build="$(cd "$2" && pwd)"; shift 2 ;;
    --uninstall) uninstall=1; shift ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "install-freecad.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done

if [ -z "$mod" ]; then
  # Ask FreeCAD itself (it knows its version's user directory); fall back to 0.20's default.
  data="$(freecadcmd -c "import FreeCAD; print('CAUSTIC_USER_DIR=' + FreeCAD.getUserAppDataDir())" 2>/dev/null \
          | sed -n 's/^CAUSTIC_USER_DIR=//p' | tail -n 1 || true)"
  mod="${data:-$HOME/.local/share/FreeCAD/}Mod"
fi
target="$mod/CausticDesign"

if [ "$uninstall" = 1 ]; then
  rm -rf "$target"
  echo "removed $target"
  exit 0
fi

if ! ls "$build"/python/caustic/_caustic*.so >/dev/null 2>&1; then
  echo "install-freecad.sh: no Python module in $build/python/caustic: build first" \
       "(scripts/build.sh, with CAUSTIC_WITH_PYTHON=ON)" >&2
  exit 2
fi
mkdir -p "$target"
for entry in Init.py InitGui.py caustic_freecad; do
  ln -sfn "$root/plugin/freecad/$entry" "$target/$entry"
done
ln -sfn "$build/python/caustic" "$target/caustic"
echo "installed the Caustic Design workbench: $target"
