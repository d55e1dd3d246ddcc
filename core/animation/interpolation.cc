#include "core/animation/interpolation.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

namespace pb {
namespace {

// The index s of the span keys[s] .. keys[s+1] holding `t`, for
// keys.front().time_s < t < keys.back().time_s: keys[s].time_s <= t <
// keys[s+1].time_s.
size_t SpanAt(std::span<const KeyPose> keys, double t) {
  auto hi = std::upper_bound(keys.begin(), keys.end(), t,
                             [](double time, const KeyPose& k) { return time < k.time_s; });
  return static_cast<size_t>(hi - keys.begin()) - 1;
}

const Quat& Rot(std::span<const KeyPose> keys, size_t key, size_t joint) {
  return keys[key].pose.local_rotations[joint];
}

// Shortens `w` to at most `limit`.
Vec3 LimitLength(const Vec3& w, double limit) {
  const double n = w.norm();
  return n > limit ? Vec3(w * (limit / n)) : w;
}

// The three-point velocity at key i from the velocities of the span before
// (v_prev over h_prev) and after it (v_next over h_next), limited to
// 3 min(|v_prev|, |v_next|); see the header.
Vec3 KeyVelocity(const Vec3& v_prev, double h_prev, const Vec3& v_next, double h_next) {
  const Vec3 w = (h_next * v_prev + h_prev * v_next) / (h_prev + h_next);
  return LimitLength(w, 3.0 * std::min(v_prev.norm(), v_next.norm()));
}

double SpanLength(std::span<const KeyPose> keys, size_t span) {
  return keys[span + 1].time_s - keys[span].time_s;
}

// The SLERP velocity of `joint` over `span` (rad/s). The SLERP turns about a
// fixed axis, so this vector is the same in the frames of both its keys.
Vec3 SpanAngularVelocity(std::span<const KeyPose> keys, size_t span, size_t joint) {
  return RotationVector(Rot(keys, span, joint).conjugate() * Rot(keys, span + 1, joint)) /
         SpanLength(keys, span);
}

// Angular velocity of `joint` at `key` (rad/s, in the key rotation's frame),
// zero at the ends; `v_before` / `v_after` are the SLERP velocities of the
// spans on either side when the caller has them (nullptr: computed here).
Vec3 KeyAngularVelocity(std::span<const KeyPose> keys, size_t key, size_t joint,
                        const Vec3* v_before, const Vec3* v_after) {
  if (key == 0 || key + 1 >= keys.size()) return Vec3::Zero();
  const Vec3 v_prev = v_before ? *v_before : SpanAngularVelocity(keys, key - 1, joint);
  const Vec3 v_next = v_after ? *v_after : SpanAngularVelocity(keys, key, joint);
  return KeyVelocity(v_prev, SpanLength(keys, key - 1), v_next, SpanLength(keys, key));
}

// Velocity of the root translation at `key` (m/s): zero at the ends.
Vec3 KeyRootVelocity(std::span<const KeyPose> keys, size_t key) {
  if (key == 0 || key + 1 >= keys.size()) return Vec3::Zero();
  const double h_prev = SpanLength(keys, key - 1), h_next = SpanLength(keys, key);
  const Vec3& p = keys[key].pose.root_translation_m;
  const Vec3 v_prev = (p - keys[key - 1].pose.root_translation_m) / h_prev;
  const Vec3 v_next = (keys[key + 1].pose.root_translation_m - p) / h_next;
  return KeyVelocity(v_prev, h_prev, v_next, h_next);
}

Quat Negated(const Quat& q) { return QuatFromWxyz(-q.w(), -q.x(), -q.y(), -q.z()); }

void Resize(size_t joints, Pose* out) {
  if (out->local_rotations.size() != joints) out->local_rotations.resize(joints);
}

void NlerpPoses(const Pose& a, const Pose& b, double t, Pose* out) {
  Resize(a.local_rotations.size(), out);
  for (size_t j = 0; j < a.local_rotations.size(); ++j) {
    out->local_rotations[j] = NlerpShortest(a.local_rotations[j], b.local_rotations[j], t);
  }
  out->root_translation_m = a.root_translation_m + t * (b.root_translation_m - a.root_translation_m);
}

void AssertSampleable(std::span<const KeyPose> keys, double time_s) {
  assert(!keys.empty());
  assert(std::isfinite(time_s));
  (void)keys;
  (void)time_s;
}

}  // namespace

std::string_view InterpolationName(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::kSlerp: return "slerp";
    case Interpolation::kNlerp: return "nlerp";
    case Interpolation::kSpline: return "spline";
  }
  return "?";
}

