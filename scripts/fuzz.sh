#!/usr/bin/env bash
# Builds the libFuzzer targets with Clang (ASan + UBSan) and runs each,
# seeded from examples/ and, when present, the real files in ../shared/data
# (copied into a temporary corpus, never into the repository).
#
#   scripts/fuzz.sh [SECONDS]   explore: random seed, SECONDS per target (20)
#   scripts/fuzz.sh --smoke     CI: seed 1 and a fixed number of runs, so a
#                               run that passes here passes on every machine
#                               (new findings come from exploring, then
#                               become unit tests)
set -euo pipefail
cd "$(dirname "$0")/.."
run=()
if [[ ${1:-} == --smoke ]]; then
  seconds=120
  mode=(-seed=1 -runs=20000)
  # libFuzzer adds the values a target compares, pointers among them, to its
  # dictionary, so with address randomization the same seed takes a
  # different path on every run. Without it, the run repeats exactly.
  if setarch "$(uname -m)" -R true 2>/dev/null; then
    run=(setarch "$(uname -m)" -R)
  else
    echo "fuzz: setarch -R is not available; the smoke runs may differ between runs"
  fi
else
  seconds=${1:-20}
  mode=()
fi
if [[ $(id -u) -eq 0 ]]; then scripts/install-deps.sh --fuzz; fi
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPB_BUILD_TESTS=OFF -DPB_BUILD_FUZZERS=ON -DPB_WITH_HIDAPI=OFF >/dev/null
targets=(hid_recording_fuzz report_descriptor_fuzz puppet_decoder_fuzz mapping_file_fuzz anvil_annotation_fuzz anvil_spec_fuzz collada_reader_fuzz eaf_reader_fuzz evemu_fuzz libinput_recording_fuzz tuio_fuzz calibration_file_fuzz pose_line_fuzz)
# The studio's script parser is in gui/, built only with OSMesa and libpng.
if cmake --build build-fuzz --target help | grep -q '^studio_script_fuzz:'; then
  targets+=(studio_script_fuzz)
else
  echo "fuzz: gui/ is not built (no OSMesa or libpng): studio_script_fuzz skipped"
fi
cmake --build build-fuzz -j"$(nproc)" --target "${targets[@]}"

shared=../shared/data
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
seed() {  # seed TARGET FILES...
  local dir="$corpus/$1"; shift
  mkdir -p "$dir"
  for f in "$@"; do [[ -f "$f" ]] && cp "$f" "$dir/" || true; done
}
seed hid_recording_fuzz examples/*.hid "$shared"/recordings/hid/*
seed report_descriptor_fuzz
if [[ -d "$shared/recordings/hid-descriptors" ]]; then
  for f in "$shared"/recordings/hid-descriptors/*.hex; do
    xxd -r -p "$f" > "$corpus/report_descriptor_fuzz/$(basename "$f" .hex).bin" 2>/dev/null || true
  done
fi
seed puppet_decoder_fuzz
seed mapping_file_fuzz examples/*.map
seed anvil_annotation_fuzz examples/*.anvil "$shared"/anvil/*/*.anvil
seed anvil_spec_fuzz examples/*.xml "$shared"/anvil/*/*.xml
seed collada_reader_fuzz examples/*.dae tests/fuzz/seeds/*.dae "$shared"/collada/*.dae "$shared"/collada/*/*.dae "$shared"/collada/*/*/*.dae
seed eaf_reader_fuzz tests/fuzz/seeds/*.eaf "$shared"/elan/*.eaf
seed calibration_file_fuzz examples/*.cal
seed evemu_fuzz "$shared"/recordings/evemu/*.e* "$shared"/recordings/evemu/*.desc
seed libinput_recording_fuzz examples/*.yml
seed tuio_fuzz
seed pose_line_fuzz tests/fuzz/seeds/*.jsonl
seed studio_script_fuzz tests/fuzz/seeds/*.script
# Two TUIO frames (a cursor down, then lifted), as tests/fuzz/tuio_fuzz.cc
# splits datagrams.
command -v python3 >/dev/null && python3 - "$corpus/tuio_fuzz/two-frames" <<'PY'
import struct, sys
def s(t):
    b = t.encode() + b"\0"
    return b + b"\0" * (-len(b) % 4)
def msg(types, *args):
    out = s("/tuio/2Dcur") + s("," + types)
    for t, a in zip(types, args):
        out += s(a) if t == "s" else struct.pack(">i" if t == "i" else ">f", a)
    return out
def bundle(*msgs):
    out = b"#bundle\0" + struct.pack(">II", 0, 1)
    for m in msgs:
        out += struct.pack(">i", len(m)) + m
    return out
a = bundle(msg("ss", "source", "fuzz@127.0.0.1"), msg("si", "alive", 1),
           msg("sifffff", "set", 1, 0.5, 0.25, 0.0, 0.0, 0.0), msg("si", "fseq", 1))
b = bundle(msg("s", "alive"), msg("si", "fseq", 2))
open(sys.argv[1], "wb").write(a + b"\n--\n" + b)
PY

log="$corpus/log"
for t in "${targets[@]}"; do
  echo "fuzz: $t for ${seconds}s"
  mkdir -p build-fuzz/artifacts
  if ! "${run[@]}" build-fuzz/tests/fuzz/"$t" "${mode[@]}" -max_total_time="$seconds" -timeout=10 \
      -rss_limit_mb=2048 -artifact_prefix=build-fuzz/artifacts/"$t"- \
      -print_final_stats=0 "$corpus/$t" >"$log" 2>&1; then
    # The report from its first error line on (the sanitizer's message and
    # stacks come before its shadow-byte map), without the dictionary
    # libFuzzer prints; the last lines when there is no error line.
    report=$(grep -v -e '^"' -e 'dictionary' "$log" |
      sed -n '/ERROR\|runtime error\|deadly signal/,$p' | head -n 80 || true)
    if [[ -n $report ]]; then echo "$report"; else tail -n 40 "$log" || true; fi
    echo "fuzz: $t failed; the input is in build-fuzz/artifacts/ (run the target on it to see the report)"
    exit 1
  fi
  tail -n 2 "$log"
done
echo "fuzz: ${#targets[@]} targets ran without a crash"
