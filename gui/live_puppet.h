// gui/live_puppet.h: a puppet (or its replay) feeding the pose studio.
//
// The studio's frame loop calls Poll() once a frame: it takes what the
// device has ready without waiting, maps the newest frame onto the skeleton
// (devices/puppet_mapper.h, as `posebridge replay` does) and keeps, in
// order, the presses of the puppet's capture button (with the pose of the
// frame it went down in) and of its undo button, which the studio turns
// into key poses and undos. Opening goes through OpenDevice (simulators/open_device.h), so
// every URI that `posebridge capture --device` takes works here: a real
// puppet (hid:, hidraw:), a recording (replay:FILE) or sim:virtual-puppet.
//
// Thread safety: one thread (the studio's); the device's own reader thread
// is behind its queue.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/animation/pose.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"
#include "core/time.h"
#include "devices/input_device.h"
#include "devices/puppet_mapper.h"
#include "simulators/open_device.h"

namespace pb::gui {

// A press of one of the puppet's buttons.
struct PuppetPress {
  enum class Button { kCapture, kUndo };
  Button button = Button::kCapture;
  Pose pose;  // the pose of the frame the button went down in
};

class LivePuppet {
 public:
  // Opens `uri` for `skeleton` (borrowed: it must outlive the puppet).
  // Recordings and the virtual puppet play at `replay`'s pace.
  static Result<LivePuppet> Open(const std::string& uri, const Skeleton& skeleton,
                                 const ReplayOptions& replay = {});
  // The same with every option of OpenDevice (a mapping file for a DIY
  // board, the calibration, the filter); `options.reconnect_options.notify`
  // is the puppet's own (TakeNotes).
  static Result<LivePuppet> Open(const std::string& uri, const Skeleton& skeleton,
                                 OpenOptions options);

  LivePuppet(LivePuppet&&) noexcept;
  LivePuppet& operator=(LivePuppet&&) noexcept;
  ~LivePuppet();

  // Takes every event the device has ready, without waiting. Fails when the
  // device is lost or its joints do not map onto the skeleton (the message
  // names the joint); a replay's end is not a failure (ended()).
  Result<void> Poll();

  // The newest frame's pose, or nullopt before the first frame.
  const std::optional<Pose>& pose() const { return pose_; }
  // The presses since the last call, in order (capture before undo within
  // one frame).
  std::vector<PuppetPress> TakePresses();
  // A recording (or the virtual puppet's session) has played to its end.
  bool ended() const { return ended_; }
  // The puppet was unplugged and is waited for (it is opened again when it
  // comes back); pose() is nullopt meanwhile, so that a stale pose is not
  // keyed.
  bool away() const { return away_; }
  // What the device said of losses and returns since the last call
  // ("device unplugged at t=3.0 s; waiting for it", "back after 1.2 s").
  std::vector<std::string> TakeNotes();
  int64_t frames() const { return frames_; }
  const std::string& uri() const { return uri_; }

 private:
  LivePuppet() = default;

  std::string uri_;
  const Skeleton* skeleton_ = nullptr;
  std::unique_ptr<Clock> clock_;
  std::unique_ptr<InputDevice> device_;
  std::optional<PuppetMapper> mapper_;
  uint32_t mapped_generation_ = 0;
  std::optional<Pose> pose_;
  std::vector<PuppetPress> presses_;
  int64_t frames_ = 0;
  bool ended_ = false;
  bool away_ = false;
  bool had_layout_ = false;
  // Filled by the device's reconnect notices; shared with the callback the
  // device holds, so that moving the puppet leaves it valid.
  std::shared_ptr<std::vector<std::string>> notes_ =
      std::make_shared<std::vector<std::string>>();
};

}  // namespace pb::gui
