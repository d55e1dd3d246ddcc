// tests/helpers/as5600_board.h: a DIY encoder board, in software, for tests.
//
// The board of docs/devices/mapping-file.md's worked example: a generic
// HID joystick (ours, written for the tests with DescriptorWriter) with two
// buttons and six 12-bit absolute axes X, Y, Z, Rx, Ry, Rz (logical
// 0..4095, one AS5600 each) in report ID 1, and the calibration of
// examples/as5600-six-axis.map. Board() scripts a left-arm motion in joint
// angles; Encode() turns angles into the counts the sensors would read
// (the inverse of the mapping), so a test can compare what comes out of
// the pipeline with the script.
//
// The shoulder twist (Y, zero 4000) crosses the encoders' 4095 -> 0
// boundary during the motion. examples/as5600-six-axis.hid is
// As5600Recording() (see tests/simulators/mapped_replay_test.cc).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "protocols/hid/descriptor_writer.h"
#include "protocols/hid/hid_recording.h"
#include "protocols/hid/report_descriptor.h"

namespace pb::testing {

inline constexpr int kAs5600Counts = 4096;
inline constexpr double kAs5600StepDeg = 360.0 / kAs5600Counts;
inline constexpr double kAs5600StepRad = 2.0 * std::numbers::pi / kAs5600Counts;
inline constexpr uint16_t kAs5600Vendor = 0x1209, kAs5600Product = 0x0002;
inline constexpr const char* kAs5600Name = "posebridge AS5600 arm";

// One sensor's calibration, as examples/as5600-six-axis.map declares it.
struct As5600Axis {
  const char* joint;
  char dof;         // 'x', 'y' or 'z'
  int sign;
  int zero;         // counts at the rest pose
  double offset_deg;
};

// X, Y, Z, Rx, Ry, Rz in report order.
inline constexpr std::array<As5600Axis, 6> kAs5600Axes = {{
    {"l_shoulder", 'z', +1, 1024, 0.0},  // X: abduction
    {"l_shoulder", 'y', -1, 4000, 0.0},  // Y: twist, unwrapped
    {"l_shoulder", 'x', -1, 2048, 0.0},  // Z: flexion
    {"l_elbow", 'x', -1, 300, 0.0},      // Rx: flexion (-X in the skeleton)
    {"l_wrist", 'y', +1, 3500, 0.0},     // Ry: pronation
    {"l_wrist", 'x', +1, 2048, 5.0},     // Rz: flexion, neutral at 5 degrees
}};

inline std::vector<uint8_t> As5600Descriptor() {
  DescriptorWriter w;
  w.UsagePage(hid::kPageGenericDesktop).Usage(0x04).Collection(hid::kCollectionApplication);
  w.ReportId(1);
  w.UsagePage(hid::kPageButton).UsageMinimum(1).UsageMaximum(2);
  w.LogicalMinimum(0).LogicalMaximum(1).ReportSize(1).ReportCount(2);
  w.Input(hid::kFlagVariable);
  w.ReportSize(6).ReportCount(1).Input(hid::kFlagConstant);  // padding
  w.UsagePage(hid::kPageGenericDesktop).Usage(0x01).Collection(hid::kCollectionPhysical);
  for (uint16_t u = 0x30; u <= 0x35; ++u) w.Usage(u);  // X Y Z Rx Ry Rz
  w.LogicalMinimum(0).LogicalMaximum(4095).ReportSize(12).ReportCount(6);
  w.Input(hid::kFlagVariable);
  w.EndCollection();
  w.EndCollection();
  return w.bytes();
}

// Report 1: buttons in bits 0-1 of the first payload byte, then six 12-bit
// little-endian values, packed by hand (independent of InsertField).
inline std::vector<uint8_t> As5600Report(const std::array<int, 6>& counts, uint32_t buttons) {
  std::vector<uint8_t> r(1 + 1 + 9, 0);
  r[0] = 1;
  r[1] = static_cast<uint8_t>(buttons & 0x3);
  for (size_t i = 0; i < counts.size(); ++i) {
    const auto v = static_cast<uint32_t>(counts[i]) & 0xFFF;
    for (uint32_t b = 0; b < 12; ++b) {
      const size_t bit = 12 * i + b;  // from the first axis byte
      if (v >> b & 1u) r[2 + bit / 8] = static_cast<uint8_t>(r[2 + bit / 8] | (1u << (bit % 8)));
    }
  }
  return r;
}

// The count a sensor reads at `angle_deg` (the inverse of the mapping:
// angle = sign * (count - zero) * step + offset), wrapped into 0..4095.
inline int As5600Encode(const As5600Axis& a, double angle_deg) {
  const long c = std::lround(a.zero + a.sign * (angle_deg - a.offset_deg) / kAs5600StepDeg);
  return static_cast<int>(((c % kAs5600Counts) + kAs5600Counts) % kAs5600Counts);
}

// The scripted motion, degrees per axis (report order) at `t_s`: rest,
// raise and twist the arm, bend elbow and wrist (0.5 -> 1.5 s), hold
// (1.5 -> 2.5 s), back to rest (2.5 -> 3.0 s).
inline std::array<double, 6> As5600ScriptDeg(double t_s) {
  const std::array<double, 6> rest = {0, 0, 0, 0, 0, 5};
  const std::array<double, 6> held = {75, -60, -20, -90, 40, -10};
  double u = 0.0;
  if (t_s >= 0.5 && t_s < 1.5) u = (t_s - 0.5) / 1.0;
  if (t_s >= 1.5 && t_s < 2.5) u = 1.0;
  if (t_s >= 2.5 && t_s < 3.0) u = 1.0 - (t_s - 2.5) / 0.5;
  std::array<double, 6> out{};
  for (size_t i = 0; i < out.size(); ++i) out[i] = rest[i] + u * (held[i] - rest[i]);
  return out;
}

// The capture button is down for three frames from 2.4 s.
inline constexpr double kAs5600CaptureAtS = 2.4;
inline constexpr double kAs5600RateHz = 100.0;

// 3 s at 100 Hz (301 reports), as a hid-recorder recording.
inline HidRecording As5600Recording() {
  HidRecordedDevice d;
  d.name = kAs5600Name;
  d.phys = "usb-posebridge-test/as5600-arm";
  d.vendor_id = kAs5600Vendor;
  d.product_id = kAs5600Product;
  d.report_descriptor = As5600Descriptor();
  for (int k = 0; k <= 300; ++k) {
    const double t = k / kAs5600RateHz;
    const auto deg = As5600ScriptDeg(t);
    std::array<int, 6> counts{};
    for (size_t i = 0; i < counts.size(); ++i) counts[i] = As5600Encode(kAs5600Axes[i], deg[i]);
    const int capture_frame = static_cast<int>(std::lround(kAs5600CaptureAtS * kAs5600RateHz));
    const uint32_t buttons = (k >= capture_frame && k < capture_frame + 3) ? 1u : 0u;
    d.reports.push_back({static_cast<int64_t>(k) * 10000, As5600Report(counts, buttons)});
  }
  HidRecording rec;
  rec.devices.push_back(std::move(d));
  return rec;
}

}  // namespace pb::testing
