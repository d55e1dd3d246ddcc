#include "core/kinematics/internal/ik_common.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>

#include "core/kinematics/forward_kinematics.h"

namespace pb::ik_internal {
namespace {

// Attempts stop, and restart from a random pose, when the worst effector's
// excess (Progress below) falls by less than (1 - kStallRatio) over the
// last kStallWindow iterations.
constexpr int kStallWindow = 4;
constexpr double kStallRatio = 0.9;
// Orientation residuals above this are mentioned in the note.
constexpr double kOrientationNote_rad = 1e-3;

size_t U(int i) { return static_cast<size_t>(i); }

std::string Metres(double v) {
  std::ostringstream out;
  out.precision(4);
  out << v << " m";
  return out.str();
}

Transform LocalTransform(const Skeleton& skeleton, const Pose& pose, int j) {
  return Transform{j == 0 ? pose.root_translation_m : skeleton.rest_locals()[U(j)].translation_m,
                   pose.local_rotations[U(j)]};
}

// Where a state stands: the largest effector-target distance (error_m),
// the largest orientation error, how far the worst effector is from the
// best it could possibly do (its distance beyond the lower bound, plus its
// orientation error in metres), and whether there is nothing left to do.
struct Progress {
  double error_m = 0.0;
  double angle_rad = 0.0;
  double excess = 0.0;
  bool done = false;
};

// An effector is finished when it is on its target (or as close as the
// bone lengths allow) and, with an orientation, turned within
// tolerance_m / kOrientationScale_m of it.
bool Finished(const IkProblem& problem, const Effector& e, double error_m, double angle_rad) {
  const double tolerance = problem.options.tolerance_m;
  return (error_m <= tolerance || error_m - e.lower_bound_m <= tolerance) &&
         angle_rad * kOrientationScale_m <= tolerance;
}

Progress Measure(const IkProblem& problem, const IkState& state) {
  Progress p;
  p.done = true;
  for (const Effector& e : problem.effectors) {
    const double error = (EffectorPosition(state, e) - e.target_m).norm();
    const double angle = OrientationError(state, e);
    p.error_m = std::max(p.error_m, error);
    p.angle_rad = std::max(p.angle_rad, angle);
    p.excess =
        std::max(p.excess, std::max(error - e.lower_bound_m, 0.0) + kOrientationScale_m * angle);
    p.done = p.done && Finished(problem, e, error, angle);
  }
  return p;
}

// Whether `a` is a better result than `b`: nearer, or (both within the
// tolerance) better turned.
bool Better(const IkProblem& problem, const Progress& a, const Progress& b) {
  const double tolerance = problem.options.tolerance_m;
  if (a.error_m <= tolerance && b.error_m <= tolerance) return a.angle_rad < b.angle_rad;
  return a.error_m < b.error_m;
}

// A restart: random in-limit rotations for the joints that move an
// effector that is not finished (the others keep what they reached).
void Randomize(const IkProblem& problem, Random* random, IkState* state) {
  std::vector<char> unfinished(problem.effectors.size(), 0);
  for (size_t k = 0; k < problem.effectors.size(); ++k) {
    const Effector& e = problem.effectors[k];
    const double error = (EffectorPosition(*state, e) - e.target_m).norm();
    unfinished[k] = Finished(problem, e, error, OrientationError(*state, e)) ? 0 : 1;
  }
  const auto rest = problem.skeleton->rest_locals();
  for (int j : problem.movable) {
    bool moves_unfinished = false;
    for (int k : problem.moves[U(j)]) moves_unfinished = moves_unfinished || unfinished[U(k)] != 0;
    if (!moves_unfinished) continue;
    state->local(j) = (rest[U(j)].rotation * RandomDelta(problem.limit(j), random)).normalized();
  }
  UpdateFrom(problem, state, problem.movable.front());
}

std::string Note(const IkProblem& problem, const IkState& state, bool converged) {
  std::string note;
  auto add = [&](const std::string& part) {
    if (!note.empty()) note += "; ";
    note += part;
  };
  for (const Effector& e : problem.effectors) {
    const double error = (EffectorPosition(state, e) - e.target_m).norm();
    if (error > problem.options.tolerance_m) {
      const double beyond = (e.target_m - state.model(e.base).translation_m).norm() - e.reach_m;
      std::string part = e.chain +
                         ": target not reached, the closest pose found leaves the effector " +
                         Metres(error) + " away";
      if (beyond > 0.0) {
        part += " (the target is beyond the chain's reach by " + Metres(beyond) + ")";
      } else {
        part += problem.options.respect_limits ? " (joint limits or iteration budget)"
                                               : " (iteration budget)";
      }
      add(part);
    }
    const double angle = OrientationError(state, e);
    if (angle > kOrientationNote_rad) {
      std::ostringstream out;
      out.precision(4);
      out << e.chain << ": orientation off by " << angle << " rad";
      add(out.str());
    }
  }
  if (note.empty() && !converged) note = "not converged";
  return note;
}

// q^t for a unit quaternion: the same axis, t times the angle.
Quat Power(const Quat& q, double t) {
  const Eigen::AngleAxisd aa(Canonicalize(q));
  return AxisAngle(aa.axis(), t * aa.angle());
}

// Near the edge of the workspace, and wherever a limit bends the path, CCD
// and FABRIK converge linearly and slowly: every step moves the joints a
// little further the same way. So after each step, Extrapolator tries
// continuing that move `factor_` times further (each joint by a power of
// its own turn, clamped) and keeps it only if it lowers the error, growing
// the factor when that works and shrinking it when not.
class Extrapolator {
 public:
  // Effectors that share no joints (each arm, say) are extrapolated, and
  // judged, separately: groups are the trees of movable joints, named by
  // their root (the effectors' base).
  explicit Extrapolator(const IkProblem& problem) : problem_(problem) {
    for (const Effector& e : problem.effectors) {
      if (std::find(bases_.begin(), bases_.end(), e.base) == bases_.end()) {
        bases_.push_back(e.base);
      }
    }
    factor_.assign(bases_.size(), kMinFactor);
  }

