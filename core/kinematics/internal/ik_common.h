// core/kinematics/internal/ik_common.h: what the iterative IK solvers share.
//
// Not a public header: ik_ccd.cc, ik_fabrik.cc and ik_dls.cc use it, nothing
// else should. It holds the one copy of
//   - input validation and the solve's fixed data (IkProblem): the targets
//     resolved to tip joints, the movable joints (the union of the targeted
//     chains), each joint's effective limit and which effectors it moves;
//   - the mutable solver state (IkState: the pose and its model transforms)
//     and incremental forward kinematics over it;
//   - the small rotation fits the solvers build their steps from;
//   - the iteration driver (RunIterations): convergence and stall tests,
//     deterministic restarts from random in-limit poses when an attempt
//     stalls, the best pose over all attempts, the result and its note.
//
// Ownership: an IkProblem borrows the Skeleton (which must outlive it) and
// owns copies of everything else. Thread safety: plain values; a solve
// builds its own problem and state, so concurrent solves share nothing.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/kinematics/ik_solver.h"
#include "core/kinematics/joint_limits.h"
#include "core/math/transform.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb::ik_internal {

// How many metres of effector error one radian of orientation error counts
// as, where the solvers weigh the two together (CCD fits, DLS rows, the
// driver's finish test: tolerance_m / kOrientationScale_m rad).
inline constexpr double kOrientationScale_m = 0.1;

// One target, resolved against the skeleton.
struct Effector {
  std::string chain;                // the chain's name
  int tip = 0;                      // the chain's tip joint
  Vec3 offset_m = Vec3::Zero();     // effector in the tip's local frame, metres
  Vec3 target_m = Vec3::Zero();     // model space, metres
  std::optional<Quat> orientation;  // wanted model rotation of the tip
  double weight = 1.0;              // > 0
  // The topmost movable ancestor-or-self of the tip. No ancestor of it
  // moves, so neither does its position, and the effector always stays
  // within reach_m of it.
  int base = 0;
  double reach_m = 0.0;  // sum of the bone lengths from base to effector
  // No pose brings the effector nearer its target than this (its distance
  // from the base beyond reach_m), metres.
  double lower_bound_m = 0.0;
};

// The fixed data of one Solve() call. Built once by MakeProblem().
struct IkProblem {
  const Skeleton* skeleton = nullptr;  // borrowed
  IkOptions options;
  std::vector<Effector> effectors;
  // The joints that may change, ascending (so parents come first).
  std::vector<int> movable;
  std::vector<char> is_movable;  // per joint
  // Per joint: its limit, or Free() when options.respect_limits is false.
  std::vector<JointLimit> limits;
  // Per joint: indices into `effectors` of the effectors that rotating the
  // joint moves (it is movable and an ancestor-or-self of their tip),
  // ascending.
  std::vector<std::vector<int>> moves;
  // Per joint: one past its last descendant (the skeleton is depth-first,
  // so a subtree is the contiguous range [j, subtree_end[j])).
  std::vector<int> subtree_end;
  // Per joint: the effectors whose tip it is.
  std::vector<std::vector<int>> tip_of;
  // Per joint: its nearest movable proper ancestor, or -1. Joints between
  // the two do not move, so a movable joint hangs rigidly from this one.
  std::vector<int> tree_parent;
  // Per movable joint with a tree parent: its position in the tree
  // parent's local frame (metres; constant during the solve).
  std::vector<Vec3> bone_m;

  int num_joints() const { return static_cast<int>(is_movable.size()); }
  bool IsMovable(int j) const { return is_movable[Index(j)] != 0; }
  const JointLimit& limit(int j) const { return limits[Index(j)]; }
  static size_t Index(int j) { return static_cast<size_t>(j); }
};

// The pose being solved and its model-space transforms, kept in step.
struct IkState {
  Pose pose;
  std::vector<Transform> models;

