#!/usr/bin/env bash
# The newcomer's first command: installs the dependencies, builds posebridge,
# and captures key poses from the bundled virtual-puppet session into an
# ANVIL annotation plus its COLLADA animation (no hardware needed).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build
build/cli/posebridge capture --replay examples/virtual-puppet-wave.hid \
  -o out/wave.anvil --collada out/wave.dae
