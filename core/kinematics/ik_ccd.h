// core/kinematics/ik_ccd.h: cyclic coordinate descent, the original ANVIL
// pose-annotation work's IK solver, with joint limits.
//
// Each iteration (a sweep) visits the targeted chains' joints from the tips
// to the roots. A joint turns about its own origin so that the effectors it
// moves point at their targets as seen from it (one effector: the shortest
// arc; several: the weighted best fit, Horn's method). A hinge turns only
// about its axis. The turn is clamped to the joint's limit (relative to its
// rest rotation, core/kinematics/joint_limits.h) and kept only if it brings
// the effectors nearer, so the error never grows within a sweep.
//
// Orientation: for a target with an orientation, the joints above the tip
// aim the tip joint at the place the orientation fixes for it (target -
// orientation * effector offset) and also turn the tip's axes towards the
// target's (weighted kOrientationScale_m metres per radian), and the sweep
// ends with the wrist alignment: the tip takes the orientation, clamped.
//
// Two additions keep plain CCD from stalling (on the default humanoid's
// arms, clamped CCD alone reached about 92% of random reachable targets
// within 100 iterations; with them, 99.7%):
//   - when a ball joint's only movable child is a hinge stuck at a limit
//     (an elbow or knee bent the wrong way from a straight start), the ball
//     tries eight swivels about its joint-target line, each followed by the
//     hinge's own step, and keeps the best pair;
//   - near the edge of the reach CCD converges linearly and slowly, so after
//     each sweep the driver tries repeating the sweep's turns up to 64 times
//     over (kept only when that lowers the error).
// A stalled attempt restarts from a deterministic random in-limit pose and
// the best pose over all attempts is returned (see ik_solver.h).
//
// Ownership: the solver holds no state; Solve() borrows the skeleton.
// Thread safety: Solve() is const and may run concurrently.
#pragma once

#include <memory>

#include "core/kinematics/ik_solver.h"

namespace pb {

// The "ccd" solver.
std::unique_ptr<IkSolver> MakeCcdSolver();

}  // namespace pb
