#include "core/animation/key_pose_track.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/animation/interpolation.h"

namespace pb {

Result<size_t> KeyPoseTrack::Insert(const Skeleton& skeleton, KeyPose key) {
  if (!std::isfinite(key.time_s)) {
    return Fail(ErrorCode::kInvalidArgument, "key pose time is not finite");
  }
  const auto n = static_cast<size_t>(skeleton.num_joints());
  if (key.pose.local_rotations.size() != n) {
    return Fail(ErrorCode::kInvalidArgument,
                "key pose at t=" + std::to_string(key.time_s) + " has " +
                    std::to_string(key.pose.local_rotations.size()) +
                    " joint rotations, the skeleton has " + std::to_string(n));
  }
  for (size_t j = 0; j < n; ++j) {
    Quat& q = key.pose.local_rotations[j];
    if (!IsUnit(q)) {
      return Fail(ErrorCode::kInvalidArgument,
                  "key pose at t=" + std::to_string(key.time_s) + ": joint '" +
                      skeleton.name(static_cast<int>(j)) +
                      "' has a rotation of length " + std::to_string(q.norm()) +
                      ", not a unit quaternion");
    }
    // Normalize only what is not already unit to rounding: renormalizing a
    // unit quaternion can move its last bit, and a key must survive a
    // write/read cycle through a file bit for bit.
    if (std::abs(q.squaredNorm() - 1.0) > 1e-14) q.normalize();
    q = Canonicalize(q);
  }
  if (!key.pose.root_translation_m.allFinite()) {
    return Fail(ErrorCode::kInvalidArgument, "key pose root translation is not finite");
  }
  auto it = std::lower_bound(
      keys_.begin(), keys_.end(), key.time_s,
      [](const KeyPose& k, double t) { return k.time_s < t; });
  const auto index = static_cast<size_t>(it - keys_.begin());
  if (it != keys_.end() && it->time_s == key.time_s) {
    *it = std::move(key);
  } else {
    keys_.insert(it, std::move(key));
  }
  return index;
}

bool KeyPoseTrack::Remove(size_t index) {
  if (index >= keys_.size()) return false;
  keys_.erase(keys_.begin() + static_cast<std::ptrdiff_t>(index));
  return true;
}

void SlerpPoses(const Pose& a, const Pose& b, double t, Pose* out) {
  const size_t n = a.local_rotations.size();
  if (out->local_rotations.size() != n) out->local_rotations.resize(n);
  for (size_t j = 0; j < n; ++j) {
    out->local_rotations[j] = SlerpShortest(a.local_rotations[j], b.local_rotations[j], t);
  }
  out->root_translation_m =
      a.root_translation_m + t * (b.root_translation_m - a.root_translation_m);
}

Pose SlerpPoses(const Pose& a, const Pose& b, double t) {
  Pose out;
  SlerpPoses(a, b, t, &out);
  return out;
}

Result<void> KeyPoseTrack::CheckFits(const Skeleton& skeleton) const {
  if (keys_.empty()) {
    return Fail(ErrorCode::kInvalidArgument, "the key-pose track has no key");
  }
  if (keys_.front().pose.local_rotations.size() !=
      static_cast<size_t>(skeleton.num_joints())) {
    return Fail(ErrorCode::kInvalidArgument,
                "the key-pose track does not fit the skeleton");
  }
  return {};
}

Result<void> KeyPoseTrack::Sample(const Skeleton& skeleton, double time_s,
                                  Interpolation interpolation, Pose* out) const {
  if (auto fits = CheckFits(skeleton); !fits) return fits;
  if (!std::isfinite(time_s)) {
    return Fail(ErrorCode::kInvalidArgument, "sample time is not finite");
  }
  InterpolateKeys(keys_, time_s, interpolation, out);
  return {};
}

Result<Pose> KeyPoseTrack::Sample(const Skeleton& skeleton, double time_s,
                                  Interpolation interpolation) const {
  Pose pose;
  if (auto r = Sample(skeleton, time_s, interpolation, &pose); !r) return Fail(r.error());
  return pose;
}

Result<Pose> KeyPoseTrack::Sample(const Skeleton& skeleton, double time_s) const {
  return Sample(skeleton, time_s, interpolation_);
}

}  // namespace pb
