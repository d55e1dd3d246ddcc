// core/kinematics/ik_solver.h: one interface for every IK solver.
//
// A solver moves the joints of one or more chains (core/skeleton/skeleton.h
// Chain: root .. tip, plus the effector offset in the tip's frame) so each
// chain's end effector reaches its target, starting from `start`. Only the
// joints of the targeted chains change; everything else in the pose is
// copied. With IkOptions::respect_limits, every changed joint stays within
// its JointLimit (core/kinematics/joint_limits.h) after every step, so the
// result is always a valid pose. An unreachable target gives the closest
// reachable pose the solver found, with reached = false.
//
// Solvers (MakeIkSolver names):
//   "ccd"       cyclic coordinate descent, the original ANVIL work's solver,
//               clamping each joint to its limit at each step
//   "fabrik"    FABRIK with joint constraints; several targets on chains
//               that share ancestors are solved together
//   "dls"       damped least squares on the chain's DOFs, for any chain
//   "analytic"  the human-arm solver (shoulder 3 DOF, elbow 1, wrist) with
//               the swivel angle as a parameter (Tolani, Goswami and Badler
//               2000); arm chains only
//
// The iterative solvers ("ccd", "fabrik", "dls"; ik_ccd.h, ik_fabrik.h,
// ik_dls.h) share these rules:
//   - An iteration is one sweep or pass over the targeted joints;
//     IkResult::iterations counts them over all attempts and never exceeds
//     IkOptions::max_iterations. A solve stops early once every effector is
//     within tolerance_m of its target (or, for a target beyond the chain's
//     reach, within tolerance_m of the nearest the bone lengths allow) and,
//     with an orientation, within tolerance_m / 0.1 m rad of it.
//   - An attempt that stalls restarts from random in-limit rotations of the
//     joints that move the unfinished effectors; the random sequence is
//     fixed, so the same input always gives the same result. The result is
//     the nearest pose seen (among poses within tolerance_m, the best
//     turned); converged and reached are about positions only.
//   - The start pose's targeted joints are first clamped to their limits.
//   - respect_limits = false treats every targeted joint as free (3 DOF,
//     hinges included) and never clamps.
//   - An unreached target's note reads "<chain>: target not reached, the
//     closest pose found leaves the effector X m away", adding by how much
//     the target is beyond the chain's reach when it is; an orientation
//     missed by more than 1 mrad is noted too.
//   - An all-zero IkTarget::orientation means none; a non-unit one, a
//     weight <= 0, two targets on one chain, no targets, negative options,
//     or a start pose whose rotations are not unit quaternions fail with
//     kInvalidArgument.
//
// Thread safety: solvers are stateless after construction; Solve() may be
// called from several threads on distinct outputs.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/animation/pose.h"
#include "core/math/quat.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct IkTarget {
  std::string chain;                  // Skeleton::FindChain name, e.g. "l_arm"
  Vec3 position_m = Vec3::Zero();     // model space
  // The effector's model-space orientation (tip joint rotation), if wanted.
  std::optional<Quat> orientation;
  // The elbow's swivel about the shoulder-wrist axis (analytic solver;
  // others ignore it). See ik_analytic_arm.h for the zero direction.
  std::optional<double> swivel_rad;
  double weight = 1.0;
};

struct IkOptions {
  int max_iterations = 100;
  double tolerance_m = 1e-5;   // success: effector within this of the target
  bool respect_limits = true;
};

struct IkResult {
  Pose pose;                   // the solved pose (all joints)
  bool converged = false;      // every target within tolerance_m
  bool reached = false;        // same as converged, for unreachable targets false
  double error_m = 0.0;        // largest effector-target distance
  int iterations = 0;
  std::string note;            // e.g. "target beyond reach by 0.12 m"
};

class IkSolver {
 public:
  virtual ~IkSolver() = default;
  virtual std::string_view name() const = 0;
  // Fails (kInvalidArgument / kNotFound) on an unknown chain, a target that
  // is not finite, a start pose that does not fit the skeleton, or a chain
  // this solver cannot handle (kUnsupported).
  virtual Result<IkResult> Solve(const Skeleton& skeleton, const Pose& start,
                                 std::span<const IkTarget> targets,
                                 const IkOptions& options) const = 0;
};

// "ccd", "fabrik", "dls", "analytic"; kNotFound for anything else.
Result<std::unique_ptr<IkSolver>> MakeIkSolver(std::string_view name);

// The model-space end effector of `chain` in `pose` (FK + offset), metres.
// `pose` must fit the skeleton (asserted). Allocates nothing.
Vec3 EffectorPosition(const Skeleton& skeleton, const Chain& chain, const Pose& pose);

}  // namespace pb
