// core/animation/interpolation.h: the curves between key poses, and a fast
// sampler for long runs of frames.
//
// The interpolators (enum Interpolation in key_pose_track.h; the curves are
// in docs/kinematics/interpolation.md):
//
//   "slerp"   per joint, shortest-arc SLERP between the two keys of a span:
//             the great arc at constant angular speed. Root translation
//             linear. Continuous (C0); the velocity jumps at every key.
//   "nlerp"   normalized lerp on the short arc: the same arc as SLERP at a
//             speed that varies within the span. Root linear. C0.
//   "spline"  a cubic quaternion spline through every key, in the cumulative
//             Bezier form of Kim, Kim and Shin ("A general construction
//             scheme for unit quaternion curves with simple high order
//             derivatives", SIGGRAPH 1995):
//               q(u) = q_i Exp(r1 b1(u)) Exp(r2 b2(u)) Exp(r3 b3(u)),
//               b1 = 1-(1-u)^3, b2 = 3u^2-2u^3, b3 = u^3, u in [0, 1],
//             with r1 = w_i h / 3, r3 = w_{i+1} h / 3 (h the span's length in
//             seconds) and r2 closing the span at key i+1. w_i is the key's
//             angular velocity (rad/s, in the key's own frame): the
//             three-point (Bessel) estimate from the neighbouring spans'
//             SLERP velocities v-, v+, weighted by the span lengths,
//               w_i = (h+ v- + h- v+) / (h- + h+),
//             limited in length to 3 min(|v-|, |v+|) so that very unevenly
//             spaced keys cannot make a span spin around (a joint at rest on
//             either side of a key stops at it); w is 0 at the first and the
//             last key, so the motion starts and ends at rest and is C1 into
//             the holds before and after the track. Both spans at a key use
//             the same w_i, so the angular velocity is continuous there (C1
//             in time, also for unevenly spaced keys); within a span the
//             curve is C2. The root translation is the cubic Hermite spline
//             with the same tangent rule (per vector, the same limit). The
//             spline may overshoot a key (and a joint limit) near fast
//             reversals; SLERP and NLERP never leave the arc between keys.
//
// Rotations in and out are unit quaternions (KeyPoseTrack::Insert rejects
// zero, non-finite and non-unit keys, so no NaN can arise here). Output signs
// are not canonical: compare rotations with AngleBetween().
//
// Ownership: PoseSampler borrows the track's keys (a span), which must
// outlive it and must not change while it is used; it owns only its cache of
// per-span coefficients. Thread safety: the free functions are pure; a
// PoseSampler mutates its cache in Sample(), so use one per thread.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/animation/key_pose_track.h"
#include "core/animation/pose.h"
#include "core/math/quat.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

inline constexpr std::array<Interpolation, 3> kAllInterpolations = {
    Interpolation::kSlerp, Interpolation::kNlerp, Interpolation::kSpline};

// "slerp", "nlerp", "spline": the names files and the command line use.
std::string_view InterpolationName(Interpolation interpolation);
// The inverse of InterpolationName (exact, lower case). kInvalidArgument
// naming the accepted names otherwise.
Result<Interpolation> ParseInterpolation(std::string_view name);
// "slerp|nlerp|spline" (for help texts), with another separator if given.
std::string InterpolationNames(std::string_view separator = "|");

// The rotation vector (unit axis times angle, radians) of unit `q`, angle in
// [0, pi]: the shorter way round, so q and -q give the same vector (except
// at exactly pi, where the axis and its opposite are the same rotation).
Vec3 RotationVector(const Quat& q);
// The unit quaternion of rotation vector `r` (any length; no NaN at 0).
Quat FromRotationVector(const Vec3& r);

// Normalized linear interpolation along the short arc. t in [0, 1];
// NlerpShortest(a, b, 0) == a, (.., 1) is the rotation b. Never zero: the
// blend of hemisphere-aligned unit quaternions has length >= 1/sqrt(2).
Quat NlerpShortest(const Quat& a, const Quat& b, double t);

// The pose at `time_s` from sorted `keys` (what KeyPoseTrack::Sample does
// after its checks). Preconditions, which KeyPoseTrack guarantees: keys
// non-empty (asserted), strictly increasing finite times, every pose with
// the same number of unit rotations, time_s finite (asserted). `out` is
// resized only when its size differs.
void InterpolateKeys(std::span<const KeyPose> keys, double time_s, Interpolation interpolation,
                     Pose* out);

// Samples one track many times, e.g. every frame at any frame rate: it
// caches the coefficients of the span it is in (per joint, for the spline),
// so successive times within a span (in any order) cost only the evaluation,
// and writes into a caller-owned Pose, so a run of samples allocates nothing
// after the first. Gives exactly what KeyPoseTrack::Sample gives (bit for
// bit), whatever the order of the times.
class PoseSampler {
 public:
  // Fails (kInvalidArgument) like KeyPoseTrack::Sample on an empty track or
  // one that does not fit `skeleton`. The first form uses the track's own
  // interpolator.
  static Result<PoseSampler> Create(const Skeleton& skeleton, const KeyPoseTrack& track);
  static Result<PoseSampler> Create(const Skeleton& skeleton, const KeyPoseTrack& track,
                                    Interpolation interpolation);

  Interpolation interpolation() const { return interpolation_; }

  // The pose at `time_s` into `out` (resized only when its size differs).
  // Fails (kInvalidArgument) only on a non-finite time, leaving `out` as it
  // was.
  Result<void> Sample(double time_s, Pose* out);

 private:
  // Spline coefficients of one joint over one span: the start key and the
  // rotation vectors r1, r2, r3 as unit axes and half angles (rad), so that
  // evaluating costs one sine and cosine per factor (none for a zero one).
  struct JointCubic {
    Quat q0 = Quat::Identity();
    std::array<Vec3, 3> axis = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    std::array<double, 3> half_angle_rad = {0.0, 0.0, 0.0};
  };
  // Root translation over one span: ends and tangents per unit u (metres).
  struct RootCubic {
    Vec3 p0 = Vec3::Zero(), p1 = Vec3::Zero(), m0 = Vec3::Zero(), m1 = Vec3::Zero();
  };
  friend void InterpolateKeys(std::span<const KeyPose>, double, Interpolation, Pose*);
  static JointCubic MakeJointCubic(std::span<const KeyPose> keys, size_t span, size_t joint);
  static RootCubic MakeRootCubic(std::span<const KeyPose> keys, size_t span);
  // Cumulative basis b1, b2, b3 at u (see the top of this header).
  static std::array<double, 3> Basis(double u);
  static Quat EvalJoint(const JointCubic& c, const std::array<double, 3>& basis);
  static Vec3 EvalRoot(const RootCubic& c, double u);

  PoseSampler(std::span<const KeyPose> keys, Interpolation interpolation)
      : keys_(keys), interpolation_(interpolation) {}
  // Makes `span` (keys span..span+1) the cached one.
  void Prepare(size_t span);

  std::span<const KeyPose> keys_;
  Interpolation interpolation_;
  static constexpr size_t kNoSpan = static_cast<size_t>(-1);
  size_t span_ = kNoSpan;
  std::vector<JointCubic> joints_;  // kSpline only: one per joint
  RootCubic root_;
};

}  // namespace pb
