#!/usr/bin/env bash
# The whole test suite: builds posebridge twice, a normal build and one with
# AddressSanitizer + UndefinedBehaviorSanitizer, and runs every test in both,
# with a fixed-seed libFuzzer smoke run of each parser in between.
# Installs the test programs (xmllint, Blender) first when run as root;
# tests whose program or ../shared/data is missing skip with a message.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $(id -u) -eq 0 ]]; then
  scripts/install-deps.sh --test
fi
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

# A short libFuzzer smoke run of every parser and decoder.
scripts/fuzz.sh --smoke

cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DPB_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure -j"$jobs"
