// devices/filtered_device.h: the per-DOF One Euro filter stage, as an
// InputDevice around another one.
//
// FilteredDevice passes every event of the device it owns through, except
// that each JointFrame's DOF angles are filtered (one OneEuroFilter per DOF,
// timed by the frame's t_s). The filters start again whenever the layout
// generation or the number of DOFs changes. Raw reports (SetReportTap, what
// `posebridge record` writes) are not filtered: recordings stay raw, and
// filtering happens again on replay.
//
// When the filter is on by default is FilterOnByDefault() below; the rule
// and its reasons are in docs/devices/mapping-file.md ("Filtering").
//
// Ownership: owns the inner device. Thread safety: as the inner device (one
// thread calls Next()).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "devices/input_device.h"
#include "devices/one_euro_filter.h"

namespace pb {

enum class FilterMode : uint8_t {
  kAuto,  // FilterOnByDefault decides
  kOn,
  kOff,
};

struct FilterOptions {
  FilterMode mode = FilterMode::kAuto;
  OneEuroParams params;  // defaults: see one_euro_filter.h
};

// The default: on for live hardware (hid:, hidraw:) and for every device
// decoded through a mapping file, live or replayed (its angles are raw
// encoder counts); off for replays of posebridge-profile recordings and the
// simulator, so that a replay gives back the recorded angles exactly.
bool FilterOnByDefault(bool is_live_hardware, bool is_mapped);

class FilteredDevice final : public InputDevice {
 public:
  // Precondition: ValidateOneEuroParams(params) succeeds; `inner` not null.
  FilteredDevice(std::unique_ptr<InputDevice> inner, OneEuroParams params);

  const DeviceInfo& info() const override { return inner_->info(); }
  Result<std::optional<DeviceEvent>> Next(std::chrono::microseconds timeout) override;
  const PuppetLayout* joint_layout() const override { return inner_->joint_layout(); }
  uint32_t layout_generation() const override { return inner_->layout_generation(); }
  DeviceStats stats() const override { return inner_->stats(); }
  std::span<const uint8_t> report_descriptor() const override {
    return inner_->report_descriptor();
  }
  void SetReportTap(ReportTap tap) override { inner_->SetReportTap(std::move(tap)); }

  const OneEuroParams& params() const { return params_; }

 private:
  std::unique_ptr<InputDevice> inner_;
  OneEuroParams params_;
  DofFilterBank bank_;
  std::optional<uint32_t> generation_;
};

}  // namespace pb