std::string InterpolationNames(std::string_view separator) {
  std::string names;
  for (Interpolation i : kAllInterpolations) {
    if (!names.empty()) names += separator;
    names += InterpolationName(i);
  }
  return names;
}

Result<Interpolation> ParseInterpolation(std::string_view name) {
  for (Interpolation i : kAllInterpolations) {
    if (InterpolationName(i) == name) return i;
  }
  return Fail(ErrorCode::kInvalidArgument, "unknown interpolation '" + std::string(name) +
                                               "' (available: " + InterpolationNames(", ") +
                                               ")");
}

Vec3 RotationVector(const Quat& q) {
  const Quat c = q.w() < 0.0 ? Negated(q) : q;
  const double s = c.vec().norm();
  // angle / s, with its limit 2 / w for s -> 0 (w ~ 1 there).
  const double k = s > 1e-12 ? 2.0 * std::atan2(s, c.w()) / s : 2.0 / c.w();
  return c.vec() * k;
}

Quat FromRotationVector(const Vec3& r) {
  const double angle = r.norm();
  const double half = 0.5 * angle;
  // sin(angle/2) / angle, with its series near 0.
  const double k = angle > 1e-8 ? std::sin(half) / angle : 0.5 - angle * angle / 48.0;
  return QuatFromWxyz(std::cos(half), k * r.x(), k * r.y(), k * r.z());
}

Quat NlerpShortest(const Quat& a, const Quat& b, double t) {
  const double sign = a.dot(b) < 0.0 ? -1.0 : 1.0;
  const double wa = 1.0 - t, wb = sign * t;
  Quat q = QuatFromWxyz(wa * a.w() + wb * b.w(), wa * a.x() + wb * b.x(),
                        wa * a.y() + wb * b.y(), wa * a.z() + wb * b.z());
  q.normalize();
  return q;
}

PoseSampler::JointCubic PoseSampler::MakeJointCubic(std::span<const KeyPose> keys, size_t span,
                                                    size_t joint) {
  const double h = SpanLength(keys, span);
  const Quat& q0 = Rot(keys, span, joint);
  const Quat& q1 = Rot(keys, span + 1, joint);
  const Quat q1a = q0.dot(q1) < 0.0 ? Negated(q1) : q1;  // same rotation, q0's hemisphere
  const Vec3 v = SpanAngularVelocity(keys, span, joint);
  // Bezier legs: the curve leaves q0 with body angular velocity 3 r1 per
  // unit u and arrives at q1 with 3 r3; r2 joins the inner control points.
  const Vec3 r1 = KeyAngularVelocity(keys, span, joint, nullptr, &v) * (h / 3.0);
  const Vec3 r3 = KeyAngularVelocity(keys, span + 1, joint, &v, nullptr) * (h / 3.0);
  const Quat c1 = q0 * FromRotationVector(r1);
  const Quat c2 = q1a * FromRotationVector(-r3);
  const Vec3 r2 = RotationVector(c1.conjugate() * c2);
  JointCubic c;
  c.q0 = q0;
  const Vec3* r[3] = {&r1, &r2, &r3};
  for (size_t k = 0; k < 3; ++k) {
    const double angle = r[k]->norm();
    if (angle > 0.0) {
      c.axis[k] = *r[k] / angle;
      c.half_angle_rad[k] = 0.5 * angle;
    }
  }
  return c;
}

PoseSampler::RootCubic PoseSampler::MakeRootCubic(std::span<const KeyPose> keys, size_t span) {
  const double h = SpanLength(keys, span);
  RootCubic c;
  c.p0 = keys[span].pose.root_translation_m;
  c.p1 = keys[span + 1].pose.root_translation_m;
  c.m0 = KeyRootVelocity(keys, span) * h;
  c.m1 = KeyRootVelocity(keys, span + 1) * h;
  return c;
}

std::array<double, 3> PoseSampler::Basis(double u) {
  const double v = 1.0 - u;
  return {1.0 - v * v * v, u * u * (3.0 - 2.0 * u), u * u * u};
}

Quat PoseSampler::EvalJoint(const JointCubic& c, const std::array<double, 3>& b) {
  Quat q = c.q0;
  for (size_t k = 0; k < 3; ++k) {
    if (c.half_angle_rad[k] == 0.0) continue;
    const double a = c.half_angle_rad[k] * b[k];
    const double s = std::sin(a);
    const Vec3& e = c.axis[k];
    q = q * QuatFromWxyz(std::cos(a), s * e.x(), s * e.y(), s * e.z());
  }
  q.normalize();
  return q;
}

