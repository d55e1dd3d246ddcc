#include "core/animation/key_pose_track.h"

#include <algorithm>
#include <cmath>
#include <string>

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

Pose SlerpPoses(const Pose& a, const Pose& b, double t) {
  Pose out;
  out.local_rotations.resize(a.local_rotations.size());
  for (size_t j = 0; j < a.local_rotations.size(); ++j) {
    out.local_rotations[j] =
        SlerpShortest(a.local_rotations[j], b.local_rotations[j], t);
  }
  out.root_translation_m =
      a.root_translation_m + t * (b.root_translation_m - a.root_translation_m);
  return out;
}

Result<Pose> KeyPoseTrack::Sample(const Skeleton& skeleton, double time_s,
                                  Interpolation interpolation) const {
  if (keys_.empty()) {
    return Fail(ErrorCode::kInvalidArgument, "the key-pose track has no key");
  }
  if (keys_.front().pose.local_rotations.size() !=
      static_cast<size_t>(skeleton.num_joints())) {
    return Fail(ErrorCode::kInvalidArgument,
                "the key-pose track does not fit the skeleton");
  }
  if (!std::isfinite(time_s)) {
    return Fail(ErrorCode::kInvalidArgument, "sample time is not finite");
  }
  if (time_s <= keys_.front().time_s) return keys_.front().pose;
  if (time_s >= keys_.back().time_s) return keys_.back().pose;
  auto hi = std::upper_bound(
      keys_.begin(), keys_.end(), time_s,
      [](double t, const KeyPose& k) { return t < k.time_s; });
  auto lo = hi - 1;
  const double u = (time_s - lo->time_s) / (hi->time_s - lo->time_s);
  switch (interpolation) {
    case Interpolation::kSlerp:
      return SlerpPoses(lo->pose, hi->pose, u);
  }
  return Fail(ErrorCode::kUnsupported, "unknown interpolation");
}

}  // namespace pb