  void Reset() { std::fill(factor_.begin(), factor_.end(), kMinFactor); }
  void Before(const IkState& state) {
    before_.clear();
    for (int j : problem_.movable) before_.push_back(state.local(j));
  }
  void After(IkState* state) {
    after_.clear();
    for (int j : problem_.movable) after_.push_back(state->local(j));
    for (size_t g = 0; g < bases_.size(); ++g) {
      const int base = bases_[g];
      const double cost = GroupCost(*state, base);
      for (size_t i = 0; i < after_.size(); ++i) {
        const int j = problem_.movable[i];
        if (BaseOf(j) != base) continue;
        const Quat turn = before_[i].conjugate() * after_[i];
        state->local(j) =
            ClampLocal(problem_, j, (after_[i] * Power(turn, factor_[g])).normalized());
      }
      UpdateSubtree(problem_, state, base);
      if (GroupCost(*state, base) < cost) {
        factor_[g] = std::min(2.0 * factor_[g], kMaxFactor);
        continue;
      }
      for (size_t i = 0; i < after_.size(); ++i) {
        if (BaseOf(problem_.movable[i]) == base) state->local(problem_.movable[i]) = after_[i];
      }
      UpdateSubtree(problem_, state, base);
      factor_[g] = std::max(0.25 * factor_[g], kMinFactor);
    }
  }

 private:
  static constexpr double kMinFactor = 1.0;
  static constexpr double kMaxFactor = 64.0;

  // The root of the movable tree that joint j belongs to.
  int BaseOf(int j) const {
    while (problem_.tree_parent[U(j)] >= 0) j = problem_.tree_parent[U(j)];
    return j;
  }

  // Weighted squared distance (and orientation error in metres) of the
  // effectors hanging from `base`.
  double GroupCost(const IkState& state, int base) const {
    double cost = 0.0;
    for (const Effector& e : problem_.effectors) {
      if (e.base != base) continue;
      const double turn_m = kOrientationScale_m * OrientationError(state, e);
      cost +=
          e.weight * ((EffectorPosition(state, e) - e.target_m).squaredNorm() + turn_m * turn_m);
    }
    return cost;
  }

