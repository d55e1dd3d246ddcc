#include "core/kinematics/joint_limits.h"

#include <algorithm>
#include <cmath>

namespace pb {
namespace {

// Signed rotation angle of `q` about unit `axis`, assuming q turns about it.
double AngleAbout(const Quat& q, const Vec3& axis) {
  Quat c = Canonicalize(q);
  return 2.0 * std::atan2(c.vec().dot(axis), c.w());
}

// Swing components (rotation vector in the plane perpendicular to twist)
// along a and b.
void SwingComponents(const JointLimit& l, const Quat& swing, double* sa, double* sb) {
  const Quat c = Canonicalize(swing);
  const double s = c.vec().norm();
  if (s < 1e-300) {
    *sa = *sb = 0.0;
    return;
  }
  const double angle = 2.0 * std::atan2(s, c.w());
  const Vec3 rv = c.vec() / s * angle;
  const Vec3 b = l.twist_axis.cross(l.swing_axis_a);
  *sa = rv.dot(l.swing_axis_a);
  *sb = rv.dot(b);
}

// The ellipse quadrant's semi-axes for a swing (sa, sb).
void Semi(const JointLimit& l, double sa, double sb, double* ra, double* rb) {
  *ra = sa >= 0 ? l.swing_a_pos_rad : l.swing_a_neg_rad;
  *rb = sb >= 0 ? l.swing_b_pos_rad : l.swing_b_neg_rad;
}

// Nearest point of the filled ellipse (x/a)^2 + (y/b)^2 <= 1 to (px, py),
// for px, py >= 0. Inside points are their own nearest point; outside ones
// project onto the boundary arc of the first quadrant, where the distance
// to (a cos t, b sin t) is unimodal in t, so a golden-section search finds
// it to rounding.
void NearestOnEllipse(double a, double b, double px, double py, double* qx, double* qy) {
  if (a <= 0.0 || b <= 0.0) {
    // Degenerate: a segment along the surviving axis (or a point).
    *qx = a <= 0.0 ? 0.0 : std::min(px, a);
    *qy = b <= 0.0 ? 0.0 : std::min(py, b);
    return;
  }
  if ((px / a) * (px / a) + (py / b) * (py / b) <= 1.0) {
    *qx = px;
    *qy = py;
    return;
  }
  auto dist2 = [&](double t) {
    const double dx = a * std::cos(t) - px, dy = b * std::sin(t) - py;
    return dx * dx + dy * dy;
  };
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0.0, hi = 0.5 * 3.14159265358979323846;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = dist2(x1), f2 = dist2(x2);
  for (int i = 0; i < 80; ++i) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = dist2(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = dist2(x2);
    }
  }
  double t = 0.5 * (lo + hi);
  // The search pins t to about sqrt(epsilon); Newton steps on the distance's
  // derivative g(t) = (a^2 - b^2) sin t cos t - a px sin t + b py cos t
  // finish it to rounding. Points on an axis project onto its vertex.
  if (py == 0.0) {
    t = 0.0;
  } else if (px == 0.0) {
    t = 0.5 * 3.14159265358979323846;
  } else {
    for (int i = 0; i < 4; ++i) {
      const double st = std::sin(t), ct = std::cos(t);
      const double gv = (a * a - b * b) * st * ct - a * px * st + b * py * ct;
      const double dg = (a * a - b * b) * (ct * ct - st * st) - a * px * ct - b * py * st;
      if (dg == 0.0) break;
      t = std::clamp(t - gv / dg, 0.0, 0.5 * 3.14159265358979323846);
    }
  }
  *qx = a * std::cos(t);
  *qy = b * std::sin(t);
}

}  // namespace

JointLimit JointLimit::Hinge(const Vec3& axis, double min_rad, double max_rad) {
  JointLimit l;
  l.type = JointType::kHinge;
  l.hinge_axis = axis.normalized();
  l.min_rad = min_rad;
  l.max_rad = max_rad;
  return l;
}

