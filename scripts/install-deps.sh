#!/usr/bin/env bash
# Installs the Debian 12 packages caustic needs (as root). Does nothing when all are present.
#
# usage: scripts/install-deps.sh [--main]
#   --main  only what building caustic and running the command line and the Python module
#           need (scripts/setup.sh); without it also what the test suite needs: FreeCAD,
#           admesh, Chromium, Xvfb, clang and its sanitizer runtime (scripts/test.sh)
set -euo pipefail

MAIN=(
  build-essential cmake git pkg-config
  libeigen3-dev nlohmann-json3-dev libcli11-dev googletest libgtest-dev libgmock-dev libbenchmark-dev
  libopenimageio-dev openimageio-tools libopencv-core-dev
  libocct-foundation-dev libocct-modeling-data-dev libocct-modeling-algorithms-dev
  libocct-data-exchange-dev libtbb-dev libopenmesh-dev
  libnlopt-cxx-dev libopenmpi-dev openmpi-bin
  python3 python3-dev pybind11-dev python3-pytest python3-numpy python3-matplotlib python3-pil
)
TESTS=(
  admesh freecad chromium xvfb xauth clang-format
  clang libclang-rt-14-dev libomp-dev   # the checking build: sanitizers, libFuzzer, OpenMP
)

PACKAGES=("${MAIN[@]}")
case "${1:-}" in
  --main) ;;
  "") PACKAGES+=("${TESTS[@]}") ;;
  -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
  *) echo "install-deps.sh: unknown argument $1 (expected --main or nothing)" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "installing: ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q "${missing[@]}"
