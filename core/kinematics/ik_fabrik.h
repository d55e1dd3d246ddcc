// core/kinematics/ik_fabrik.h: FABRIK (Aristidou and Lasenby, "FABRIK: A
// fast, iterative solver for the Inverse Kinematics problem", Graphical
// Models 73(5), 2011) with joint limits and several end effectors.
//
// The targeted chains form a tree of movable joints: chains that share
// ancestors (both arms from the waist) meet at a sub-base (the chest);
// chains that share nothing (l_arm and r_arm) are separate trees. Each
// iteration:
//   backward  from every effector, put on its target, towards the roots:
//             each joint goes to its bone length from its child, along the
//             line to where it is now, and gets a frame (model rotation)
//             that points its bone there and is changed as little as the
//             child's limit requires for the child's own frame (a hinge
//             child fixes the frame up to its bend angle, which is chosen
//             within range). A sub-base takes the weighted centroid of what
//             its children ask for (the paper's rule for several end
//             effectors) and the average of their frames.
//   forward   from the roots (which never move) outwards, in joint order:
//             each joint starts from its backward frame, turns so that its
//             bones point from where it really is to the backward positions
//             (one child: the shortest arc; several: the weighted best fit),
//             and is clamped to its limit; forward kinematics then places
//             its children. A hinge turns only about its axis. A ball whose
//             child is a hinge also picks its twist about the bone (none, or
//             one of the two that put the hinge's next position in its
//             plane) by which lands the hinge's children nearest after the
//             hinge's clamped turn.
// A tip whose target has an orientation takes it (clamped) in the forward
// pass, and the backward pass starts from the tip position it implies.
// Rotations are clamped in every forward pass, so every pose FABRIK
// produces, and so the result, is within the limits. As for CCD, the
// driver extrapolates linear convergence, restarts stalled attempts from
// deterministic random in-limit poses and returns the best pose
// (ik_solver.h).
//
// Ownership: the solver holds no state; Solve() borrows the skeleton.
// Thread safety: Solve() is const and may run concurrently.
#pragma once

#include <memory>

#include "core/kinematics/ik_solver.h"

namespace pb {

// The "fabrik" solver.
std::unique_ptr<IkSolver> MakeFabrikSolver();

}  // namespace pb