  const IkProblem& problem_;
  std::vector<int> bases_;
  std::vector<double> factor_;  // per group
  std::vector<Quat> before_, after_;
};

}  // namespace

Quat IkState::ParentRotation(const Skeleton& skeleton, int j) const {
  const int p = skeleton.parent(j);
  return p == Skeleton::kNoParent ? Quat::Identity() : models[U(p)].rotation;
}

Result<IkProblem> MakeProblem(const Skeleton& skeleton, const Pose& start,
                              std::span<const IkTarget> targets, const IkOptions& options) {
  const int n = skeleton.num_joints();
  if (start.local_rotations.size() != U(n)) {
    return Fail(ErrorCode::kInvalidArgument,
                "IK start pose has " + std::to_string(start.local_rotations.size()) +
                    " joint rotations; the skeleton has " + std::to_string(n) + " joints");
  }
  for (int j = 0; j < n; ++j) {
    if (!IsUnit(start.local_rotations[U(j)])) {
      return Fail(ErrorCode::kInvalidArgument, "IK start pose: the rotation of joint '" +
                                                   skeleton.name(j) + "' is not a unit quaternion");
    }
  }
  if (!start.root_translation_m.allFinite()) {
    return Fail(ErrorCode::kInvalidArgument, "IK start pose: root translation is not finite");
  }
  if (options.max_iterations < 0 || !std::isfinite(options.tolerance_m) ||
      options.tolerance_m < 0.0) {
    return Fail(ErrorCode::kInvalidArgument,
                "IK options: max_iterations and tolerance_m must not be negative");
  }
  if (targets.empty()) return Fail(ErrorCode::kInvalidArgument, "IK: no targets");

  IkProblem p;
  p.skeleton = &skeleton;
  p.options = options;
  p.is_movable.assign(U(n), 0);
  for (const IkTarget& t : targets) {
    const Chain* chain = skeleton.FindChain(t.chain);
    if (chain == nullptr) {
      return Fail(ErrorCode::kNotFound, "IK: the skeleton has no chain '" + t.chain + "'");
    }
    for (const Effector& e : p.effectors) {
      if (e.chain == t.chain) {
        return Fail(ErrorCode::kInvalidArgument, "IK: chain '" + t.chain + "' has two targets");
      }
    }
    if (!t.position_m.allFinite()) {
      return Fail(ErrorCode::kInvalidArgument,
                  "IK: the target position of chain '" + t.chain + "' is not finite");
    }
    if (!std::isfinite(t.weight) || t.weight <= 0.0) {
      return Fail(ErrorCode::kInvalidArgument,
                  "IK: the target weight of chain '" + t.chain + "' must be positive");
    }
    Effector e;
    e.chain = t.chain;
    e.tip = chain->joints.back();
    e.offset_m = chain->effector_offset_m;
    e.target_m = t.position_m;
    e.weight = t.weight;
    if (t.orientation.has_value()) {
      const Quat& q = *t.orientation;
      const bool zero = q.w() == 0.0 && q.x() == 0.0 && q.y() == 0.0 && q.z() == 0.0;
      if (!zero) {  // All-zero means "no orientation".
        if (!IsUnit(q)) {
          return Fail(ErrorCode::kInvalidArgument, "IK: the target orientation of chain '" +
                                                       t.chain + "' is not a unit quaternion");
        }
        e.orientation = q.normalized();
      }
    }
    for (int j : chain->joints) p.is_movable[U(j)] = 1;
    p.effectors.push_back(std::move(e));
  }
  for (int j = 0; j < n; ++j) {
    if (p.is_movable[U(j)] != 0) p.movable.push_back(j);
  }
  p.limits.resize(U(n));
  for (int j = 0; j < n; ++j) {
    p.limits[U(j)] = options.respect_limits ? skeleton.limits()[U(j)] : JointLimit::Free();
  }
  // Depth-first order makes every subtree a contiguous range.
  std::vector<int> size(U(n), 1);
  for (int j = n - 1; j > 0; --j) {
    const int parent = skeleton.parent(j);
    if (parent != Skeleton::kNoParent) size[U(parent)] += size[U(j)];
  }
  p.subtree_end.resize(U(n));
  for (int j = 0; j < n; ++j) p.subtree_end[U(j)] = j + size[U(j)];

  // The movable tree: nearest movable ancestors and the rigid offsets to
  // them (constant, because the joints in between do not move).
  std::vector<Transform> models(U(n));
  const bool fk = LocalToModel(skeleton, start, models);
  assert(fk);
  (void)fk;
  p.tree_parent.assign(U(n), -1);
  p.bone_m.assign(U(n), Vec3::Zero());
  for (int j : p.movable) {
    int a = skeleton.parent(j);
    while (a != Skeleton::kNoParent && p.is_movable[U(a)] == 0) a = skeleton.parent(a);
    p.tree_parent[U(j)] = a;
    if (a != Skeleton::kNoParent) {
      p.bone_m[U(j)] = models[U(a)].rotation.conjugate() *
                       (models[U(j)].translation_m - models[U(a)].translation_m);
    }
  }
  p.moves.assign(U(n), {});
  p.tip_of.assign(U(n), {});
  for (size_t k = 0; k < p.effectors.size(); ++k) {
    Effector& e = p.effectors[k];
    p.tip_of[U(e.tip)].push_back(static_cast<int>(k));
    e.reach_m = e.offset_m.norm();
    int j = e.tip;
    for (;;) {
      p.moves[U(j)].push_back(static_cast<int>(k));
      const int a = p.tree_parent[U(j)];
      if (a == -1) break;
      e.reach_m += p.bone_m[U(j)].norm();
      j = a;
    }
    e.base = j;
    e.lower_bound_m =
        std::max(0.0, (e.target_m - models[U(e.base)].translation_m).norm() - e.reach_m);
  }
  return p;
}

IkState StartState(const IkProblem& problem, const Pose& start) {
  IkState s;
  s.pose = start;
  for (int j : problem.movable) s.local(j) = ClampLocal(problem, j, s.local(j).normalized());
  s.models.resize(U(problem.num_joints()));
  UpdateFrom(problem, &s, 0);
  return s;
}

void UpdateSubtree(const IkProblem& problem, IkState* state, int j) {
  const Skeleton& skeleton = *problem.skeleton;
  const int end = problem.subtree_end[U(j)];
  for (int k = j; k < end; ++k) {
    const Transform local = LocalTransform(skeleton, state->pose, k);
    const int parent = skeleton.parent(k);
    state->models[U(k)] = parent == Skeleton::kNoParent ? local : state->models[U(parent)] * local;
  }
}

void UpdateFrom(const IkProblem& problem, IkState* state, int from) {
  const Skeleton& skeleton = *problem.skeleton;
  for (int k = from; k < skeleton.num_joints(); ++k) {
    const Transform local = LocalTransform(skeleton, state->pose, k);
    const int parent = skeleton.parent(k);
    state->models[U(k)] = parent == Skeleton::kNoParent ? local : state->models[U(parent)] * local;
  }
}

Vec3 EffectorPosition(const IkState& state, const Effector& e) {
  return state.model(e.tip).Apply(e.offset_m);
}

double MaxError(const IkProblem& problem, const IkState& state) {
  double worst = 0.0;
  for (const Effector& e : problem.effectors) {
    worst = std::max(worst, (EffectorPosition(state, e) - e.target_m).norm());
  }
  return worst;
}

double OrientationError(const IkState& state, const Effector& e) {
  if (!e.orientation.has_value()) return 0.0;
  return AngleBetween(state.model(e.tip).rotation, *e.orientation);
}

Quat ClampLocal(const IkProblem& problem, int j, const Quat& local) {
  const JointLimit& limit = problem.limit(j);
  if (limit.type == JointType::kFree) return local.normalized();
  const Quat& rest = problem.skeleton->rest_locals()[U(j)].rotation;
  return (rest * ClampToLimit(limit, rest.conjugate() * local)).normalized();
}

Quat TurnLocal(const Quat& parent_rotation, const Quat& local, const Quat& model_rotation) {
  return (parent_rotation.conjugate() * model_rotation * parent_rotation * local).normalized();
}

double BestAngleAbout(const Vec3& axis, std::span<const Vec3> r, std::span<const Vec3> s,
                      std::span<const double> w) {
  double sin_part = 0.0, cos_part = 0.0;
  for (size_t i = 0; i < r.size(); ++i) {
    const Vec3 rp = r[i] - r[i].dot(axis) * axis;
    const Vec3 sp = s[i] - s[i].dot(axis) * axis;
    sin_part += w[i] * axis.dot(rp.cross(sp));
    cos_part += w[i] * rp.dot(sp);
  }
  if (sin_part == 0.0 && cos_part == 0.0) return 0.0;
  return std::atan2(sin_part, cos_part);
}

Quat BestRotation(std::span<const Vec3> r, std::span<const Vec3> s, std::span<const double> w) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  double scale = 0.0;
  for (size_t i = 0; i < r.size(); ++i) {
    m += w[i] * r[i] * s[i].transpose();
    scale += w[i] * r[i].norm() * s[i].norm();
  }
  if (scale == 0.0) return Quat::Identity();
  // Maximising sum w (R r).s + eps trace(R) prefers the smallest rotation
  // among equally good ones.
  m += 1e-6 * scale * Eigen::Matrix3d::Identity();
  const double sxx = m(0, 0), sxy = m(0, 1), sxz = m(0, 2);
  const double syx = m(1, 0), syy = m(1, 1), syz = m(1, 2);
  const double szx = m(2, 0), szy = m(2, 1), szz = m(2, 2);
  Eigen::Matrix4d n;
  n << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,  //
      syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,   //
      szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,  //
      sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(n);
  const Eigen::Vector4d v = eigen.eigenvectors().col(3);
  const Quat q = QuatFromWxyz(v(0), v(1), v(2), v(3));
  const double norm = q.norm();
  if (!std::isfinite(norm) || norm < 1e-12) return Quat::Identity();
  return q.normalized();
}

