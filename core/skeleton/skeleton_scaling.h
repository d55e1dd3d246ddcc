// core/skeleton/skeleton_scaling.h: a skeleton resized to one speaker.
//
// Annotators pose the default humanoid (a 1.75 m adult) over videos of
// speakers of every size; scaling the skeleton to the speaker makes the
// puppet's hands land where the speaker's are. ScaleToSpeaker() works on the
// editable RawSkeleton and returns a new one (pass it to BuildSkeleton()):
//
//   1. Every rest translation (roots included) and every chain's effector
//      offset is multiplied by height_m / source_height_m. Rest rotations,
//      joint limits, names and chains are kept: angles do not change with
//      size.
//   2. Each segment length given overrides that segment on both sides,
//      keeping its direction (joint centre to joint centre, H-Anim names):
//        upper_arm_m       l_shoulder -> l_elbow   (the l_elbow translation)
//        forearm_m         l_elbow    -> l_wrist
//        hand_m            l_wrist    -> the end effector of the chains that
//                                        end at l_wrist (the middle of the
//                                        hand, 0.08 m on the default
//                                        humanoid; not the full hand length)
//        thigh_m           l_hip      -> l_knee
//        shank_m           l_knee     -> l_ankle
//        shoulder_width_m  between the l_shoulder and r_shoulder centres
//                                        (moved apart symmetrically about
//                                        their midpoint; they must share a
//                                        parent)
//        hip_width_m       between the l_hip and r_hip centres (likewise)
//      and the same for r_.
//   3. When thigh_m or shank_m is given, the first root is raised or lowered
//      so that the lower ankle keeps its height above the floor (model Y)
//      from step 1: the feet stay on the ground and the trunk, scaled by
//      height only, rides on the new legs (so the stature then differs from
//      height_m by the change in leg length).
//
// Validation: height_m and source_height_m must be finite and > 0, and each
// given length finite and > 0 (kInvalidArgument). Values no person has are
// refused with kOutOfRange: height_m outside [0.4, 2.8] m, or a segment
// outside [0.5, 2] times its height-scaled length; the message says when the
// number looks like centimetres, millimetres or inches. A measurement whose
// joints the skeleton lacks fails with kNotFound, a zero-length source
// segment or shoulders (hips) with different parents with kUnsupported.
//
// Ownership: borrows the source, returns a new RawSkeleton by value.
// Thread safety: a pure function; call from any thread.
#pragma once

#include <optional>

#include "core/result.h"
#include "core/skeleton/raw_skeleton.h"

namespace pb {

// The stature of the default humanoid (core/skeleton/default_humanoid.h).
inline constexpr double kDefaultHumanoidHeight_m = 1.75;

// A speaker's body measurements, metres. Only height_m is required; each
// segment applies to both sides (joint centre to joint centre).
struct SpeakerMeasurements {
  double height_m = 0.0;                   // stature, floor to top of head
  std::optional<double> upper_arm_m;       // shoulder -> elbow
  std::optional<double> forearm_m;         // elbow -> wrist
  std::optional<double> hand_m;            // wrist -> middle of the hand (arm effector)
  std::optional<double> thigh_m;           // hip -> knee
  std::optional<double> shank_m;           // knee -> ankle
  std::optional<double> shoulder_width_m;  // between the shoulder joint centres
  std::optional<double> hip_width_m;       // between the hip joint centres
};

// `source` resized to `speaker` (see above). `source_height_m` is the
// stature the source skeleton stands for (default: the default humanoid's).
Result<RawSkeleton> ScaleToSpeaker(const RawSkeleton& source, const SpeakerMeasurements& speaker,
                                   double source_height_m = kDefaultHumanoidHeight_m);

}  // namespace pb
