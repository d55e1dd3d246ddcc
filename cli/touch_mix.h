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
#include "devices/pose_mixer.h"
#include "devices/touch_gestures.h"
#include "protocols/evdev/mt_frame_assembler.h"

namespace pb::cli {

class Args;

// --mix RULE (ownership, last-writer, priority), --owner REGION=SOURCE,...
// and --priority SOURCE=N,... set the rules; the sources are "puppet" and
// "touch". The default: ownership, the arms to the touch, the rest to the
// puppet.
Result<MixConfig> MixConfigFromArgs(const Args& args);
class TouchMix {
 public:
  static Result<std::unique_ptr<TouchMix>> Create(const std::string& path, const Args& args,
                                                  const Skeleton& skeleton);
  // Feeds the touch frames up to t_s, then the puppet's pose at t_s;
  // returns the mixed pose.
  Result<const Pose*> Puppet(const Pose& pose, double t_s);
  // "; touch (FILE): N of M frames used, ...; mixed by RULE (body: puppet, ...)".
  std::string Summary() const;

 private:
  TouchMix(const Skeleton& skeleton, PoseMixer mixer, TouchGestureMapper mapper,
           MtFrameAssembler assembler);
  const Skeleton* skeleton_;
  PoseMixer mixer_;
  TouchGestureMapper mapper_;
  MtFrameAssembler assembler_;
  Camera camera_;
  std::vector<TouchFrame> frames_;
  size_t next_ = 0;
  int64_t events_ = 0;
  std::string path_;
  MixRule rule_ = MixRule::kOwnership;
};

}  // namespace pb::cli
