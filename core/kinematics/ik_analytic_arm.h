// core/kinematics/ik_analytic_arm.h: the closed-form human-arm IK solver
// ("analytic") and the swivel angle of an arm.
//
// An arm chain is three joints, parent to child: a shoulder (ball or free,
// 3 DOF), an elbow (a kHinge limit, 1 DOF) and a wrist (ball or free; its
// twist is the forearm's pronation/supination), plus the chain's effector
// offset in the wrist frame (the middle of the hand), like "l_arm" and
// "r_arm" of the default humanoid. FindArmChain() checks that shape; legs
// of the same shape (hip, hinge knee, ankle) are solved the same way.
//
// The solver follows Tolani, Goswami and Badler 2000, "Real-time inverse
// kinematics techniques for anthropomorphic limbs":
//   - the elbow angle follows from the shoulder-to-point distance by the law
//     of cosines (its two roots: the one within the hinge limit nearest the
//     current elbow angle);
//   - the elbow then lies on a circle about the shoulder->point axis, and
//     the swivel angle picks the place on that circle;
//   - the shoulder rotation aligns the arm with the axis at that swivel;
//   - the wrist takes the hand orientation, when one is given.
// The "point" is the wrist when the hand orientation is given (the wrist
// position is then determined: target - orientation * effector offset).
// With a target position only, the solver keeps the wrist's local rotation
// from `start` (the hand moves rigidly with the forearm, as when a hand is
// dragged on the touchscreen) and places the effector itself with the
// two-link solution. Only when that cannot reach the target within the
// limits (e.g. the target is closer to the shoulder than the arm folds with
// that wrist) does it bend the wrist: the hand along the stretched arm,
// then a coarse and, when that came close, a fine grid of wrist swings
// (and twists, when the effector offset is off the wrist's twist axis),
// nearest the start's first, each solved in closed form; at the edge of the
// reach, a compass search over the wrist swing finds the farthest (or the
// most folded) reach, which has no closed form. The common case is one
// closed-form solution (about 1.3 us); the fallbacks take up to about a
// millisecond for targets the limits make unreachable.
//
// Swivel angle (radians, in (-pi, pi]): the rotation of the elbow about the
// shoulder->wrist axis n, right-handed about n, measured from a zero
// direction z0(n). z0(n) is "elbow down for an arm reaching forward,
// carried along": take the body's forward F (+Z) and down D (-Y) of the rest
// pose, fixed to the shoulder's parent joint (the chest) so the swivel stays
// anatomical when the trunk bends, and rotate D by the shortest rotation
// that takes F onto n. So at swivel 0 the elbow points down (-Y) when the
// arm reaches forward or sideways, backward (-Z) when it hangs (the rest
// pose has swivel 0), and forward when the arm points straight up. Where
// the elbow "points" is the direction from the shoulder->wrist axis to the
// elbow for a flexed elbow (for the default humanoid: negative hinge
// angles); it stays defined for a straight arm (it is hinge axis x n). z0 is
// singular only for n straight backward (-Z), which human arms do not reach.
// For the left arm hanging, a positive swivel moves the elbow outward (+X);
// for the right arm (same right-hand rule) it moves the elbow inward.
//
// Swivel choice: IkTarget::swivel_rad if set, else the start pose's swivel
// (so dragging a hand keeps the elbow where it was). The swivel angles at
// which the shoulder (and, with an orientation, the wrist) stay within
// their limits form intervals; a swivel outside them is replaced by the
// nearest allowed one and IkResult::note says so. Intervals narrower than
// the 5-degree scan step may be missed (a 0.5-degree scan follows when the
// coarse one finds none).
//
// Out of reach: the closest valid pose, the arm (and the wrist, when the
// target is beyond the straight arm) straightened toward the target within
// the limits, or folded as far as it goes for a target too close to the
// shoulder; reached = false and a note with the shortfall. With an
// orientation the wrist cannot take within its limits, the hand gets the
// nearest allowed orientation and the position is still reached when it
// can be (the note gives the orientation error). Everything returned is
// within the joint limits (with IkOptions::respect_limits).
//
// IkResult::iterations counts the closed-form arm solutions evaluated: 1
// normally, more when the solver had to try other elbow roots or wrist
// swings. IkOptions::tolerance_m decides `reached`; max_iterations is not
// used (nothing iterates to convergence).
//
// Ownership: borrows the skeleton and the pose for the call; the common
// path allocates only the result. Thread safety: the solver is stateless;
// all functions here are pure and may run concurrently.
#pragma once

#include <memory>
#include <string_view>
#include <vector>

#include "core/animation/pose.h"
#include "core/kinematics/ik_solver.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

// The "analytic" IkSolver (MakeIkSolver("analytic") returns the same).
// Solve() fails with kUnsupported for a chain that is not an arm (see
// FindArmChain) and with kInvalidArgument for two targets on one chain.
std::unique_ptr<IkSolver> MakeAnalyticArmSolver();

// The joints of an arm chain, as the analytic solver and the pose handles
// (core/kinematics/pose_handles.h) use it. Points into the skeleton.
struct ArmChain {
  const Chain* chain = nullptr;
  int shoulder = 0, elbow = 0, wrist = 0;  // joint indices
};

// kNotFound for an unknown chain; kUnsupported unless the chain is three
// joints, parent to child, with a hinge-limited elbow, a ball or free
// shoulder and wrist, and an elbow that changes the shoulder-wrist distance.
Result<ArmChain> FindArmChain(const Skeleton& skeleton, std::string_view chain);

// The swivel angle of `pose`'s arm (convention above), radians in
// (-pi, pi]. kNotFound / kUnsupported as FindArmChain; kInvalidArgument
// when the pose does not fit the skeleton.
Result<double> GetSwivel(const Skeleton& skeleton, const Pose& pose, std::string_view chain);

// A closed interval of swivel angles, radians, -pi <= lo_rad <= hi_rad <= pi.
struct SwivelInterval {
  double lo_rad = 0.0;
  double hi_rad = 0.0;
};

// The swivel angles at which the arm keeps `pose`'s wrist position and
// model-space hand orientation with shoulder and wrist within their limits
// (what SetSwivel in pose_handles.h can reach), sorted by lo_rad. An elbow
// within a few degrees of straight has a second root for the same wrist
// distance (bent the other way); the intervals are the union over both, as
// the solver may take either. An interval that wraps past pi is split in
// two at +-pi; the whole circle is {-pi, pi}. Empty when no swivel works
// (the pose's hand orientation is outside what the wrist allows). Errors as
// GetSwivel.
Result<std::vector<SwivelInterval>> AllowedSwivelIntervals(const Skeleton& skeleton,
                                                           const Pose& pose,
                                                           std::string_view chain);

}  // namespace pb
