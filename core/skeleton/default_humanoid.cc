#include "core/skeleton/default_humanoid.h"

#include <cassert>
#include <numbers>
#include <utility>

#include "core/skeleton/skeleton_builder.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

RawJoint J(std::string name, double x, double y, double z,
           std::vector<RawJoint> children = {}) {
  RawJoint j;
  j.name = std::move(name);
  j.rest_local.translation_m = Vec3(x, y, z);
  j.children = std::move(children);
  return j;
}

RawJoint Limited(RawJoint j, JointLimit limit) {
  j.limit = limit;
  return j;
}

// Anatomical ranges of motion, degrees; docs/kinematics/joint-limits.md
// gives each value, its source and the sign conventions. Axes are the
// joints' local axes at rest: X to the figure's left, Y up, Z forward.
// Limbs hang along -Y, so their twist axis is -Y; the spine's is +Y.
// A ball's swing is about X (a) and about b = twist x X.
JointLimit Ball(const Vec3& twist, double a_neg, double a_pos, double b_neg, double b_pos,
                double twist_min, double twist_max) {
  return JointLimit::Ball(twist, Vec3::UnitX(), a_neg * kDeg, a_pos * kDeg, b_neg * kDeg,
                          b_pos * kDeg, twist_min * kDeg, twist_max * kDeg);
}

// Segment lengths (m) after common anthropometric tables for a 1.75 m adult
// (Winter, "Biomechanics and Motor Control of Human Movement", segment
// lengths as fractions of height H: upper arm 0.186 H, forearm 0.146 H,
// thigh 0.245 H, shank 0.246 H), rounded to the centimetre.
// For limbs (twist -Y), b = -Y x X = +Z: a positive b swing moves the limb
// toward +X, which is abduction on the left and adduction on the right, so
// the right side swaps the b range (`left` selects).
RawJoint Arm(const char* side, double sign) {
  const std::string s = side;
  const bool left = sign > 0;
  // Shoulder: flexion 170 (forward: -X swing), extension 60, abduction 170,
  // adduction 45, internal/external rotation 70/90.
  const JointLimit shoulder =
      Ball(-Vec3::UnitY(), 170, 60, left ? 45 : 170, left ? 170 : 45, left ? -90 : -70,
           left ? 70 : 90);
  // Elbow: a hinge about X, flexion to 150 (forward is -X), 5 hyperextension.
  const JointLimit elbow = JointLimit::Hinge(Vec3::UnitX(), -150 * kDeg, 5 * kDeg);
  // Wrist, with the forearm's twist: flexion 80 / extension 70 (palm
  // forward at rest), radial/ulnar deviation 20/30, pronation/supination 80/85.
  const JointLimit wrist =
      Ball(-Vec3::UnitY(), 80, 70, left ? 30 : 20, left ? 20 : 30, left ? -80 : -85,
           left ? 85 : 80);
  return Limited(J(s + "_shoulder", sign * 0.19, 0.19, 0.0,
                   {Limited(J(s + "_elbow", 0.0, -0.30, 0.0,
                              {Limited(J(s + "_wrist", 0.0, -0.26, 0.0), wrist)}),
                            elbow)}),
                 shoulder);
}

RawJoint Leg(const char* side, double sign) {
  const std::string s = side;
  const bool left = sign > 0;
  // Hip: flexion 120 (forward), extension 30, abduction 45, adduction 30,
  // internal/external rotation 40/45.
  const JointLimit hip = Ball(-Vec3::UnitY(), 120, 30, left ? 30 : 45, left ? 45 : 30,
                              left ? -45 : -40, left ? 40 : 45);
  // Knee: a hinge about X, flexion to 135 (the shank swings back: +X).
  const JointLimit knee = JointLimit::Hinge(Vec3::UnitX(), -5 * kDeg, 135 * kDeg);
  // Ankle: plantar/dorsiflexion 50/20, inversion/eversion 35/15, no twist.
  const JointLimit ankle =
      Ball(-Vec3::UnitY(), 20, 50, left ? 35 : 15, left ? 15 : 35, 0, 0);
  return Limited(J(s + "_hip", sign * 0.09, -0.05, 0.0,
                   {Limited(J(s + "_knee", 0.0, -0.43, 0.0,
                              {Limited(J(s + "_ankle", 0.0, -0.40, 0.0), ankle)}),
                            knee)}),
                 hip);
}

}  // namespace

RawSkeleton DefaultHumanoidRaw() {
  RawSkeleton raw;
  // Spine (twist +Y, so b = +Y x X = -Z: a positive b swing bends to -X,
  // the figure's right; the ranges are symmetric). Flexion (forward) is a
  // +X swing. Lumbar and thoracic share the trunk's flexion 80, extension
  // 25, lateral bend 35 and rotation 45; the cervical spine's 50/60/45/80
  // is split between neck and head.
  const JointLimit waist = Ball(Vec3::UnitY(), 15, 50, 20, 20, -15, 15);
  const JointLimit chest = Ball(Vec3::UnitY(), 10, 30, 15, 15, -30, 30);
  const JointLimit neck = Ball(Vec3::UnitY(), 35, 30, 30, 30, -50, 50);
  const JointLimit head = Ball(Vec3::UnitY(), 25, 20, 15, 15, -30, 30);
  raw.roots.push_back(J(
      "pelvis_root", 0.0, 0.98, 0.0,
      {Limited(J("waist", 0.0, 0.10, 0.0,
                 {Limited(J("chest", 0.0, 0.20, 0.0,
                            {Limited(J("neck", 0.0, 0.20, 0.0,
                                       {Limited(J("head", 0.0, 0.10, 0.0), head)}),
                                     neck),
                             Arm("l", 1.0), Arm("r", -1.0)}),
                          chest)}),
               waist),
       Leg("l", 1.0), Leg("r", -1.0)}));
  // The arms' end effector is the middle of the hand, 8 cm past the wrist.
  raw.chains.push_back({"l_arm", "l_shoulder", "l_wrist", Vec3(0.0, -0.08, 0.0)});
  raw.chains.push_back({"r_arm", "r_shoulder", "r_wrist", Vec3(0.0, -0.08, 0.0)});
  raw.chains.push_back({"l_leg", "l_hip", "l_ankle", Vec3::Zero()});
  raw.chains.push_back({"r_leg", "r_hip", "r_ankle", Vec3::Zero()});
  return raw;
}

Skeleton DefaultHumanoid() {
  Result<Skeleton> built = BuildSkeleton(DefaultHumanoidRaw());
  assert(built.has_value());
  return std::move(built).value();
}

}  // namespace pb
