#include "core/kinematics/ik_dls.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/kinematics/internal/ik_common.h"

namespace pb {
namespace {

using ik_internal::Effector;
using ik_internal::IkProblem;
using ik_internal::IkState;

// Singular values (m/rad) below this get damped.
constexpr double kSingularity = 0.05;
constexpr double kMaxDamping = 0.05;
// Per step: the largest effector error acted on, and the largest turn.
constexpr double kMaxReach_m = 0.1;
constexpr double kMaxTurn_rad = 1.0;
// Levenberg-Marquardt damping: floor when it kicks in, and how many extra
// tries a step gets with more damping before the iteration gives up.
constexpr double kMinLm = 1e-3;
constexpr int kRetries = 4;

size_t U(int i) { return static_cast<size_t>(i); }

// Weighted squared error of every effector (orientation scaled to metres).
double Cost(const IkProblem& problem, const IkState& state) {
  double cost = 0.0;
  for (const Effector& e : problem.effectors) {
    cost += e.weight * (ik_internal::EffectorPosition(state, e) - e.target_m).squaredNorm();
    const double angle = ik_internal::OrientationError(state, e) * ik_internal::kOrientationScale_m;
    cost += e.weight * angle * angle;
  }
  return cost;
}

// The rotation vector of q (axis times angle, angle in [0, pi]).
Vec3 RotationVector(const Quat& q) {
  const Quat c = Canonicalize(q);
  const double s = c.vec().norm();
  if (s < 1e-300) return Vec3::Zero();
  return c.vec() / s * (2.0 * std::atan2(s, c.w()));
}

Quat Exp(const Vec3& v) {
  const double angle = v.norm();
  return angle < 1e-300 ? Quat::Identity() : AxisAngle(v / angle, angle);
}

class DlsIteration final : public ik_internal::Iteration {
 public:
  explicit DlsIteration(const IkProblem& problem)
      : problem_(problem), basis_(U(problem.num_joints())) {
    for (const Effector& e : problem.effectors) rows_ += e.orientation.has_value() ? 6 : 3;
    saved_.resize(problem.movable.size());
    removed_.resize(U(problem.num_joints()));
  }

  void Reset(const IkState& /*state*/) override { lm_ = 0.0; }

  void Step(IkState* state) override {
    Linearise(*state);
    const double cost = Cost(problem_, *state);
    for (size_t i = 0; i < problem_.movable.size(); ++i) {
      saved_[i] = state->local(problem_.movable[i]);
    }
    for (int attempt = 0; attempt <= kRetries; ++attempt) {
      for (int j : problem_.movable) FullBasis(j);
      // Solve, apply and clamp; joints the clamp cut lose the DOF along
      // what was cut (the limit's outward normal) and the step is solved
      // again on what is left, so the other joints make up for them.
      for (int round = 0;; ++round) {
        const bool clamped = Apply(Solve(), state);
        if (!clamped || round == kProjections) break;
        Restore(state);
        for (int j : problem_.movable) {
          if (removed_[U(j)].norm() > kCut_rad) RemoveDirection(j, removed_[U(j)].normalized());
        }
      }
      if (Cost(problem_, *state) < cost) {
        lm_ *= 0.5;
        if (lm_ < kMinLm) lm_ = 0.0;
        return;
      }
      Restore(state);
      lm_ = std::max(4.0 * lm_, kMinLm);
    }
  }

 private:
  // How often a step is re-solved with clamped directions removed, and the
  // clamp size (rad) that counts as cutting.
  static constexpr int kProjections = 2;
  static constexpr double kCut_rad = 1e-10;

  // Every DOF of joint j: its hinge axis, or three local axes.
  void FullBasis(int j) {
    std::vector<Vec3>& b = basis_[U(j)];
    b.clear();
    const JointLimit& limit = problem_.limit(j);
    if (limit.type == JointType::kHinge) {
      b.push_back(limit.hinge_axis);
    } else {
      for (int k = 0; k < 3; ++k) b.push_back(Vec3::Unit(k));
    }
  }

  // Joint j's basis with direction n (unit, local frame) projected out.
  void RemoveDirection(int j, const Vec3& n) {
    std::vector<Vec3>& b = basis_[U(j)];
    std::vector<Vec3> kept;
    for (const Vec3& v : b) {
      Vec3 w = v - v.dot(n) * n;
      for (const Vec3& k : kept) w -= w.dot(k) * k;
      if (w.norm() > 1e-6) kept.push_back(w.normalized());
    }
    b = std::move(kept);
  }

  // The error (clipped) and the geometry the Jacobian needs, at `state`.
  void Linearise(const IkState& state) {
    error_.setZero(rows_);
    positions_.clear();
    Eigen::Index row = 0;
    for (const Effector& e : problem_.effectors) {
      const double sw = std::sqrt(e.weight);
      const Vec3 position = ik_internal::EffectorPosition(state, e);
      positions_.push_back(position);
      Vec3 error = e.target_m - position;
      if (error.norm() > kMaxReach_m) error *= kMaxReach_m / error.norm();
      error_.segment<3>(row) = sw * error;
      if (e.orientation.has_value()) {
        error_.segment<3>(row + 3) =
            sw * ik_internal::kOrientationScale_m *
            RotationVector(*e.orientation * state.model(e.tip).rotation.conjugate());
        row += 6;
      } else {
        row += 3;
      }
    }
    state_ = &state;
  }

