// core/kinematics/joint_limits.h: what rotations a joint allows.
//
// A limit constrains a joint's rotation *relative to its rest rotation*:
// delta = rest_rotation^-1 * local_rotation (for the default humanoid, whose
// rest rotations are the identity, delta is the local rotation itself).
//
//   kFree   any rotation (roots, joints nobody measured)
//   kHinge  rotation about one local axis, angle in [min_rad, max_rad]
//   kBall   swing-twist: delta = swing * twist, where twist turns about
//           `twist_axis` (the bone direction) within [twist_min, twist_max]
//           and swing turns about an axis perpendicular to it, bounded by an
//           ellipse per quadrant: swing about `swing_axis_a` within
//           [-swing_a_neg, swing_a_pos] and about axis b = twist x a within
//           [-swing_b_neg, swing_b_pos] (asymmetric ranges, e.g. a wrist
//           that flexes further than it extends). A 2-DOF joint is a ball
//           with a zero twist range.
//
// ClampToLimit returns the allowed rotation nearest (in swing and twist
// separately) to the requested one; solvers call it after every step.
// Pure functions; no allocation.
#pragma once

#include "core/math/quat.h"

namespace pb {

enum class JointType { kFree, kHinge, kBall };

struct JointLimit {
  JointType type = JointType::kFree;
  // kHinge
  Vec3 hinge_axis = Vec3::UnitX();
  double min_rad = 0.0, max_rad = 0.0;
  // kBall
  Vec3 twist_axis = -Vec3::UnitY();
  Vec3 swing_axis_a = Vec3::UnitX();   // perpendicular to twist_axis
  double swing_a_pos_rad = 0.0, swing_a_neg_rad = 0.0;
  double swing_b_pos_rad = 0.0, swing_b_neg_rad = 0.0;
  double twist_min_rad = 0.0, twist_max_rad = 0.0;

  static JointLimit Free() { return {}; }
  static JointLimit Hinge(const Vec3& axis, double min_rad, double max_rad);
  // Swing ranges about axes a and b = twist x a, then the twist range.
  static JointLimit Ball(const Vec3& twist_axis, const Vec3& swing_axis_a, double a_neg_rad,
                         double a_pos_rad, double b_neg_rad, double b_pos_rad,
                         double twist_min_rad, double twist_max_rad);

  // Degrees of freedom: 0 (free counts as 3), 1 hinge, 2 or 3 ball.
  int dofs() const;
};

// Splits `q` into swing * twist about unit `twist_axis`.
void SwingTwist(const Quat& q, const Vec3& twist_axis, Quat* swing, Quat* twist);

// The allowed rotation nearest to `delta` (a rotation relative to rest).
Quat ClampToLimit(const JointLimit& limit, const Quat& delta);

// True when `delta` is within `limit` up to `tolerance_rad` in each bound.
bool WithinLimit(const JointLimit& limit, const Quat& delta, double tolerance_rad = 1e-9);

}  // namespace pb
