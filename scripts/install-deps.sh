#!/usr/bin/env bash
# Installs posebridge's build dependencies from Debian 12 packages.
#   scripts/install-deps.sh          build dependencies
#   scripts/install-deps.sh --test   also the programs the conformance tests
#                                    run (xmllint, Blender 3.4), the studio
#                                    test's X server (Xvfb) and what the fuzz
#                                    smoke run needs (clang, xxd)
#   scripts/install-deps.sh --fuzz   just the fuzzing tools
#   scripts/install-deps.sh --bench  also what bench/ links (Google Benchmark,
#                                    Orocos KDL, assimp; docs/benchmarks.md)
# Needs root (our machines run as root; elsewhere use sudo). Packages that
# are already installed are not fetched again.
set -euo pipefail

packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libpugixml-dev libfast-float-dev libexpected-dev nlohmann-json3-dev libyaml-cpp-dev
  libhidapi-dev libusb-1.0-0-dev libzip-dev liblo-dev libevdev-dev
  libosmesa6-dev libpng-dev libglfw3-dev libimgui-dev
  libgtest-dev libgmock-dev
)
case "${1:-}" in
  --test) packages+=(libxml2-utils blender libassimp-dev clang xxd xvfb xauth) ;;
  --fuzz) packages+=(clang xxd) ;;
  --bench) packages+=(libbenchmark-dev liborocos-kdl-dev libassimp-dev) ;;
esac

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "install-deps: need root to install: ${missing[*]}" >&2
  echo "install-deps: run: sudo $0 $*" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
