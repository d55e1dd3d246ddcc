#include "core/kinematics/ik_ccd.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/kinematics/internal/ik_common.h"

namespace pb {
namespace {

using ik_internal::Effector;
using ik_internal::IkProblem;
using ik_internal::IkState;

// Effector-target vectors shorter than this give no direction.
constexpr double kMinLever_m = 1e-9;

// What the joints above an effector's tip aim at: the effector itself, or
// for a target with an orientation the tip joint, whose place the
// orientation fixes (target - orientation * offset); the tip's own
// alignment, last in each sweep, then puts the effector on the target.
Vec3 Aimed(const IkState& state, const Effector& e) {
  return e.orientation.has_value() ? state.model(e.tip).translation_m
                                   : ik_internal::EffectorPosition(state, e);
}
Vec3 AimedTarget(const Effector& e) {
  return e.orientation.has_value() ? Vec3(e.target_m - *e.orientation * e.offset_m) : e.target_m;
}

// Weighted squared distance of the effectors `which` from their targets
// (of what Aimed() returns from AimedTarget()), plus for an orientation the
// distances between the tip's axes and the target's, kOrientationScale_m
// long: the sum that each joint's turn (the pairs of Pairs()) minimises.
double Cost(const IkProblem& problem, const IkState& state, const std::vector<int>& which) {
  double cost = 0.0;
  for (int k : which) {
    const Effector& e = problem.effectors[static_cast<size_t>(k)];
    cost += e.weight * (Aimed(state, e) - AimedTarget(e)).squaredNorm();
    if (e.orientation.has_value()) {
      const Eigen::Matrix3d d =
          state.model(e.tip).rotation.toRotationMatrix() - e.orientation->toRotationMatrix();
      cost += e.weight * ik_internal::kOrientationScale_m * ik_internal::kOrientationScale_m *
              d.squaredNorm();
    }
  }
  return cost;
}

class CcdIteration final : public ik_internal::Iteration {
 public:
  explicit CcdIteration(const IkProblem& problem)
      : problem_(problem), hinge_child_(static_cast<size_t>(problem.num_joints()), -1) {
    // A ball joint's hinge child: its only movable child, if a hinge.
    std::vector<int> children(static_cast<size_t>(problem.num_joints()), 0);
    for (int j : problem.movable) {
      const int p = problem.tree_parent[static_cast<size_t>(j)];
      if (p < 0) continue;
      ++children[static_cast<size_t>(p)];
      hinge_child_[static_cast<size_t>(p)] = problem.limit(j).type == JointType::kHinge ? j : -1;
    }
    for (size_t j = 0; j < children.size(); ++j) {
      if (children[j] != 1) hinge_child_[j] = -1;
    }
  }

  void Step(IkState* state) override { Sweep(state); }
  bool Extrapolate() const override { return true; }

 private:
  static constexpr int kSwivels = 8;
  static constexpr double kAtLimit_rad = 1e-6;

  void Sweep(IkState* state) {
    for (auto it = problem_.movable.rbegin(); it != problem_.movable.rend(); ++it) {
      const int j = *it;
      if (OrientedTipEffector(j) != nullptr) continue;  // aligned below
      if (!Pairs(*state, j)) continue;
      const std::vector<int>& moved = problem_.moves[static_cast<size_t>(j)];
      const double before = Cost(problem_, *state, moved);
      const Quat old_local = state->local(j);
      const int hinge = hinge_child_[static_cast<size_t>(j)];
      if (problem_.limit(j).type != JointType::kHinge && r_.size() == 1 && hinge >= 0 &&
          AtLimit(*state, hinge)) {
        SwivelStep(state, j, hinge, before);
        continue;
      }
      state->local(j) = problem_.limit(j).type == JointType::kHinge ? HingeLocal(*state, j)
                                                                    : BallLocal(*state, j);
      ik_internal::UpdateSubtree(problem_, state, j);
      if (Cost(problem_, *state, moved) > before) {
        // The clamped turn made things worse: keep the joint as it was.
        state->local(j) = old_local;
        ik_internal::UpdateSubtree(problem_, state, j);
      }
    }
    // Wrist alignment, last: a tip with an orientation target takes it
    // (clamped to its limit).
    for (int j : problem_.movable) {
      const Effector* oriented = OrientedTipEffector(j);
      if (oriented == nullptr) continue;
      const Quat parent = state->ParentRotation(*problem_.skeleton, j);
      state->local(j) = ik_internal::ClampLocal(
          problem_, j, (parent.conjugate() * *oriented->orientation).normalized());
      ik_internal::UpdateSubtree(problem_, state, j);
    }
  }

  // The first effector with an orientation whose tip is j, if any.
  const Effector* OrientedTipEffector(int j) const {
    for (int k : problem_.tip_of[static_cast<size_t>(j)]) {
      const Effector& e = problem_.effectors[static_cast<size_t>(k)];
      if (e.orientation.has_value()) return &e;
    }
    return nullptr;
  }