  // The damped least-squares step on the current bases: per DOF column.
  Eigen::VectorXd Solve() {
    columns_.clear();
    for (int j : problem_.movable) {
      for (const Vec3& b : basis_[U(j)]) columns_.push_back({j, b});
    }
    const auto n = static_cast<Eigen::Index>(columns_.size());
    jacobian_.setZero(rows_, n);
    for (Eigen::Index c = 0; c < n; ++c) {
      const int j = columns_[U(static_cast<int>(c))].joint;
      const Transform& model = state_->model(j);
      const Vec3 axis = model.rotation * columns_[U(static_cast<int>(c))].axis;
      Eigen::Index row = 0;
      for (size_t k = 0; k < problem_.effectors.size(); ++k) {
        const Effector& e = problem_.effectors[k];
        const std::vector<int>& moved = problem_.moves[U(j)];
        if (std::binary_search(moved.begin(), moved.end(), static_cast<int>(k))) {
          const double sw = std::sqrt(e.weight);
          jacobian_.block<3, 1>(row, c) = sw * axis.cross(positions_[k] - model.translation_m);
          if (e.orientation.has_value()) {
            jacobian_.block<3, 1>(row + 3, c) = sw * ik_internal::kOrientationScale_m * axis;
          }
        }
        row += e.orientation.has_value() ? 6 : 3;
      }
    }
    Eigen::VectorXd step = Eigen::VectorXd::Zero(n);
    if (n == 0) return step;
    const Eigen::MatrixXd jjt = jacobian_ * jacobian_.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(jjt);
    const Eigen::VectorXd& mu = eigen.eigenvalues();
    const Eigen::MatrixXd& u = eigen.eigenvectors();
    Eigen::VectorXd y = Eigen::VectorXd::Zero(rows_);
    for (Eigen::Index i = 0; i < mu.size(); ++i) {
      const double sigma2 = std::max(mu(i), 0.0);
      const double sigma = std::sqrt(sigma2);
      double damping2 = lm_ * lm_;
      if (sigma < kSingularity) {
        const double x = sigma / kSingularity;
        damping2 += (1.0 - x * x) * kMaxDamping * kMaxDamping;
      }
      const double denominator = sigma2 + damping2;
      if (denominator <= 1e-300) continue;
      y += u.col(i) * (u.col(i).dot(error_) / denominator);
    }
    step = jacobian_.transpose() * y;
    return step;
  }

  // Applies `step` (columns_ order) with each joint's turn capped,
  // clamps, records what each clamp cut, and updates the model transforms.
  // True when any clamp cut something.
  bool Apply(const Eigen::VectorXd& step, IkState* state) {
    std::vector<Vec3>& turn = turn_by_joint_;
    turn.assign(U(problem_.num_joints()), Vec3::Zero());
    for (size_t c = 0; c < columns_.size(); ++c) {
      turn[U(columns_[c].joint)] += step(static_cast<Eigen::Index>(c)) * columns_[c].axis;
    }
    double largest = 0.0;
    for (int j : problem_.movable) largest = std::max(largest, turn[U(j)].norm());
    const double scale = largest > kMaxTurn_rad ? kMaxTurn_rad / largest : 1.0;
    bool clamped = false;
    for (int j : problem_.movable) {
      const Quat wanted = (state->local(j) * Exp(scale * turn[U(j)])).normalized();
      const Quat allowed = ik_internal::ClampLocal(problem_, j, wanted);
      removed_[U(j)] = RotationVector(allowed.conjugate() * wanted);
      if (removed_[U(j)].norm() > kCut_rad) clamped = true;
      state->local(j) = allowed;
    }
    ik_internal::UpdateFrom(problem_, state, problem_.movable.front());
    return clamped;
  }

  void Restore(IkState* state) {
    for (size_t i = 0; i < saved_.size(); ++i) state->local(problem_.movable[i]) = saved_[i];
    ik_internal::UpdateFrom(problem_, state, problem_.movable.front());
  }

  struct Column {
    int joint = 0;
    Vec3 axis = Vec3::UnitX();  // in the joint's local frame
  };

  const IkProblem& problem_;
  std::vector<std::vector<Vec3>> basis_;  // per joint: the DOF axes in use
  Eigen::Index rows_ = 0;
  const IkState* state_ = nullptr;  // the state Linearise() saw
  std::vector<Vec3> positions_;     // per effector, at state_
  std::vector<Column> columns_;
  Eigen::MatrixXd jacobian_;
  Eigen::VectorXd error_;
  std::vector<Quat> saved_;          // movable joints' locals before the step
  std::vector<Vec3> removed_;        // per joint: what the last clamp cut
  std::vector<Vec3> turn_by_joint_;  // per joint: the step's rotation vector
  double lm_ = 0.0;
};

class DlsSolver final : public IkSolver {
 public:
  std::string_view name() const override { return "dls"; }

  Result<IkResult> Solve(const Skeleton& skeleton, const Pose& start,
                         std::span<const IkTarget> targets,
                         const IkOptions& options) const override {
    Result<IkProblem> problem = ik_internal::MakeProblem(skeleton, start, targets, options);
    if (!problem) return Fail(problem.error());
    DlsIteration iteration(*problem);
    return ik_internal::RunIterations(*problem, ik_internal::StartState(*problem, start),
                                      &iteration);
  }
};

}  // namespace

std::unique_ptr<IkSolver> MakeDlsSolver() { return std::make_unique<DlsSolver>(); }

}  // namespace pb
