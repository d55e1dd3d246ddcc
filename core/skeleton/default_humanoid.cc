#include "core/skeleton/default_humanoid.h"

#include <cassert>
#include <utility>

#include "core/skeleton/skeleton_builder.h"

namespace pb {
namespace {

RawJoint J(std::string name, double x, double y, double z,
           std::vector<RawJoint> children = {}) {
  RawJoint j;
  j.name = std::move(name);
  j.rest_local.translation_m = Vec3(x, y, z);
  j.children = std::move(children);
  return j;
}

// Segment lengths (m) after common anthropometric tables for a 1.75 m adult
// (Winter, "Biomechanics and Motor Control of Human Movement", segment
// lengths as fractions of height H: upper arm 0.186 H, forearm 0.146 H,
// thigh 0.245 H, shank 0.246 H), rounded to the centimetre.
RawJoint Arm(const char* side, double sign) {
  const std::string s = side;
  return J(s + "_shoulder", sign * 0.19, 0.19, 0.0,
           {J(s + "_elbow", 0.0, -0.30, 0.0, {J(s + "_wrist", 0.0, -0.26, 0.0)})});
}

RawJoint Leg(const char* side, double sign) {
  const std::string s = side;
  return J(s + "_hip", sign * 0.09, -0.05, 0.0,
           {J(s + "_knee", 0.0, -0.43, 0.0, {J(s + "_ankle", 0.0, -0.40, 0.0)})});
}

}  // namespace

RawSkeleton DefaultHumanoidRaw() {
  RawSkeleton raw;
  raw.roots.push_back(J(
      "pelvis_root", 0.0, 0.98, 0.0,
      {J("waist", 0.0, 0.10, 0.0,
         {J("chest", 0.0, 0.20, 0.0,
            {J("neck", 0.0, 0.20, 0.0, {J("head", 0.0, 0.10, 0.0)}),
             Arm("l", 1.0), Arm("r", -1.0)})}),
       Leg("l", 1.0), Leg("r", -1.0)}));
  raw.chains.push_back({"l_arm", "l_shoulder", "l_wrist"});
  raw.chains.push_back({"r_arm", "r_shoulder", "r_wrist"});
  return raw;
}

Skeleton DefaultHumanoid() {
  Result<Skeleton> built = BuildSkeleton(DefaultHumanoidRaw());
  assert(built.has_value());
  return std::move(built).value();
}

}  // namespace pb
