#include "bench/kdl_arm.h"

#include <cassert>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <vector>

#include <kdl/frames.hpp>
#include <kdl/joint.hpp>
#include <kdl/segment.hpp>

namespace pb::bench {
namespace {

KDL::Vector ToKdl(const Vec3& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

// The rest translation of joint `j` in its parent's frame.
KDL::Frame Offset(const Vec3& translation_m) { return KDL::Frame(ToKdl(translation_m)); }

KDL::Segment Revolute(const std::string& name, const Vec3& axis, const KDL::Frame& tip) {
  return KDL::Segment(name, KDL::Joint(name, KDL::Vector::Zero(), ToKdl(axis), KDL::Joint::RotAxis),
                      tip);
}

KDL::Chain BuildChain(const BenchArm& arm) {
  const auto rest = arm.skeleton.rest_locals();
  for (const int j : arm.chain->joints) {
    // The chain composes joint rotations only: rest rotations must be none.
    assert(rest[static_cast<size_t>(j)].rotation.isApprox(Quat::Identity(), 0.0));
    (void)j;
  }
  // The shoulder sits at the model origin (base and shoulder rest at 0).
  assert(rest[static_cast<size_t>(arm.shoulder)].translation_m.isZero(0.0));
  const KDL::Frame none = KDL::Frame::Identity();
  KDL::Chain chain;
  chain.addSegment(Revolute("shoulder_a", arm.axes[0], none));
  chain.addSegment(Revolute("shoulder_b", arm.axes[1], none));
  chain.addSegment(Revolute("shoulder_twist", arm.axes[2],
                            Offset(rest[static_cast<size_t>(arm.elbow)].translation_m)));
  chain.addSegment(Revolute("elbow", arm.axes[3],
                            Offset(rest[static_cast<size_t>(arm.wrist)].translation_m)));
  chain.addSegment(Revolute("forearm_twist", arm.axes[4], none));
  chain.addSegment(Revolute("wrist_a", arm.axes[5], none));
  chain.addSegment(Revolute("wrist_b", arm.axes[6], Offset(arm.chain->effector_offset_m)));
  assert(chain.getNrOfJoints() == kArmDofs);
  return chain;
}

Vec3 FromKdl(const KDL::Vector& v) { return Vec3(v.x(), v.y(), v.z()); }

Eigen::Matrix3d FromKdl(const KDL::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) m(i, k) = r(i, k);
  }
  return m;
}

}  // namespace

int KdlArm::PositionOnlyFk::JntToCart(const KDL::JntArray& q, KDL::Frame& out, int segment) {
  const int rc = fk_.JntToCart(q, out, segment);
  out.M = KDL::Rotation::Identity();
  return rc;
}

int KdlArm::PositionOnlyFk::JntToCart(const KDL::JntArray& q, std::vector<KDL::Frame>& out,
                                      int segment) {
  const int rc = fk_.JntToCart(q, out, segment);
  for (KDL::Frame& f : out) f.M = KDL::Rotation::Identity();
  return rc;
}

KdlArm::KdlArm(const BenchArm& arm, const KdlOptions& options)
    : chain_(BuildChain(arm)), fk_(chain_), nr_fk_(chain_), nr_vel_(chain_) {
  Eigen::Matrix<double, 6, 1> position_only;
  position_only << 1.0, 1.0, 1.0, 0.0, 0.0, 0.0;
  lma_ = std::make_unique<KDL::ChainIkSolverPos_LMA>(chain_, position_only, options.eps_m,
                                                     options.lma_max_iterations);
  Eigen::MatrixXd weight_ts = Eigen::MatrixXd::Zero(6, 6);
  weight_ts.topLeftCorner<3, 3>().setIdentity();
  const int rc = nr_vel_.setWeightTS(weight_ts);
  assert(rc == KDL::SolverI::E_NOERROR);
  (void)rc;
  // The zeroed rotation rows give zero singular values, which wdls damps
  // with lambda (0/0 without it).
  nr_vel_.setLambda(options.wdls_lambda);
  KDL::JntArray q_min(kArmDofs), q_max(kArmDofs);
  for (unsigned i = 0; i < kArmDofs; ++i) {
    q_min(i) = arm.min_rad[i];
    q_max(i) = arm.max_rad[i];
  }
  nr_jl_ = std::make_unique<KDL::ChainIkSolverPos_NR_JL>(
      chain_, q_min, q_max, nr_fk_, nr_vel_, static_cast<unsigned>(options.nr_jl_max_iterations),
      options.eps_m);
}

Vec3 KdlArm::Effector(const KDL::JntArray& q) {
  KDL::Frame f;
  const int rc = fk_.JntToCart(q, f);
  assert(rc >= 0);
  (void)rc;
  return FromKdl(f.p);
}

Transform KdlArm::SegmentFrame(const KDL::JntArray& q, int segment) {
  KDL::Frame f;
  const int rc = fk_.JntToCart(q, f, segment);
  assert(rc >= 0);
  (void)rc;
  return Transform{FromKdl(f.p), Quat(FromKdl(f.M))};
}

int KdlArm::SolveLma(const KDL::JntArray& q_init, const KDL::Frame& target,
                     KDL::JntArray* q_out) {
  return lma_->CartToJnt(q_init, target, *q_out);
}

int KdlArm::SolveNrJl(const KDL::JntArray& q_init, const KDL::Frame& target,
                      KDL::JntArray* q_out) {
  return nr_jl_->CartToJnt(q_init, target, *q_out);
}

KDL::JntArray ToKdl(const ArmJoints& q) {
  KDL::JntArray out(kArmDofs);
  for (unsigned i = 0; i < kArmDofs; ++i) out(i) = q[i];
  return out;
}

ArmJoints FromKdl(const KDL::JntArray& q) {
  assert(q.rows() == kArmDofs);
  ArmJoints out{};
  for (unsigned i = 0; i < kArmDofs; ++i) out[i] = q(i);
  return out;
}

std::string CheckSameKinematics(const BenchArm& arm, KdlArm& kdl, int samples,
                                double tolerance) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::vector<Transform> models(static_cast<size_t>(arm.skeleton.num_joints()));
  for (int s = 0; s <= samples; ++s) {
    ArmJoints q{};  // s == 0: the rest pose
    if (s > 0) {
      for (double& v : q) v = angle(rng);
    }
    const Pose pose = ArmPose(arm, q);
    const Vec3 effector = ArmEffector(arm, pose, models);
    const Transform& wrist = models[static_cast<size_t>(arm.wrist)];
    const KDL::JntArray kq = ToKdl(q);
    const Transform kdl_wrist = kdl.SegmentFrame(kq, 4);  // after the elbow segment
    const Transform kdl_tip = kdl.SegmentFrame(kq, -1);
    const double d_wrist = (wrist.translation_m - kdl_wrist.translation_m).norm();
    const double d_effector = (effector - kdl_tip.translation_m).norm();
    const double d_rotation = (wrist.rotation.toRotationMatrix() -
                               kdl_tip.rotation.toRotationMatrix())
                                  .cwiseAbs()
                                  .maxCoeff();
    if (!(d_wrist <= tolerance && d_effector <= tolerance && d_rotation <= tolerance)) {
      std::ostringstream out;
      out << "sample " << s << ": wrist differs by " << d_wrist << " m, effector by "
          << d_effector << " m, tip rotation by " << d_rotation << " (q =";
      for (const double v : q) out << ' ' << v;
      out << ")";
      return out.str();
    }
  }
  return {};
}

}  // namespace pb::bench
