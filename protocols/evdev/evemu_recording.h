// protocols/evdev/evemu_recording.h: evemu text recordings <-> evdev
// descriptions and events.
//
// evemu (evemu-describe / evemu-record / evemu-play) writes one line per
// item (docs/formats/evemu.md has the grammar and where it was checked):
//
//   # EVEMU 1.3                     format version (absent before 1.1)
//   N: Wacom ISDv4 E6 Finger        name
//   I: 0003 056a 00e6 0139          bus vendor product version (hex)
//   P: 02 00 00 00 00 00 00 00      property bitmask, 8 bytes a line
//   B: 03 03 00 00 00 00 80 e0 02   type, then that type's code bitmask
//   A: 35 0 2776 0 0 0              ABS code (hex), min max fuzz flat
//                                   [resolution] (5 fields before 1.2)
//   L: 00 1 / S: 00 0               LED / switch state (ignored)
//   E: 0.000001 0003 0039 0000      time, type, code (hex), value (decimal,
//                                   maybe zero-padded: -001)
//
// A file may hold the description, the events, or both (the upstream
// device collections keep a .desc next to an events-only .events file);
// MergeEvemu() joins the two. Timestamps are made relative: the first E:
// line is time 0, whatever its epoch (older evemu wrote absolute times).
//
// Errors are kParse with the file name, a 1-based line and column and the
// byte offset. Thread safety: plain values.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"
#include "protocols/evdev/evdev_device.h"

namespace pb {

struct EvemuRecording {
  // "1.3" etc. from the "# EVEMU" line; empty for a file without one
  // (format 1.0, or an events-only file).
  std::string format_version;
  bool has_description = false;  // an N:, I:, P:, B: or A: line was present
  EvdevDeviceInfo device;
  std::vector<EvdevEvent> events;  // in file order, times from the first
};

// Parses evemu text. `file_for_errors` names the source in errors.
Result<EvemuRecording> ParseEvemu(std::string_view text, const std::string& file_for_errors);

// Reads and parses a file (errors carry its path).
Result<EvemuRecording> LoadEvemu(const std::string& path);

// `description` with the events of `events` (for a .desc + .events pair).
// Fails with kInvalidArgument when `description` has no description.
Result<EvemuRecording> MergeEvemu(EvemuRecording description, EvemuRecording events);

// Writes format 1.3, which evemu-play reads: the description, then the
// events, times in seconds with 6 decimals. Parsing the output gives back
// an equal recording (format_version becomes "1.3").
std::string SerializeEvemu(const EvemuRecording& recording);

// Writes SerializeEvemu() atomically (core/io/file.h).
Result<void> SaveEvemu(const std::string& path, const EvemuRecording& recording);

}  // namespace pb
