// cli/touch_mix.h: `posebridge replay PUPPET --touch TOUCH.evemu`, a touch
// recording's gestures mixed into a puppet replay by the pose mixer
// (devices/pose_mixer.h, docs/devices/several-sources.md).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/animation/pose.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"
#include "core/view/camera.h"
#include "devices/evdev_touch_device.h"
#include "devices/pose_mixer.h"
#include "devices/touch_gestures.h"
#include "devices/tuio_listener.h"
#include "protocols/evdev/mt_frame_assembler.h"

namespace pb::cli {

class Args;

// --mix RULE (ownership, last-writer, priority), --owner REGION=SOURCE,...
// and --priority SOURCE=N,... set the rules; the sources are "puppet" and
// "touch". The default: ownership, the chains the gestures can move (the
// arms) to the touch, the rest to the puppet.
// `touch_chains`: the chains the touch gestures can move, which the touch
// owns by default.
Result<MixConfig> MixConfigFromArgs(const Args& args, const std::vector<std::string>& touch_chains);
class TouchMix {
 public:
  // `source`: an evemu recording (with --desc for an events-only file),
  // or a live tuio: or evdev: URI (with --surface-mm, --grab as for replay).
  static Result<std::unique_ptr<TouchMix>> Create(const std::string& source, const Args& args,
                                                  const Skeleton& skeleton);
  ~TouchMix();
  // Feeds the touch frames up to t_s (a live source: those that have
  // arrived), then the puppet's pose at t_s; returns the mixed pose.
  Result<const Pose*> Puppet(const Pose& pose, double t_s);
  // "; touch (SOURCE): N of M frames used, ...; mixed by RULE (body: puppet, ...)".
  std::string Summary() const;

 private:
  TouchMix(PoseMixer mixer, TouchGestureMapper mapper);
  Result<void> FeedTouch(const TouchFrame& frame, double t_s);

  PoseMixer mixer_;
  TouchGestureMapper mapper_;
  TouchAxes axes_;
  Camera camera_;
  std::vector<TouchFrame> frames_;  // a recording's, by time
  size_t next_ = 0;
  std::unique_ptr<TuioListener> tuio_;      // or a live source
  std::unique_ptr<EvdevTouchDevice> evdev_;
  int64_t seen_ = 0, used_ = 0, events_ = 0;
  std::string source_;
  MixRule rule_ = MixRule::kOwnership;
};

}  // namespace pb::cli