Vec3 PoseSampler::EvalRoot(const RootCubic& c, double u) {
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2.0 * u3 - 3.0 * u2 + 1.0, h10 = u3 - 2.0 * u2 + u;
  const double h01 = -2.0 * u3 + 3.0 * u2, h11 = u3 - u2;
  return h00 * c.p0 + h10 * c.m0 + h01 * c.p1 + h11 * c.m1;
}

void InterpolateKeys(std::span<const KeyPose> keys, double time_s, Interpolation interpolation,
                     Pose* out) {
  AssertSampleable(keys, time_s);
  if (time_s <= keys.front().time_s) {
    *out = keys.front().pose;
    return;
  }
  if (time_s >= keys.back().time_s) {
    *out = keys.back().pose;
    return;
  }
  const size_t s = SpanAt(keys, time_s);
  const Pose& a = keys[s].pose;
  const Pose& b = keys[s + 1].pose;
  const double u = (time_s - keys[s].time_s) / SpanLength(keys, s);
  switch (interpolation) {
    case Interpolation::kSlerp:
      SlerpPoses(a, b, u, out);
      return;
    case Interpolation::kNlerp:
      NlerpPoses(a, b, u, out);
      return;
    case Interpolation::kSpline: {
      const size_t n = a.local_rotations.size();
      Resize(n, out);
      const std::array<double, 3> basis = PoseSampler::Basis(u);
      for (size_t j = 0; j < n; ++j) {
        out->local_rotations[j] =
            PoseSampler::EvalJoint(PoseSampler::MakeJointCubic(keys, s, j), basis);
      }
      out->root_translation_m = PoseSampler::EvalRoot(PoseSampler::MakeRootCubic(keys, s), u);
      return;
    }
  }
  assert(false && "unknown interpolation");
}

Result<PoseSampler> PoseSampler::Create(const Skeleton& skeleton, const KeyPoseTrack& track) {
  return Create(skeleton, track, track.interpolation());
}

Result<PoseSampler> PoseSampler::Create(const Skeleton& skeleton, const KeyPoseTrack& track,
                                        Interpolation interpolation) {
  if (auto fits = track.CheckFits(skeleton); !fits) return Fail(fits.error());
  return PoseSampler(track.keys(), interpolation);
}

void PoseSampler::Prepare(size_t span) {
  if (span == span_) return;
  span_ = span;
  if (interpolation_ != Interpolation::kSpline) return;
  const size_t n = keys_.front().pose.local_rotations.size();
  joints_.resize(n);
  for (size_t j = 0; j < n; ++j) joints_[j] = MakeJointCubic(keys_, span, j);
  root_ = MakeRootCubic(keys_, span);
}

Result<void> PoseSampler::Sample(double time_s, Pose* out) {
  if (!std::isfinite(time_s)) {
    return Fail(ErrorCode::kInvalidArgument, "sample time is not finite");
  }
  if (time_s <= keys_.front().time_s || time_s >= keys_.back().time_s) {
    InterpolateKeys(keys_, time_s, interpolation_, out);  // a hold: a copy
    return {};
  }
  // Sequential sampling stays in the cached span or moves to the next one;
  // anything else searches.
  size_t s = span_;
  auto holds = [&](size_t i) {
    return i + 1 < keys_.size() && keys_[i].time_s <= time_s && time_s < keys_[i + 1].time_s;
  };
  if (s == kNoSpan || !holds(s)) s = (s != kNoSpan && holds(s + 1)) ? s + 1 : SpanAt(keys_, time_s);
  const double u = (time_s - keys_[s].time_s) / SpanLength(keys_, s);
  if (interpolation_ != Interpolation::kSpline) {
    span_ = s;
    const Pose& a = keys_[s].pose;
    const Pose& b = keys_[s + 1].pose;
    if (interpolation_ == Interpolation::kSlerp) {
      SlerpPoses(a, b, u, out);
    } else {
      NlerpPoses(a, b, u, out);
    }
    return {};
  }
  Prepare(s);
  Resize(joints_.size(), out);
  const std::array<double, 3> basis = Basis(u);
  for (size_t j = 0; j < joints_.size(); ++j) out->local_rotations[j] = EvalJoint(joints_[j], basis);
  out->root_translation_m = EvalRoot(root_, u);
  return {};
}

}  // namespace pb
