// core/animation/key_pose_track.h: key poses in time, and what lies between.
//
// An annotator sets a few key poses; everything in between is interpolated
// and never stored. A KeyPoseTrack keeps its keys sorted by time with at most
// one key per time, and names the interpolator that fills the spans between
// them (its own default, or one passed per call; see Interpolation below and
// core/animation/interpolation.h for the curves and a streaming sampler).
//
// Locality: with kSlerp and kNlerp each span depends only on its two keys, so
// inserting a key between two others changes only the in-betweens on either
// side of it (the property the original ANVIL pose work relied on). kSpline
// also looks one key further on each side (for the key velocities), so an
// inserted key changes the two spans beside it and the next span on each
// side; nothing further away moves.
//
// Before the first key the track holds the first key's pose, after the last
// key the last one's. Thread safety: a plain value; no shared state. Const
// methods may run concurrently.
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

// How the pose between two keys is computed. Names for files and the command
// line: InterpolationName() / ParseInterpolation() in interpolation.h.
enum class Interpolation {
  // "slerp": shortest-arc SLERP per joint, constant angular speed within a
  // span; root translation linear. C0: the velocity jumps at every key.
  kSlerp,
  // "nlerp": normalized linear interpolation on the short arc; cheaper, the
  // same path as SLERP but not at constant speed (across a 180-degree span
  // it turns twice as fast in the middle as at the ends); root translation
  // linear. C0.
  kNlerp,
  // "spline": a C1 cubic quaternion spline through every key (the cumulative
  // Bezier form of Kim, Kim and Shin 1995) with Catmull-Rom-like key angular
  // velocities, zero at the first and last key; root translation a C1 cubic
  // Hermite spline with the same rule. The angular velocity is continuous at
  // the keys, and across the holds before and after the track.
  kSpline,
};

class KeyPoseTrack {
 public:
  std::span<const KeyPose> keys() const { return keys_; }
  bool empty() const { return keys_.empty(); }
  size_t size() const { return keys_.size(); }

  // The track's interpolator, used when Sample() is not given one. Default
  // kSlerp.
  Interpolation interpolation() const { return interpolation_; }
  void set_interpolation(Interpolation interpolation) { interpolation_ = interpolation; }

  // Inserts `key`, or replaces the key at exactly the same time. Fails with
  // kInvalidArgument when the pose does not fit `skeleton` (joint count), a
  // rotation is zero, non-finite or not of unit length (within 1e-6), or the
  // time is not finite. Stored rotations are canonical (w >= 0) and unit
  // (renormalized only when off by more than rounding).
  Result<size_t> Insert(const Skeleton& skeleton, KeyPose key);

  // Removes the key at `index`. Returns false when there is no such key.
  bool Remove(size_t index);

  // Succeeds when the track can be sampled for `skeleton`: it has a key and
  // its poses have the skeleton's joint count (kInvalidArgument otherwise).
  Result<void> CheckFits(const Skeleton& skeleton) const;

  // The pose at `time_s`, with the track's interpolator or the one given.
  // Requires a non-empty track whose poses fit `skeleton` (Insert guarantees
  // it) and a finite time; fails with kInvalidArgument otherwise. Output
  // rotations are unit quaternions; their sign is not canonical.
  Result<Pose> Sample(const Skeleton& skeleton, double time_s) const;
  Result<Pose> Sample(const Skeleton& skeleton, double time_s,
                      Interpolation interpolation) const;
  // The same into `out`, which is resized only when its size differs, so a
  // reused Pose costs no allocation. `out` is unchanged on failure. Each call
  // is independent (no cache); for long runs of samples PoseSampler
  // (interpolation.h) reuses the per-span coefficients and is faster.
  Result<void> Sample(const Skeleton& skeleton, double time_s, Interpolation interpolation,
                      Pose* out) const;

 private:
  std::vector<KeyPose> keys_;
  Interpolation interpolation_ = Interpolation::kSlerp;
};

// Blends two poses of the same skeleton: rotations by shortest-arc SLERP,
// root translation linearly. t in [0, 1].
Pose SlerpPoses(const Pose& a, const Pose& b, double t);
// The same into `out` (resized only when its size differs).
void SlerpPoses(const Pose& a, const Pose& b, double t, Pose* out);

}  // namespace pb