  // Fills r_, s_, w_ with the vectors from joint j to the effectors it
  // moves and to their targets; false when none gives a direction.
  bool Pairs(const IkState& state, int j) {
    r_.clear();
    s_.clear();
    w_.clear();
    const Vec3 origin = state.model(j).translation_m;
    for (int k : problem_.moves[static_cast<size_t>(j)]) {
      const Effector& e = problem_.effectors[static_cast<size_t>(k)];
      const Vec3 r = Aimed(state, e) - origin;
      const Vec3 s = AimedTarget(e) - origin;
      if (r.norm() >= kMinLever_m && s.norm() >= kMinLever_m) {
        r_.push_back(r);
        s_.push_back(s);
        w_.push_back(e.weight);
      }
      if (e.orientation.has_value()) {
        // The tip's axes onto the target's: the joints above the wrist
        // share the turning, so the wrist's limit is not left alone with it.
        for (int axis = 0; axis < 3; ++axis) {
          r_.push_back(ik_internal::kOrientationScale_m *
                       (state.model(e.tip).rotation * Vec3::Unit(axis)));
          s_.push_back(ik_internal::kOrientationScale_m * (*e.orientation * Vec3::Unit(axis)));
          w_.push_back(e.weight);
        }
      }
    }
    return !r_.empty();
  }

  // A hinge's CCD step (after Pairs()): about its axis only, clamped.
  Quat HingeLocal(const IkState& state, int j) const {
    const Vec3& hinge_axis = problem_.limit(j).hinge_axis;
    const Vec3 axis = (state.model(j).rotation * hinge_axis).normalized();
    const double angle = ik_internal::BestAngleAbout(axis, r_, s_, w_);
    return ik_internal::ClampLocal(problem_, j,
                                   (state.local(j) * AxisAngle(hinge_axis, angle)).normalized());
  }

  // A ball's (or free joint's) CCD step (after Pairs()), clamped.
  Quat BallLocal(const IkState& state, int j) const {
    const Quat turn =
        r_.size() == 1 ? Quat::FromTwoVectors(r_[0], s_[0]) : ik_internal::BestRotation(r_, s_, w_);
    return ik_internal::ClampLocal(
        problem_, j,
        ik_internal::TurnLocal(state.ParentRotation(*problem_.skeleton, j), state.local(j), turn));
  }

  // True when hinge joint j sits at either end of its range.
  bool AtLimit(const IkState& state, int j) const {
    const JointLimit& limit = problem_.limit(j);
    const Quat& rest = problem_.skeleton->rest_locals()[static_cast<size_t>(j)].rotation;
    const Quat delta = Canonicalize(rest.conjugate() * state.local(j));
    const double angle = 2.0 * std::atan2(delta.vec().dot(limit.hinge_axis), delta.w());
    return std::abs(angle - limit.min_rad) < kAtLimit_rad ||
           std::abs(angle - limit.max_rad) < kAtLimit_rad;
  }

  // Pointing a ball joint at the target leaves it free to swivel about the
  // joint-target line: every swivel puts the effector on the same spot. When
  // the hinge below it is stuck at a limit (an elbow or knee bent the wrong
  // way, straight at the start), plain CCD cannot get out: the hinge keeps
  // wanting to bend further past its limit. So try eight swivels, each
  // followed by the hinge's own step, and keep the pair that ends nearest
  // (if nearer than before). Needs Pairs() for j with one effector.
  void SwivelStep(IkState* state, int j, int hinge, double before) {
    const std::vector<int>& moved = problem_.moves[static_cast<size_t>(j)];
    const Quat parent = state->ParentRotation(*problem_.skeleton, j);
    const Quat old_j = state->local(j), old_hinge = state->local(hinge);
    const Quat turn = Quat::FromTwoVectors(r_[0], s_[0]);
    const Vec3 line = s_[0].normalized();
    double best = before;
    Quat best_j = old_j, best_hinge = old_hinge;
    for (int k = 0; k < kSwivels; ++k) {
      const double swivel = 2.0 * std::numbers::pi * k / kSwivels;
      state->local(j) = ik_internal::ClampLocal(
          problem_, j, ik_internal::TurnLocal(parent, old_j, AxisAngle(line, swivel) * turn));
      state->local(hinge) = old_hinge;
      ik_internal::UpdateSubtree(problem_, state, j);
      if (Pairs(*state, hinge)) {
        state->local(hinge) = HingeLocal(*state, hinge);
        ik_internal::UpdateSubtree(problem_, state, hinge);
      }
      const double cost = Cost(problem_, *state, moved);
      if (cost < best) {
        best = cost;
        best_j = state->local(j);
        best_hinge = state->local(hinge);
      }
    }
    state->local(j) = best_j;
    state->local(hinge) = best_hinge;
    ik_internal::UpdateSubtree(problem_, state, j);
  }

  const IkProblem& problem_;
  std::vector<int> hinge_child_;  // per joint, or -1
  std::vector<Vec3> r_, s_;
  std::vector<double> w_;
};

class CcdSolver final : public IkSolver {
 public:
  std::string_view name() const override { return "ccd"; }

  Result<IkResult> Solve(const Skeleton& skeleton, const Pose& start,
                         std::span<const IkTarget> targets,
                         const IkOptions& options) const override {
    Result<IkProblem> problem = ik_internal::MakeProblem(skeleton, start, targets, options);
    if (!problem) return Fail(problem.error());
    CcdIteration iteration(*problem);
    return ik_internal::RunIterations(*problem, ik_internal::StartState(*problem, start),
                                      &iteration);
  }
};

}  // namespace

std::unique_ptr<IkSolver> MakeCcdSolver() { return std::make_unique<CcdSolver>(); }

}  // namespace pb