  Quat& local(int j) { return pose.local_rotations[IkProblem::Index(j)]; }
  const Quat& local(int j) const { return pose.local_rotations[IkProblem::Index(j)]; }
  const Transform& model(int j) const { return models[IkProblem::Index(j)]; }
  // The model rotation of j's parent (identity for a root).
  Quat ParentRotation(const Skeleton& skeleton, int j) const;
};

// Validates the inputs (see IkSolver::Solve for the errors) and resolves
// the targets.
Result<IkProblem> MakeProblem(const Skeleton& skeleton, const Pose& start,
                              std::span<const IkTarget> targets, const IkOptions& options);

// The start state: `start` with every movable joint clamped to its limit.
IkState StartState(const IkProblem& problem, const Pose& start);

// Recomputes the model transforms of joint j's subtree from j's parent.
void UpdateSubtree(const IkProblem& problem, IkState* state, int j);
// Recomputes every model transform from joint `from` on.
void UpdateFrom(const IkProblem& problem, IkState* state, int from);

// Model-space position of an effector in `state`.
Vec3 EffectorPosition(const IkState& state, const Effector& e);
// The largest effector-target distance, metres.
double MaxError(const IkProblem& problem, const IkState& state);
// Angle between an oriented effector's tip rotation and its target (0 when
// the effector has no orientation).
double OrientationError(const IkState& state, const Effector& e);

// `local` with its rotation relative to rest clamped to j's effective limit.
Quat ClampLocal(const IkProblem& problem, int j, const Quat& local);
// j's new local rotation after turning its model frame by `model_rotation`
// (about its own origin): parent^-1 * R * parent * local, normalised.
Quat TurnLocal(const Quat& parent_rotation, const Quat& local, const Quat& model_rotation);

// The angle about unit `axis` that best maps each r[i] onto s[i], weighted
// (maximises sum w (R r).s; 0 when nothing constrains it).
double BestAngleAbout(const Vec3& axis, std::span<const Vec3> r, std::span<const Vec3> s,
                      std::span<const double> w);
// The rotation that best maps each r[i] onto s[i], weighted (Horn's
// quaternion method), with a slight preference for the identity so that
// degenerate inputs (one pair, collinear pairs) give the smallest rotation.
Quat BestRotation(std::span<const Vec3> r, std::span<const Vec3> s, std::span<const double> w);

// A small deterministic generator (SplitMix64) for restarts: a solve gives
// the same answer for the same input on every call and thread.
class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}
  uint64_t Next();
  double Uniform(double lo, double hi);  // [lo, hi)

 private:
  uint64_t state_;
};

// A rotation relative to rest drawn roughly uniformly from within `limit`
// (each swing/twist range, or the hinge range, sampled uniformly, then
// clamped), for restarts and tests.
Quat RandomDelta(const JointLimit& limit, Random* random);

// What a solver does once per iteration. Reset() is called on each new
// attempt (the start and every restart) before its first Step().
class Iteration {
 public:
  virtual ~Iteration() = default;
  virtual void Reset(const IkState& /*state*/) {}
  virtual void Step(IkState* state) = 0;
  // Whether the driver should accelerate linear convergence by trying to
  // extrapolate each step's joint turns (kept only when that helps).
  virtual bool Extrapolate() const { return false; }
};

// Runs `iteration` from `start` until every effector is finished (within
// options.tolerance_m of its target, or of the lower bound when the target
// is beyond reach, and for an orientation within tolerance_m /
// kOrientationScale_m rad of it) or options.max_iterations steps are spent
// in all. An attempt that stalls (the worst effector's excess over its
// lower bound falls by less than 10% over 4 steps) restarts from random
// in-limit rotations of the joints that move unfinished effectors. Returns
// the best pose seen (nearest; among poses within tolerance, the best
// turned), with its error, iteration count and note.
IkResult RunIterations(const IkProblem& problem, IkState start, Iteration* iteration);

}  // namespace pb::ik_internal
