#include "core/kinematics/ik_fabrik.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "core/kinematics/internal/ik_common.h"

namespace pb {
namespace {

using ik_internal::Effector;
using ik_internal::IkProblem;
using ik_internal::IkState;

// Vectors shorter than this give no direction.
constexpr double kMinLength_m = 1e-9;

size_t U(int i) { return static_cast<size_t>(i); }

// A child of a movable joint in the FABRIK tree: a movable joint, or an
// effector hanging from its tip.
struct Node {
  bool is_effector = false;
  int index = 0;  // joint index, or index into problem.effectors
};

class FabrikIteration final : public ik_internal::Iteration {
 public:
  explicit FabrikIteration(const IkProblem& problem)
      : problem_(problem),
        children_(U(problem.num_joints())),
        weight_(U(problem.num_joints()), 0.0),
        q_(U(problem.num_joints()), Vec3::Zero()),
        m_(U(problem.num_joints()), Quat::Identity()) {
    for (int j : problem.movable) {
      for (int k : problem.tip_of[U(j)]) children_[U(j)].push_back({true, k});
      const int parent = problem.tree_parent[U(j)];
      if (parent >= 0) children_[U(parent)].push_back({false, j});
      for (int k : problem.moves[U(j)]) weight_[U(j)] += problem.effectors[U(k)].weight;
    }
  }

  void Step(IkState* state) override {
    Backward(*state);
    Forward(state);
  }
  bool Extrapolate() const override { return true; }

 private:
  double NodeWeight(const Node& n) const {
    return n.is_effector ? problem_.effectors[U(n.index)].weight : weight_[U(n.index)];
  }
  // Where the backward pass wants the node.
  const Vec3& Desired(const Node& n) const {
    return n.is_effector ? problem_.effectors[U(n.index)].target_m : q_[U(n.index)];
  }
  // The node's position in its parent joint's local frame.
  Vec3 Bone(const Node& n) const {
    return n.is_effector ? problem_.effectors[U(n.index)].offset_m : problem_.bone_m[U(n.index)];
  }

  // Backward: from the effectors to the roots. Each joint gets a position
  // q_ (its bone length from its child, towards where it is now) and a
  // frame m_ (its model rotation) such that the child's rotation relative
  // to it is within the child's limit.
  void Backward(const IkState& state) {
    for (auto it = problem_.movable.rbegin(); it != problem_.movable.rend(); ++it) {
      const int j = *it;
      const Vec3 p = state.model(j).translation_m;
      const Quat current = state.model(j).rotation;
      Vec3 sum = Vec3::Zero();
      double total = 0.0;
      Eigen::Vector4d frames = Eigen::Vector4d::Zero();  // w, x, y, z
      // A joint with several joint children (a sub-base: the chest, for
      // arms from the waist) is one rigid body: aim it at all of them at
      // once, from where it is now.
      Quat aimed_all = current;
      if (children_[U(j)].size() > 1) {
        r_.clear();
        s_.clear();
        w_.clear();
        for (const Node& n : children_[U(j)]) {
          const Vec3 r = current * Bone(n);
          const Vec3 d =
              (n.is_effector ? problem_.effectors[U(n.index)].target_m : q_[U(n.index)]) - p;
          if (r.norm() < kMinLength_m || d.norm() < kMinLength_m) continue;
          r_.push_back(r);
          s_.push_back(d);
          w_.push_back(NodeWeight(n));
        }
        aimed_all = (ik_internal::BestRotation(r_, s_, w_) * current).normalized();
      }
      for (const Node& n : children_[U(j)]) {
        Vec3 q;
        Quat m;
        if (n.is_effector) {
          const Effector& e = problem_.effectors[U(n.index)];
          if (e.orientation.has_value()) {
            m = *e.orientation;
            q = e.target_m - m * e.offset_m;
          } else {
            const Vec3 bone = current * e.offset_m;
            q = Toward(e.target_m, p, bone);
            m = Turned(current, bone, e.target_m - q);
          }
        } else {
          const int c = n.index;
          const Vec3 bone = problem_.bone_m[U(c)];
          const Quat aimed = children_[U(j)].size() > 1
                                 ? aimed_all
                                 : Turned(current, current * bone, q_[U(c)] - p);
          m = problem_.limit(c).type == JointType::kHinge ? HingeParentFrame(c, q_[U(c)] - p)
                                                          : ConstrainedParentFrame(c, aimed);
          q = q_[U(c)] - m * bone;
        }
        const double w = NodeWeight(n);
        sum += w * q;
        total += w;
        Eigen::Vector4d v(m.w(), m.x(), m.y(), m.z());
        if (frames.dot(v) < 0.0) v = -v;
        frames += w * v;
      }
      q_[U(j)] = sum / total;
      const double norm = frames.norm();
      m_[U(j)] = norm > 1e-12
                     ? QuatFromWxyz(frames(0), frames(1), frames(2), frames(3)).normalized()
                     : current;
    }
  }

