// core/kinematics/ik_dls.h: damped least squares IK on the chains' degrees
// of freedom, with adaptive damping and joint limits.
//
// Each iteration linearises the effector positions (and, for targets with
// an orientation, the tip rotations, at kOrientationScale_m metres per
// radian) in the movable joints' DOFs: one per hinge (about its axis), three
// per ball or free joint (rotation-vector increments about the joint's own
// local axes: local <- local * exp(dtheta)). The step is
//   dtheta = J^T (J J^T + Lambda)^-1 e
// with the damping applied per direction of J J^T's eigenbasis: a singular
// value sigma below 0.05 m/rad gets lambda^2 = (1 - (sigma / 0.05)^2) *
// 0.05^2 (Chiaverini's numerical filtering: damping only near
// singularities), and every direction gets a Levenberg-Marquardt term that
// grows 4x when a step fails to lower the error (the step is then retried,
// up to 4 times) and halves when it succeeds. Each effector's error is
// clipped to 0.1 m per step (Buss and Kim) and the largest joint turn to
// 1 rad. After a step every joint is clamped to its limit; a joint the clamp
// cut loses the DOF along what was cut (the limit's outward normal) and the
// step is solved again on the DOFs left (twice at most), so the other joints
// make up for it. Stalled attempts restart from a deterministic random
// in-limit pose; the best pose is returned (ik_solver.h).
//
// Ownership: the solver holds no state; Solve() borrows the skeleton.
// Thread safety: Solve() is const and may run concurrently.
#pragma once

#include <memory>

#include "core/kinematics/ik_solver.h"

namespace pb {

// The "dls" solver.
std::unique_ptr<IkSolver> MakeDlsSolver();

}  // namespace pb