uint64_t Random::Next() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double Random::Uniform(double lo, double hi) {
  const double unit = static_cast<double>(Next() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * unit;
}

Quat RandomDelta(const JointLimit& limit, Random* random) {
  switch (limit.type) {
    case JointType::kHinge:
      return AxisAngle(limit.hinge_axis, random->Uniform(limit.min_rad, limit.max_rad));
    case JointType::kBall: {
      const double sa = random->Uniform(-limit.swing_a_neg_rad, limit.swing_a_pos_rad);
      const double sb = random->Uniform(-limit.swing_b_neg_rad, limit.swing_b_pos_rad);
      const double twist = random->Uniform(limit.twist_min_rad, limit.twist_max_rad);
      const Vec3 rv = sa * limit.swing_axis_a + sb * limit.twist_axis.cross(limit.swing_axis_a);
      const double angle = rv.norm();
      const Quat swing = angle > 0.0 ? AxisAngle(rv / angle, angle) : Quat::Identity();
      return ClampToLimit(limit, swing * AxisAngle(limit.twist_axis, twist));
    }
    case JointType::kFree: {
      // A rotation vector uniform in a ball of radius pi.
      Vec3 v;
      do {
        v = Vec3(random->Uniform(-1, 1), random->Uniform(-1, 1), random->Uniform(-1, 1));
      } while (v.squaredNorm() > 1.0 || v.squaredNorm() < 1e-12);
      const double angle = std::numbers::pi * v.norm();
      return AxisAngle(v.normalized(), angle);
    }
  }
  return Quat::Identity();
}

IkResult RunIterations(const IkProblem& problem, IkState state, Iteration* iteration) {
  const int budget = problem.options.max_iterations;
  Progress progress = Measure(problem, state);
  IkState best = state;
  Progress best_progress = progress;
  int used = 0;
  Random random(0x9b05e8d1d9e1a2c3ull);
  Extrapolator extrapolator(problem);
  const bool extrapolate = iteration->Extrapolate();
  for (int attempt = 0; !best_progress.done && used < budget; ++attempt) {
    if (attempt > 0) {
      Randomize(problem, &random, &state);
      progress = Measure(problem, state);
      if (Better(problem, progress, best_progress)) {
        best = state;
        best_progress = progress;
        if (progress.done) break;
      }
    }
    iteration->Reset(state);
    extrapolator.Reset();
    // history[i % kStallWindow]: the excess i steps into this attempt.
    std::array<double, kStallWindow> history{};
    history[0] = progress.excess;
    for (int step = 1; used < budget; ++step) {
      if (extrapolate) extrapolator.Before(state);
      iteration->Step(&state);
      if (extrapolate) extrapolator.After(&state);
      ++used;
      progress = Measure(problem, state);
      if (!std::isfinite(progress.error_m)) break;  // Defensive: never return NaN.
      if (Better(problem, progress, best_progress)) {
        best = state;
        best_progress = progress;
      }
      if (progress.done) break;
      double& slot = history[static_cast<size_t>(step % kStallWindow)];
      if (step >= kStallWindow && progress.excess > kStallRatio * slot) break;
      slot = progress.excess;
    }
  }
  IkResult result;
  result.converged = best_progress.error_m <= problem.options.tolerance_m;
  result.reached = result.converged;
  result.error_m = best_progress.error_m;
  result.iterations = used;
  result.note = Note(problem, best, result.converged);
  result.pose = std::move(best.pose);
  return result;
}

}  // namespace pb::ik_internal
