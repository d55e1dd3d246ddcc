// bench/kdl_arm.h: the bench arm (bench/bench_arm.h) as an Orocos KDL chain,
// and KDL's position IK solvers set up for position-only targets.
//
// Only the benchmark links KDL (Debian's liborocos-kdl-dev); nothing in
// posebridge's libraries does.
//
// KdlArm builds 7 RotAxis segments with the BenchArm's revolute axes and
// rest translations, so KDL FK of a joint vector equals posebridge FK of
// ArmPose() of the same vector (CheckSameKinematics() verifies it).
//
// The solvers, both starting from the joint vector passed in:
//   LMA    ChainIkSolverPos_LMA with task-space weights (1, 1, 1, 0, 0, 0):
//          only the position error counts; no joint limits.
//   NR_JL  ChainIkSolverPos_NR_JL with the BenchArm's box limits, driven by
//          ChainIkSolverVel_wdls with the same position-only task weights.
//          NR_JL tests convergence on the full twist, so its FK solver is
//          wrapped to report every frame with the identity rotation and the
//          targets have the identity rotation: the rotational error is
//          always zero and only the position is solved.
// Both stop when the position error is below `eps_m`.
//
// Ownership: a KdlArm owns its chain and solvers (which hold references to
// the chain), so it is neither copyable nor movable; keep it in place.
// Thread safety: KDL solvers keep scratch state: one thread per KdlArm.
#pragma once

#include <memory>
#include <string>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/jntarray.hpp>

#include "bench/bench_arm.h"

namespace pb::bench {

struct KdlOptions {
  double eps_m = 1e-5;       // stop when the position error is below this
  int lma_max_iterations = 500;    // KDL's default
  int nr_jl_max_iterations = 100;  // KDL's default
  double wdls_lambda = 1e-3;  // damping of (near-)zero singular values
};

class KdlArm {
 public:
  KdlArm(const BenchArm& arm, const KdlOptions& options);
  KdlArm(const KdlArm&) = delete;
  KdlArm& operator=(const KdlArm&) = delete;

  const KDL::Chain& chain() const { return chain_; }

  // Model-space end effector of joint vector `q` by KDL FK.
  Vec3 Effector(const KDL::JntArray& q);
  // Model-space transform of the end of segment `segment` (1-based count
  // of segments, as ChainFkSolverPos_recursive takes it; -1: the tip).
  Transform SegmentFrame(const KDL::JntArray& q, int segment);

  // Each returns KDL's error code (>= 0 is success by KDL's account).
  int SolveLma(const KDL::JntArray& q_init, const KDL::Frame& target, KDL::JntArray* q_out);
  int SolveNrJl(const KDL::JntArray& q_init, const KDL::Frame& target,
                KDL::JntArray* q_out);
  // KDL's description of a SolveLma() / SolveNrJl() return code.
  std::string LmaError(int rc) const { return lma_->strError(rc); }
  std::string NrJlError(int rc) const { return nr_jl_->strError(rc); }

 private:
  // ChainFkSolverPos_recursive with every rotation reported as the identity.
  class PositionOnlyFk : public KDL::ChainFkSolverPos {
   public:
    explicit PositionOnlyFk(const KDL::Chain& chain) : fk_(chain) {}
    int JntToCart(const KDL::JntArray& q, KDL::Frame& out, int segment = -1) override;
    int JntToCart(const KDL::JntArray& q, std::vector<KDL::Frame>& out,
                  int segment = -1) override;
    void updateInternalDataStructures() override { fk_.updateInternalDataStructures(); }

   private:
    KDL::ChainFkSolverPos_recursive fk_;
  };

  KDL::Chain chain_;
  KDL::ChainFkSolverPos_recursive fk_;
  std::unique_ptr<KDL::ChainIkSolverPos_LMA> lma_;
  PositionOnlyFk nr_fk_;
  KDL::ChainIkSolverVel_wdls nr_vel_;
  std::unique_ptr<KDL::ChainIkSolverPos_NR_JL> nr_jl_;
};

// The joint vector as a KDL JntArray and back.
KDL::JntArray ToKdl(const ArmJoints& q);
ArmJoints FromKdl(const KDL::JntArray& q);

// Compares posebridge FK with KDL FK on `samples` random joint vectors
// (uniform in [-pi, pi] per joint, plus the rest pose): wrist position,
// effector position and tip rotation must agree to `tolerance` (metres,
// and rotation-matrix entries). Returns an empty string when they do, or
// a description of the first disagreement.
std::string CheckSameKinematics(const BenchArm& arm, KdlArm& kdl, int samples,
                                double tolerance);

}  // namespace pb::bench
