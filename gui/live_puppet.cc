#include "gui/live_puppet.h"

#include <chrono>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include "devices/steady_clock.h"
#include "protocols/puppet/puppet_profile.h"

namespace pb::gui {

Result<LivePuppet> LivePuppet::Open(const std::string& uri, const Skeleton& skeleton,
                                    const ReplayOptions& replay) {
  OpenOptions options;
  options.replay = replay;
  return Open(uri, skeleton, std::move(options));
}

Result<LivePuppet> LivePuppet::Open(const std::string& uri, const Skeleton& skeleton,
                                    OpenOptions options) {
  LivePuppet puppet;
  puppet.uri_ = uri;
  puppet.skeleton_ = &skeleton;
  puppet.clock_ = std::make_unique<SteadyClock>();
  options.reconnect_options.notify = [notes = puppet.notes_](const std::string& note) {
    // The device speaks to a terminal ("... (Ctrl-C stops)"); the studio
    // is closed with its window.
    constexpr std::string_view kTerminal = " (Ctrl-C stops)";
    std::string text = note;
    if (const size_t at = text.find(kTerminal); at != std::string::npos) {
      text.erase(at, kTerminal.size());
    }
    notes->push_back(std::move(text));
  };
  auto device = OpenDevice(uri, *puppet.clock_, options);
  if (!device) return Fail(device.error());
  puppet.device_ = std::move(*device);
  return puppet;
}

LivePuppet::LivePuppet(LivePuppet&&) noexcept = default;
LivePuppet& LivePuppet::operator=(LivePuppet&&) noexcept = default;
LivePuppet::~LivePuppet() = default;

Result<void> LivePuppet::Poll() {
  // A bounded number of events a frame, so that a device flooding its
  // queue cannot stall the window; the rest wait for the next frame.
  for (int taken = 0; !ended_ && taken < 4096; ++taken) {
    auto event = device_->Next(std::chrono::microseconds(0));
    if (!event) return Fail(event.error());
    // While a live puppet is unplugged, the device (a ReconnectingDevice)
    // has no layout: nothing it showed is current.
    if (device_->joint_layout() != nullptr) {
      had_layout_ = true;
      away_ = false;
    } else if (had_layout_ && !away_) {
      away_ = true;
      pose_.reset();
      mapper_.reset();
    }
    if (!event->has_value()) return {};
    if (std::holds_alternative<EndOfStream>(**event)) {
      ended_ = true;
      return {};
    }
    if (const auto* lost = std::get_if<DeviceLost>(&**event)) return Fail(lost->error);
    const JointFrame& f = std::get<JointFrame>(**event);
    if (!mapper_ || mapped_generation_ != f.layout_generation) {
      const PuppetLayout* layout = device_->joint_layout();
      if (layout == nullptr) continue;  // no joint directory yet
      auto mapper = PuppetMapper::Create(*skeleton_, *layout);
      if (!mapper) return Fail(mapper.error());
      mapper_ = std::move(*mapper);
      mapped_generation_ = f.layout_generation;
    }
    Pose pose = pose_ ? *pose_ : Pose::Rest(*skeleton_);
    if (!mapper_->Apply(f.frame, &pose)) continue;  // a frame that does not fit the layout
    if (f.buttons_pressed & puppet::kButtonCapture) {
      presses_.push_back(PuppetPress{PuppetPress::Button::kCapture, pose});
    }
    if (f.buttons_pressed & puppet::kButtonUndo) {
      presses_.push_back(PuppetPress{PuppetPress::Button::kUndo, pose});
    }
    pose_ = std::move(pose);
    ++frames_;
  }
  return {};
}

std::vector<std::string> LivePuppet::TakeNotes() { return std::exchange(*notes_, {}); }

std::vector<PuppetPress> LivePuppet::TakePresses() { return std::exchange(presses_, {}); }

}  // namespace pb::gui
