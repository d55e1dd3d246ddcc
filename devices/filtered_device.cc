#include "devices/filtered_device.h"

#include <cassert>

namespace pb {

bool FilterOnByDefault(bool is_live_hardware, bool is_mapped) {
  return is_live_hardware || is_mapped;
}

FilteredDevice::FilteredDevice(std::unique_ptr<InputDevice> inner, OneEuroParams params)
    : inner_(std::move(inner)), params_(params), bank_(params) {
  assert(inner_ != nullptr);
}

Result<std::optional<DeviceEvent>> FilteredDevice::Next(std::chrono::microseconds timeout) {
  auto ev = inner_->Next(timeout);
  if (!ev || !ev->has_value()) return ev;
  if (auto* f = std::get_if<JointFrame>(&**ev)) {
    if (generation_ != f->layout_generation) {
      bank_.Reset();
      generation_ = f->layout_generation;
    }
    bank_.Apply(f->t_s, f->frame.dof_angles_rad);
  }
  return ev;
}

}  // namespace pb
