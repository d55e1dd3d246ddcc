#include "core/math/euler.h"

#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/math/angles.h"

namespace pb {
namespace {

// angle + 2 pi k, the k that lands nearest `reference`.
double Near(double angle, double reference) {
  return reference + WrapPi(angle - reference);
}

struct Candidate {
  EulerZyx angles;
  // |(Rz(-z) m)(1, 0)|: zero when z is exact for m; y and x reproduce m to
  // within about this much.
  double residual;
};

// With z given, N = Rz(-z) m must be Ry(y) Rx(x) =
//   [ cy  sy sx  sy cx ]
//   [ 0   cx    -sx    ]
//   [-sy  cy sx  cy cx ]
// y comes from N's first column and x from its second row: both are unit
// vectors, so the angles are well conditioned even where cy = 0.
Candidate GivenZ(const Eigen::Matrix3d& m, double z, const EulerZyx& previous) {
  const double c = std::cos(z);
  const double s = std::sin(z);
  const double n00 = c * m(0, 0) + s * m(1, 0);
  const double n10 = -s * m(0, 0) + c * m(1, 0);
  const double n20 = m(2, 0);
  const double n11 = -s * m(0, 1) + c * m(1, 1);
  const double n12 = -s * m(0, 2) + c * m(1, 2);
  const double y = std::atan2(-n20, n00);
  const double x = std::atan2(-n12, n11);
  return {{z, Near(y, previous.y_rad), Near(x, previous.x_rad)}, std::abs(n10)};
}

double Distance2(const EulerZyx& a, const EulerZyx& b) {
  const double dz = a.z_rad - b.z_rad;
  const double dy = a.y_rad - b.y_rad;
  const double dx = a.x_rad - b.x_rad;
  return dz * dz + dy * dy + dx * dx;
}

}  // namespace

Quat QuatFromEulerZyx(const EulerZyx& e) {
  return AxisAngle(Vec3::UnitZ(), e.z_rad) * AxisAngle(Vec3::UnitY(), e.y_rad) *
         AxisAngle(Vec3::UnitX(), e.x_rad);
}

EulerZyx EulerZyxNear(const Quat& q, const EulerZyx& previous) {
  assert(IsUnit(q));
  const Eigen::Matrix3d m = q.normalized().toRotationMatrix();
  EulerZyx best = previous;
  double best_d2 = std::numeric_limits<double>::infinity();
  auto consider = [&](const Candidate& c, double max_residual) {
    if (!(c.residual <= max_residual)) return;
    const double d2 = Distance2(c.angles, previous);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = c.angles;
    }
  };
  // The two families: z from the first column (exact up to rounding, also
  // near the lock, where its value does not matter), and z + pi, which
  // GivenZ turns into (z + pi, pi - y, x + pi).
  const double z0 = std::atan2(m(1, 0), m(0, 0));
  constexpr double kAny = std::numeric_limits<double>::infinity();
  consider(GivenZ(m, Near(z0, previous.z_rad), previous), kAny);
  consider(GivenZ(m, Near(z0 + std::numbers::pi, previous.z_rad), previous), kAny);
  // Gimbal lock: where cos(y) is (nearly) zero any z fits, and x - z (y =
  // +90 deg) or x + z (y = -90 deg) is what the rotation fixes. Keep z, then
  // share the change in x evenly between z and x.
  const Candidate keep = GivenZ(m, previous.z_rad, previous);
  if (keep.residual <= kEulerLockTolerance) {
    consider(keep, kEulerLockTolerance);
    const double dx = keep.angles.x_rad - previous.x_rad;
    // y = +90: z + t, x + t keep x - z; y = -90: z + t, x - t keep x + z.
    const double t = std::sin(keep.angles.y_rad) > 0.0 ? -0.5 * dx : 0.5 * dx;
    consider(GivenZ(m, previous.z_rad + t, previous), kEulerLockTolerance);
  }
  assert(std::isfinite(best_d2));
  return best;
}

}  // namespace pb
