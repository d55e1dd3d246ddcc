#include "core/kinematics/ik_solver.h"

#include <cassert>
#include <string>

#include "core/kinematics/ik_analytic_arm.h"
#include "core/kinematics/ik_ccd.h"
#include "core/kinematics/ik_dls.h"
#include "core/kinematics/ik_fabrik.h"

namespace pb {

Result<std::unique_ptr<IkSolver>> MakeIkSolver(std::string_view name) {
  if (name == "ccd") return MakeCcdSolver();
  if (name == "fabrik") return MakeFabrikSolver();
  if (name == "dls") return MakeDlsSolver();
  if (name == "analytic") return MakeAnalyticArmSolver();
  return Fail(ErrorCode::kNotFound,
              "unknown IK solver '" + std::string(name) + "' (known: ccd, fabrik, dls, analytic)");
}

Vec3 EffectorPosition(const Skeleton& skeleton, const Chain& chain, const Pose& pose) {
  assert(pose.local_rotations.size() == static_cast<size_t>(skeleton.num_joints()));
  assert(!chain.joints.empty());
  // Compose the tip's model transform up its ancestors; no buffers needed.
  const auto rest = skeleton.rest_locals();
  Vec3 p = chain.effector_offset_m;
  for (int j = chain.joints.back(); j != Skeleton::kNoParent; j = skeleton.parent(j)) {
    const auto u = static_cast<size_t>(j);
    const Vec3 translation = j == 0 ? pose.root_translation_m : rest[u].translation_m;
    p = translation + pose.local_rotations[u] * p;
  }
  return p;
}

}  // namespace pb
