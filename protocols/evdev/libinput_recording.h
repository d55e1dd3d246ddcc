// protocols/evdev/libinput_recording.h: `libinput record` YAML recordings
// -> evdev descriptions and events.
//
// `libinput record` (libinput's tools/libinput-record.c; replayed by
// `libinput replay`) writes format version 1 as YAML
// (docs/formats/libinput-record.md has the grammar and where it was
// checked):
//
//   version: 1                      the format; changes only when
//   ndevices: 1                     incompatible, so other versions fail
//   libinput: {version: "1.22.1", git: "..."}
//   system: {os: "...", kernel: "...", dmi: "..."}
//   devices:
//   - node: /dev/input/event5
//     evdev:
//       name: "Atmel maXTouch Touchscreen"
//       id: [24, 0, 0, 0]             bus vendor product version (decimal)
//       codes:                        per event type, the supported codes
//         0: [0, 1, 2, 3, ..., 15]    EV_SYN (its codes: not kept, see below)
//         3: [0, 1, 47, 53, 54, 57]   EV_ABS
//       absinfo:                      per ABS code:
//         53: [0, 799, 0, 0, 0]       min max fuzz flat resolution
//       properties: [1]               INPUT_PROP_* numbers
//     udev: {...}  quirks: [...]  hid: [...]  libinput: {...}   (ignored)
//     events:
//     - evdev:                      one kernel frame, up to its SYN_REPORT
//       - [  0,      0,   3,  57,       0]   sec usec type code value
//     - libinput: [...]             libinput's own events (ignored)
//
// The result is the value the evemu reader gives (evemu_recording.h), so a
// replay cannot tell the formats apart: the description's bitmasks are
// built from the code lists (type 0 holds the supported types, i.e. the
// keys of `codes`; the EV_SYN code list itself is dropped), in the form
// CanonicalBitmasks() gives (evdev_device.h), and EvdevAbsInfo::value is 0
// (libinput record writes the value only in a comment).
//
// A file may hold several devices (`libinput record dev1 dev2`, --all).
// One is taken: the one `device_index` names, or by default the first
// whose codes include ABS_MT_POSITION_X (a multitouch device), else the
// first. Every device in the file is still checked. Event times are made
// relative to that device's first event (a multi-device file counts them
// from the start of the recording), as evemu's reader does; they must not
// go backwards.
//
// Unknown keys are ignored, as the format's man page asks. Errors are
// kParse with the file name, a 1-based line and column and the byte
// offset of the offending node (for a missing key, of the mapping that
// lacks it); kUnsupported for a format version other than 1; kOutOfRange
// for a `device_index` past the last device. yaml-cpp's own exceptions
// stay inside the reader and come out as these errors.
//
// Thread safety: plain values; the functions share no state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/result.h"
#include "protocols/evdev/evemu_recording.h"

namespace pb {

struct LibinputRecording {
  int64_t format_version = 0;    // `version:` (always 1 once parsed)
  int64_t declared_devices = 0;  // `ndevices:`; may exceed device_count in a
                                 // truncated file (libinput replay warns too)
  std::string libinput_version;  // `libinput: version:`, empty when absent
  size_t device_count = 0;       // entries under `devices:`
  size_t device_index = 0;       // the one `recording` holds, from 0
  std::string node;              // its `node:`, e.g. /dev/input/event5
  // Its description (has_description is true) and events; format_version
  // stays empty (that field names evemu versions).
  EvemuRecording recording;
};

// Parses `libinput record` YAML. `file_for_errors` names the source in
// errors. `device_index` picks a device (see above for the default).
Result<LibinputRecording> ParseLibinputRecording(
    std::string_view text, const std::string& file_for_errors,
    std::optional<size_t> device_index = std::nullopt);

// Reads and parses a file (errors carry its path).
Result<LibinputRecording> LoadLibinputRecording(
    const std::string& path, std::optional<size_t> device_index = std::nullopt);

// Writes `recording` as a one-device format 1 file laid out as libinput
// record writes it (flow lists, one `- evdev:` per SYN_REPORT), with `node`
// as the device node. Parsing the output gives back the description in
// CanonicalBitmasks() form and equal events, provided the description is
// one a kernel could give (codes up to KEY_MAX, an EvdevAbsInfo for every
// EV_ABS code) and the name is valid UTF-8. The libinput version is written
// as "posebridge".
std::string SerializeLibinputRecording(const EvemuRecording& recording,
                                       std::string_view node = "/dev/input/event0");

}  // namespace pb
