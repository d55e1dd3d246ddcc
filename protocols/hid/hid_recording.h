// protocols/hid/hid_recording.h: hid-recorder text files <-> recorded devices.
//
// The hid-recorder text format is what hid-tools' `hid-recorder` writes and
// `hid-replay` / `hid-decode` read (see docs/formats/hid-recorder.md for the
// grammar and the upstream sources it was checked against):
//
//   # comment                      (decoded descriptor, per-event decoding)
//   D: 0                           (device number; selects the current device)
//   R: 110 05 01 09 02 ...         (report descriptor: length, hex bytes)
//   N: WACOM FT-0203-UV1.4-2       (name)
//   P: usb-0000:00:1d.0-1.8/input0 (physical path)
//   I: 3 056a 0061                 (bus, vendor ID, product ID; hex)
//   E: 0.000000 8 63 00 00 ...     (report: time since start, length, hex)
//
// ParseHidRecording keeps the source text, so SerializeHidRecording writes an
// unmodified parsed recording back byte for byte (comments, line order, the
// writer's timestamp style). Once `devices` differ from what was parsed, the
// whole file is regenerated from `devices` (comments and unknown lines are
// dropped; the seconds padding and line ending of the source are kept). A
// recording built in code is written in current hid-recorder style.
//
// Pure text <-> values; the only OS access is LoadHidRecording and
// SaveHidRecording, through core/io/file.h. Thread safety: plain values; a
// HidRecording may be copied and used from any thread (the preserved source
// is shared immutably between copies).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace pb {

struct HidRecordedReport {
  int64_t time_us = 0;         // since the recording's start (as written in the file)
  std::vector<uint8_t> bytes;  // the report, report ID first if the device uses IDs

  friend bool operator==(const HidRecordedReport&, const HidRecordedReport&) = default;
};

struct HidRecordedDevice {
  int device_number = 0;                            // D:
  std::string name;                                 // N:
  std::string phys;                                 // P:
  uint16_t bus = 3, vendor_id = 0, product_id = 0;  // I: (bus 3 = USB)
  std::vector<uint8_t> report_descriptor;           // R:
  std::vector<HidRecordedReport> reports;           // E:, in file order

  friend bool operator==(const HidRecordedDevice&, const HidRecordedDevice&) = default;
};

// Opaque: the parsed text and what it parsed to. Defined in hid_recording.cc.
struct HidRecordingSource;

struct HidRecording {
  std::vector<HidRecordedDevice> devices;  // in order of first appearance

  // Everything needed to write a parsed file back byte for byte. Set only by
  // ParseHidRecording; null for a recording built in code. Callers never look
  // inside; resetting it makes SerializeHidRecording use the current
  // hid-recorder style.
  std::shared_ptr<const HidRecordingSource> source = nullptr;

  // Equal devices; the preserved source text is not compared.
  friend bool operator==(const HidRecording& a, const HidRecording& b) {
    return a.devices == b.devices;
  }
};

// Parses hid-recorder text. Errors are kParse with file_for_errors, a 1-based
// line and column and byte_offset. Lines with an unknown single-letter prefix
// (e.g. hid-recorder's HID-BPF "B:" lines) are skipped like hid-replay does;
// any other line that is not blank, a comment or one of D: R: N: P: I: E: is
// an error. A text without any R: line is an error.
Result<HidRecording> ParseHidRecording(std::string_view text, const std::string& file_for_errors);

// ReadFile + ParseHidRecording.
Result<HidRecording> LoadHidRecording(const std::string& path);

// Checks that `recording` can be written and read back unchanged: unique,
// non-negative device numbers; names and phys without CR or LF; non-empty
// descriptors and reports; times in [0, 10^18) us. kInvalidArgument naming
// the device and report otherwise.
Result<void> ValidateHidRecording(const HidRecording& recording);

// The text of `recording`. Byte-identical to the parsed text when `devices`
// are unchanged since ParseHidRecording. Otherwise, per device: D:, R:, N:,
// P:, I:; then all devices' E: lines merged by time (each device's own order
// kept), with a "D: n" line before every run of one device's reports.
// Precondition: ValidateHidRecording(recording) succeeds.
std::string SerializeHidRecording(const HidRecording& recording);

// Validates, serializes and writes atomically (pb::WriteFileAtomic): on any
// error an existing file at `path` is left untouched.
Result<void> SaveHidRecording(const std::string& path, const HidRecording& recording);

}  // namespace pb