  // A ball (or free) child c: j's frame `aimed` (its bone pointed at c),
  // changed as little as c's limit requires given c's backward frame.
  Quat ConstrainedParentFrame(int c, const Quat& aimed) const {
    const Quat allowed =
        ik_internal::ClampLocal(problem_, c, (aimed.conjugate() * m_[U(c)]).normalized());
    return (m_[U(c)] * allowed.conjugate()).normalized();
  }

  // A hinge child c fixes j's frame up to its bend: m_j = m_c * delta^-1 *
  // rest_c^-1 with delta = R(axis, angle). Pick the angle within the range
  // that best points j's bone along `direction` (towards c).
  Quat HingeParentFrame(int c, const Vec3& direction) const {
    const JointLimit& limit = problem_.limit(c);
    const Quat& rest = problem_.skeleton->rest_locals()[U(c)].rotation;
    const Vec3 v = rest.conjugate() * problem_.bone_m[U(c)];  // j's bone in c's hinge frame
    const Vec3 target = m_[U(c)].conjugate() * direction;
    const Vec3 r[1] = {v};
    const Vec3 s[1] = {target};
    const double w[1] = {1.0};
    // R(axis, -angle) v along target.
    const double angle = ClampAngle(-ik_internal::BestAngleAbout(limit.hinge_axis, r, s, w),
                                    limit.min_rad, limit.max_rad);
    return (m_[U(c)] * AxisAngle(limit.hinge_axis, -angle) * rest.conjugate()).normalized();
  }

  // The angle in [lo, hi] nearest to `angle` around the circle.
  static double ClampAngle(double angle, double lo, double hi) {
    if (angle >= lo && angle <= hi) return angle;
    auto gap = [](double a, double b) {
      return std::abs(std::remainder(a - b, 2.0 * std::numbers::pi));
    };
    return gap(angle, lo) <= gap(angle, hi) ? lo : hi;
  }

  // Forward: from the roots outwards, in joint order, so that every joint's
  // position is final (from its parent) before it turns.
  void Forward(IkState* state) {
    const Skeleton& skeleton = *problem_.skeleton;
    const auto rest = skeleton.rest_locals();
    for (int j = problem_.movable.front(); j < skeleton.num_joints(); ++j) {
      const int parent = skeleton.parent(j);
      const Transform local_before{
          j == 0 ? state->pose.root_translation_m : rest[U(j)].translation_m, state->local(j)};
      state->models[U(j)] =
          parent == Skeleton::kNoParent ? local_before : state->models[U(parent)] * local_before;
      if (!problem_.IsMovable(j)) continue;
      const Quat parent_rotation =
          parent == Skeleton::kNoParent ? Quat::Identity() : state->models[U(parent)].rotation;
      state->local(j) = Turn(*state, j, parent_rotation);
      state->models[U(j)].rotation = (parent_rotation * state->local(j)).normalized();
    }
  }

  // Joint j's new local rotation in the forward pass: its backward frame,
  // turned so that its bones point from where j really is to the positions
  // the backward pass chose, clamped to its limit.
  Quat Turn(const IkState& state, int j, const Quat& parent_rotation) {
    const Vec3 position = state.model(j).translation_m;
    for (const Node& n : children_[U(j)]) {
      if (n.is_effector && problem_.effectors[U(n.index)].orientation.has_value()) {
        return ik_internal::ClampLocal(
            problem_, j,
            (parent_rotation.conjugate() * *problem_.effectors[U(n.index)].orientation)
                .normalized());
      }
    }
    const JointLimit& limit = problem_.limit(j);
    const bool hinge = limit.type == JointType::kHinge;
    // A hinge turns about its axis from where it is; anything else starts
    // from its backward frame, which carries the twist the joints below need.
    const Quat frame = hinge ? state.model(j).rotation : m_[U(j)];
    r_.clear();
    s_.clear();
    w_.clear();
    for (const Node& n : children_[U(j)]) {
      const Vec3 r = frame * Bone(n);
      const Vec3 s = Desired(n) - position;
      if (r.norm() < kMinLength_m || s.norm() < kMinLength_m) continue;
      r_.push_back(r);
      s_.push_back(s);
      w_.push_back(NodeWeight(n));
    }
    if (hinge) {
      if (r_.empty()) return state.local(j);
      const Vec3 axis = (frame * limit.hinge_axis).normalized();
      const double angle = ik_internal::BestAngleAbout(axis, r_, s_, w_);
      return ik_internal::ClampLocal(
          problem_, j, (state.local(j) * AxisAngle(limit.hinge_axis, angle)).normalized());
    }
    Quat m = frame;
    if (r_.size() == 1) {
      m = Quat::FromTwoVectors(r_[0], s_[0]) * frame;
      const int c = SingleHingeChild(j);
      if (c >= 0) return TwistForHinge(state, j, position, parent_rotation, m, c);
    } else if (r_.size() > 1) {
      m = ik_internal::BestRotation(r_, s_, w_) * frame;
    }
    return ik_internal::ClampLocal(problem_, j, (parent_rotation.conjugate() * m).normalized());
  }

  // j's only child, if it is a hinge joint (else -1).
  int SingleHingeChild(int j) const {
    const std::vector<Node>& children = children_[U(j)];
    if (children.size() != 1 || children[0].is_effector) return -1;
    return problem_.limit(children[0].index).type == JointType::kHinge ? children[0].index : -1;
  }

