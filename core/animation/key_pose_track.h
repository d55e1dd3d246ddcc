// core/animation/key_pose_track.h: key poses in time, and what lies between.
//
// An annotator sets a few key poses; everything in between is interpolated
// and never stored. A KeyPoseTrack keeps its keys sorted by time with at most
// one key per time. Interpolation is piecewise between neighbouring keys, so
// inserting a key between two others changes only the in-betweens on either
// side of it (the property the original ANVIL pose work relied on).
//
// Before the first key the track holds the first key's pose, after the last
// key the last one's. Thread safety: a plain value; no shared state.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/animation/pose.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct KeyPose {
  double time_s = 0.0;  // media time of the key, seconds
  int64_t frame = 0;    // video frame number at time_s (as the annotator saw it)
  Pose pose;
};

enum class Interpolation {
  kSlerp,  // shortest-arc SLERP per joint, constant angular speed; lerp root
};

class KeyPoseTrack {
 public:
  std::span<const KeyPose> keys() const { return keys_; }
  bool empty() const { return keys_.empty(); }
  size_t size() const { return keys_.size(); }

  // Inserts `key`, or replaces the key at exactly the same time. Fails with
  // kInvalidArgument when the pose does not fit `skeleton` (joint count), a
  // rotation is zero, non-finite or not of unit length (within 1e-6), or the
  // time is not finite. Stored rotations are canonical (w >= 0) and unit
  // (renormalized only when off by more than rounding).
  Result<size_t> Insert(const Skeleton& skeleton, KeyPose key);

  // Removes the key at `index`. Returns false when there is no such key.
  bool Remove(size_t index);

  // The pose at `time_s`. Requires a non-empty track whose poses fit
  // `skeleton` (Insert guarantees it); fails with kInvalidArgument otherwise.
  Result<Pose> Sample(const Skeleton& skeleton, double time_s,
                      Interpolation interpolation = Interpolation::kSlerp) const;

 private:
  std::vector<KeyPose> keys_;
};

// Blends two poses of the same skeleton: rotations by shortest-arc SLERP,
// root translation linearly. t in [0, 1].
Pose SlerpPoses(const Pose& a, const Pose& b, double t);

}  // namespace pb
