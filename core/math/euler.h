// core/math/euler.h: Z·Y·X Euler angles that stay continuous over time.
//
// What it is for: exporters that write a rotation as three animated angles
// (Maya's rotateZ/rotateY/rotateX stack in COLLADA, rotate order xyz) need,
// per sample, angles that reproduce the rotation exactly AND follow the
// previous sample, so that a curve interpolated between samples never spins
// the long way round.
//
// Convention: q = Rz(z) * Ry(y) * Rx(x) (active rotations, column vectors:
// x is applied first, about the local X axis), angles in radians.
//
// EulerZyxNear(q, previous) returns, among all the angle triples that
// reproduce q, the one nearest `previous` (smallest sum of squared
// differences): every angle may be any value (no wrap to (-pi, pi]; a joint
// that keeps turning gives angles past +-180 degrees), and both Euler
// families (z, y, x) and (z + pi, pi - y, x + pi) are considered. At gimbal
// lock (y = +-90 degrees, where only x - z or x + z is determined) the free
// part is split so that z and x move as little as possible from `previous`;
// the result is never NaN for a unit quaternion. Reproduction: the angles
// give q back to within a few 1e-16 rad (near the lock the split costs at
// most kEulerLockTolerance rad).
//
// Thread safety: pure functions.
#pragma once

#include "core/math/quat.h"

namespace pb {

struct EulerZyx {
  double z_rad = 0.0, y_rad = 0.0, x_rad = 0.0;
};

// How far from an exact representation of q the gimbal-lock split may go
// (rad): the split is used only where it costs at most this much.
inline constexpr double kEulerLockTolerance = 1e-13;

// The rotation Rz(z) * Ry(y) * Rx(x).
Quat QuatFromEulerZyx(const EulerZyx& e);

// See the header comment. `q` must be a unit quaternion (asserted).
EulerZyx EulerZyxNear(const Quat& q, const EulerZyx& previous);

}  // namespace pb
