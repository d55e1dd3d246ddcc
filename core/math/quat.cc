#include "core/math/quat.h"

#include <algorithm>
#include <cmath>

namespace pb {

Quat Canonicalize(const Quat& q) {
  const double w = q.w();
  bool flip = w < 0.0;
  if (w == 0.0) {
    const double first = q.x() != 0.0 ? q.x() : (q.y() != 0.0 ? q.y() : q.z());
    flip = first < 0.0;
  }
  return flip ? QuatFromWxyz(-q.w(), -q.x(), -q.y(), -q.z()) : q;
}

double AngleBetween(const Quat& a, const Quat& b) {
  // 2*atan2(|v|, |w|) of the relative rotation is accurate near 0 and pi,
  // where 2*acos(|dot|) loses half the digits.
  const Quat d = a.conjugate() * b;
  const double v = d.vec().norm();
  return 2.0 * std::atan2(v, std::abs(d.w()));
}

Quat SlerpShortest(const Quat& a, const Quat& b, double t) {
  Quat bb = b;
  if (a.dot(b) < 0.0) bb = QuatFromWxyz(-b.w(), -b.x(), -b.y(), -b.z());
  // Eigen's slerp falls back to lerp for nearly equal inputs and already
  // takes the short way; we pass the hemisphere-aligned target explicitly so
  // the contract does not depend on that detail.
  Quat r = a.slerp(t, bb);
  r.normalize();
  return r;
}

bool IsUnit(const Quat& q, double tolerance) {
  const double n = q.norm();
  return std::isfinite(n) && std::abs(n - 1.0) <= tolerance;
}

Quat AxisAngle(const Vec3& unit_axis, double angle_rad) {
  return Quat(Eigen::AngleAxisd(angle_rad, unit_axis));
}

}  // namespace pb
