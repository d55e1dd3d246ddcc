// protocols/mapping/mapping_file.h: mapping files for DIY encoder boards.
//
// A board that is not a posebridge puppet (an Arduino or RP2040 with angle
// sensors, enumerating as an ordinary HID joystick/gamepad with X, Y, Z, Rx,
// Ry, Rz, sliders, dials) becomes a puppet through a mapping file: a short,
// commented, INI-like text that says which HID usage drives which joint and
// DOF, and how a logical value becomes an angle (sign, zero, offset, scale,
// wraparound of absolute encoders). The format, with a worked example for a
// board with six AS5600 sensors, is docs/devices/mapping-file.md;
// examples/as5600-six-axis.map is that example.
//
//   version = 1
//   [device]
//   vendor = 1209                  # hex, as lsusb prints it; optional
//   product = 0a56
//   [axis]
//   usage = generic-desktop:x      # or 0x01:0x30
//   joint = l_shoulder
//   dof = z                        # about the joint's local Z
//   sign = -1
//   zero = 2048                    # logical value at the rest pose
//   scale = 0.087890625            # degrees per logical unit, or "physical"
//   wrap = unwrap                  # none | unwrap | fold180
//
// ParseMappingFile checks the text alone; every error is kParse with the
// file, a 1-based line and column. What needs the device (does the
// descriptor have that usage?) is checked when a MappedHidDecoder binds
// (mapped_hid_decoder.h), and what needs the skeleton (does the joint
// exist?) by CheckMappingJoints; both report the line and column of the
// offending value too.
//
// Values only; the one OS access is LoadMappingFile (core/io/file.h).
// Thread safety: plain values, share freely once built.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"
#include "core/skeleton/skeleton.h"
#include "protocols/puppet/puppet_profile.h"

namespace pb {

// Where a value sits in the mapping file (1-based; 0 = not from a file).
struct MappingPos {
  int64_t line = 0;
  int64_t column = 0;
};

// How a logical value that wraps (an absolute single-turn encoder going
// from its logical maximum back to its minimum) becomes an angle.
enum class MappingWrap : uint8_t {
  kNone,     // no wrapping: angle is linear in the logical value
  kUnwrap,   // multi-turn: each sample moves less than half a turn from the
             // previous one, so a jump across the logical range's ends is a
             // crossing (4095 -> 0 is +1 count, not -4095)
  kFold180,  // the angle is folded into [-180, 180) degrees
};

// One HID usage that the mapping reads: which input value of the device.
struct MappingUsage {
  uint32_t usage = 0;                 // extended usage: page << 16 | id
  std::string text;                   // as written ("generic-desktop:x")
  std::optional<uint8_t> report_id;   // "report = N"; only this report
  int instance = 0;                   // "instance = N" (1-based) among the
                                      // matches, in descriptor order; 0 =
                                      // the usage must match exactly once
  MappingPos pos;                     // of the usage value
};

// An [axis] section: one HID value -> one DOF of one joint.
//   angle_deg = sign * (raw_deg(v) - raw_deg(zero)) + offset_deg
// where v is the logical value (unwrapped for kUnwrap), raw_deg(v) is
// v * scale_deg_per_unit, or the field's physical value in degrees when
// scale is "physical", and the raw_deg(zero) term is 0 when no zero is set.
// kFold180 then folds angle_deg into [-180, 180).
struct AxisMapping {
  MappingUsage usage;
  std::string joint;                  // skeleton joint name
  DofAxis axis = DofAxis::kX;         // about the joint's local axis
  int sign = 1;                       // +1 or -1 (default +1)
  std::optional<int64_t> zero;        // logical units; default: none
  double offset_deg = 0.0;            // degrees, after the sign (default 0),
                                      // |offset_deg| <= 3600
  // Degrees per logical unit, 0 < |scale| <= 360; nullopt = "physical"
  // (the descriptor's physical range and rotation unit). Required.
  std::optional<double> scale_deg_per_unit;
  MappingWrap wrap = MappingWrap::kNone;  // default none
  MappingPos section_pos, joint_pos, scale_pos, wrap_pos;
};

// A [button] section: one HID value -> one puppet button (held while the
// value is non-zero).
struct ButtonMapping {
  MappingUsage usage;
  uint32_t button_bit = 0;            // puppet::kButton* (capture, undo, ...)
  std::string action;                 // as written ("capture")
  MappingPos section_pos;
};

struct DeviceMapping {
  std::string file;                   // for error messages; may be empty
  int version = 1;
  // [device]: all optional. When given, a device must match them to be
  // decoded with this mapping (vendor and product IDs; name exactly).
  std::optional<uint16_t> vendor_id, product_id;
  std::optional<std::string> name;
  std::vector<AxisMapping> axes;      // in file order
  std::vector<ButtonMapping> buttons; // in file order

  // True when the [device] keys that are given equal these.
  bool MatchesDevice(uint16_t vendor, uint16_t product, std::string_view device_name) const;
  // "1209:0a56 'name'", the identity the file asks for ("any device" if none).
  std::string DescribeDevice() const;
  // An error about the value at `pos` in this file.
  Error ErrorAt(ErrorCode code, const MappingPos& pos, std::string message) const;
};

// Parses a mapping file. `file_for_errors` becomes DeviceMapping::file.
Result<DeviceMapping> ParseMappingFile(std::string_view text, const std::string& file_for_errors);

// ReadFile + ParseMappingFile.
Result<DeviceMapping> LoadMappingFile(const std::string& path);

// Checks every joint the mapping names against `skeleton`: kNotFound at the
// joint value's line and column, with the closest joint name when one is
// near (a typo).
Result<void> CheckMappingJoints(const DeviceMapping& mapping, const Skeleton& skeleton);

// "generic-desktop:x (0x01:0x30)" or "0xff00:0x0001" for messages.
std::string DescribeUsage(uint32_t usage);

}  // namespace pb