  // Ball joint j with model rotation `aimed` points its bone at its hinge
  // child c; any twist about that bone keeps c in place but swings c's
  // hinge plane. Choose the twist (none, or one of the two that put c's
  // next position in the plane) whose clamped result, followed by c's own
  // clamped turn, lands c and its children nearest to where the backward
  // pass wants them. Returns j's local rotation.
  Quat TwistForHinge(const IkState& state, int j, const Vec3& position, const Quat& parent_rotation,
                     const Quat& aimed, int c) {
    const JointLimit& hinge = problem_.limit(c);
    const Quat& old_c = state.local(c);
    const Vec3 bone = problem_.bone_m[U(c)];
    const Vec3 u = (aimed * bone).normalized();
    const std::vector<Node>& grandchildren = children_[U(c)];
    double candidates[3] = {0.0, 0.0, 0.0};
    int count = 1;
    if (!grandchildren.empty()) {
      const Vec3 w = Desired(grandchildren.front()) - (position + aimed * bone);
      // c's hinge axis, split along and across u; a twist t about u puts it
      // at along + cos(t) across + sin(t) u x across.
      const Vec3 a = aimed * old_c * hinge.hinge_axis;
      const Vec3 along = a.dot(u) * u;
      const Vec3 across = a - along;
      const double ca = across.dot(w), cb = u.cross(across).dot(w), cc = along.dot(w);
      const double radius = std::sqrt(ca * ca + cb * cb);
      if (radius > 1e-12) {
        const double phase = std::atan2(cb, ca);
        const double spread = std::acos(std::clamp(-cc / radius, -1.0, 1.0));
        candidates[count++] = phase + spread;
        candidates[count++] = phase - spread;
      }
    }
    Quat best = state.local(j);
    double best_cost = std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i) {
      const Quat local = ik_internal::ClampLocal(
          problem_, j,
          (parent_rotation.conjugate() * AxisAngle(u, candidates[i]) * aimed).normalized());
      const Quat rotation = parent_rotation * local;
      const Vec3 pc = position + rotation * bone;
      double cost = weight_[U(c)] * (pc - q_[U(c)]).squaredNorm();
      if (!grandchildren.empty()) {
        const Quat c_rotation = rotation * old_c;
        r_.clear();
        s_.clear();
        w_.clear();
        for (const Node& g : grandchildren) {
          r_.push_back(c_rotation * Bone(g));
          s_.push_back(Desired(g) - pc);
          w_.push_back(NodeWeight(g));
        }
        const double angle =
            ik_internal::BestAngleAbout((c_rotation * hinge.hinge_axis).normalized(), r_, s_, w_);
        const Quat new_c = ik_internal::ClampLocal(
            problem_, c, (old_c * AxisAngle(hinge.hinge_axis, angle)).normalized());
        for (size_t g = 0; g < grandchildren.size(); ++g) {
          const Vec3 gp = pc + rotation * new_c * Bone(grandchildren[g]);
          cost += w_[g] * (gp - Desired(grandchildren[g])).squaredNorm();
        }
      }
      if (cost < best_cost) {
        best_cost = cost;
        best = local;
      }
    }
    return best;
  }

  // `from` + |bone| towards `toward` (FABRIK's placement of a joint at its
  // bone length from its child); keeps the bone's direction if degenerate.
  static Vec3 Toward(const Vec3& from, const Vec3& toward, const Vec3& bone) {
    const Vec3 d = toward - from;
    if (d.norm() < kMinLength_m) return from - bone;
    return from + bone.norm() * d.normalized();
  }

  // `frame` turned by the shortest arc that takes `bone` to `direction`.
  static Quat Turned(const Quat& frame, const Vec3& bone, const Vec3& direction) {
    if (bone.norm() < kMinLength_m || direction.norm() < kMinLength_m) return frame;
    return (Quat::FromTwoVectors(bone, direction) * frame).normalized();
  }

  const IkProblem& problem_;
  std::vector<std::vector<Node>> children_;  // per movable joint
  std::vector<double> weight_;               // per joint: weight of the effectors below
  std::vector<Vec3> q_;                      // per joint: backward-pass position
  std::vector<Quat> m_;                      // per joint: backward-pass model rotation
  std::vector<Vec3> r_, s_;
  std::vector<double> w_;
};

class FabrikSolver final : public IkSolver {
 public:
  std::string_view name() const override { return "fabrik"; }

  Result<IkResult> Solve(const Skeleton& skeleton, const Pose& start,
                         std::span<const IkTarget> targets,
                         const IkOptions& options) const override {
    Result<IkProblem> problem = ik_internal::MakeProblem(skeleton, start, targets, options);
    if (!problem) return Fail(problem.error());
    FabrikIteration iteration(*problem);
    return ik_internal::RunIterations(*problem, ik_internal::StartState(*problem, start),
                                      &iteration);
  }
};

}  // namespace

std::unique_ptr<IkSolver> MakeFabrikSolver() { return std::make_unique<FabrikSolver>(); }

}  // namespace pb