JointLimit JointLimit::Ball(const Vec3& twist_axis, const Vec3& swing_axis_a, double a_neg_rad,
                            double a_pos_rad, double b_neg_rad, double b_pos_rad,
                            double twist_min_rad, double twist_max_rad) {
  JointLimit l;
  l.type = JointType::kBall;
  l.twist_axis = twist_axis.normalized();
  // Make a exactly perpendicular to the twist axis.
  l.swing_axis_a = (swing_axis_a - swing_axis_a.dot(l.twist_axis) * l.twist_axis).normalized();
  l.swing_a_neg_rad = a_neg_rad;
  l.swing_a_pos_rad = a_pos_rad;
  l.swing_b_neg_rad = b_neg_rad;
  l.swing_b_pos_rad = b_pos_rad;
  l.twist_min_rad = twist_min_rad;
  l.twist_max_rad = twist_max_rad;
  return l;
}

int JointLimit::dofs() const {
  switch (type) {
    case JointType::kFree: return 3;
    case JointType::kHinge: return 1;
    case JointType::kBall: return twist_max_rad > twist_min_rad ? 3 : 2;
  }
  return 3;
}

void SwingTwist(const Quat& q, const Vec3& twist_axis, Quat* swing, Quat* twist) {
  const Vec3 p = q.vec().dot(twist_axis) * twist_axis;
  Quat t = QuatFromWxyz(q.w(), p.x(), p.y(), p.z());
  const double n = t.norm();
  if (n < 1e-12) {
    // A 180-degree swing: the twist is undefined; take none.
    t = Quat::Identity();
  } else {
    t.coeffs() /= n;
  }
  *twist = t;
  *swing = q * t.conjugate();
}

Quat ClampToLimit(const JointLimit& l, const Quat& delta) {
  switch (l.type) {
    case JointType::kFree:
      return delta;
    case JointType::kHinge: {
      // Keep only the part about the axis, then clamp its angle.
      Quat swing, twist;
      SwingTwist(delta, l.hinge_axis, &swing, &twist);
      const double angle = std::clamp(AngleAbout(twist, l.hinge_axis), l.min_rad, l.max_rad);
      return AxisAngle(l.hinge_axis, angle);
    }
    case JointType::kBall: {
      Quat swing, twist;
      SwingTwist(delta, l.twist_axis, &swing, &twist);
      const double t_raw = AngleAbout(twist, l.twist_axis);
      const double ta = std::clamp(t_raw, l.twist_min_rad, l.twist_max_rad);
      double sa, sb, ra, rb;
      SwingComponents(l, swing, &sa, &sb);
      Semi(l, sa, sb, &ra, &rb);
      double qa, qb;
      NearestOnEllipse(ra, rb, std::abs(sa), std::abs(sb), &qa, &qb);
      // Already inside: give `delta` back as it is (rebuilding it from its
      // coordinates would only add rounding).
      if (ta == t_raw && qa == std::abs(sa) && qb == std::abs(sb)) return delta;
      qa = std::copysign(qa, sa);
      qb = std::copysign(qb, sb);
      const Vec3 b = l.twist_axis.cross(l.swing_axis_a);
      const Vec3 rv = qa * l.swing_axis_a + qb * b;
      const double angle = rv.norm();
      const Quat s = angle < 1e-300 ? Quat::Identity() : AxisAngle(rv / angle, angle);
      return s * AxisAngle(l.twist_axis, ta);
    }
  }
  return delta;
}

bool WithinLimit(const JointLimit& l, const Quat& delta, double tol) {
  switch (l.type) {
    case JointType::kFree:
      return true;
    case JointType::kHinge: {
      Quat swing, twist;
      SwingTwist(delta, l.hinge_axis, &swing, &twist);
      const double a = AngleAbout(twist, l.hinge_axis);
      return AngleBetween(swing, Quat::Identity()) <= tol && a >= l.min_rad - tol &&
             a <= l.max_rad + tol;
    }
    case JointType::kBall: {
      Quat swing, twist;
      SwingTwist(delta, l.twist_axis, &swing, &twist);
      const double ta = AngleAbout(twist, l.twist_axis);
      if (ta < l.twist_min_rad - tol || ta > l.twist_max_rad + tol) return false;
      double sa, sb, ra, rb;
      SwingComponents(l, swing, &sa, &sb);
      Semi(l, sa, sb, &ra, &rb);
      double qa, qb;
      NearestOnEllipse(ra, rb, std::abs(sa), std::abs(sb), &qa, &qb);
      const double da = std::abs(sa) - qa, db = std::abs(sb) - qb;
      return da * da + db * db <= tol * tol;
    }
  }
  return true;
}

}  // namespace pb
