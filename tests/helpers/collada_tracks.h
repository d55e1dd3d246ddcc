// tests/helpers/collada_tracks.h: skeletons and key-pose tracks that the
// COLLADA export tests share (the writer's own test, assimp and Blender):
// rest rotations that are not identity, a joint that turns past 180
// degrees, joints that go through gimbal lock of the Z·Y·X angles.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <numbers>
#include <optional>
#include <string>

#include "core/animation/key_pose_track.h"
#include "core/math/euler.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"

namespace pb::testing {

inline constexpr double kDeg = std::numbers::pi / 180.0;

inline size_t Joint(const Skeleton& s, const char* name) {
  const std::optional<int> j = s.FindJoint(name);
  EXPECT_TRUE(j.has_value()) << name;
  return static_cast<size_t>(j.value_or(0));
}

// The default humanoid with rest rotations that are not identity, so that
// jointOrient carries something: every joint gets its own, one sits exactly
// at gimbal lock (Y 90 deg) and one beyond 90 deg about Y.
inline Skeleton TwistedHumanoid() {
  RawSkeleton raw = DefaultHumanoid().ToRaw();
  int n = 0;
  std::function<void(RawJoint&)> twist = [&](RawJoint& joint) {
    Quat q;
    if (joint.name == "l_elbow") {
      q = AxisAngle(Vec3::UnitY(), 90.0 * kDeg);
    } else if (joint.name == "r_elbow") {
      q = AxisAngle(Vec3::UnitZ(), 30 * kDeg) * AxisAngle(Vec3::UnitY(), 120 * kDeg);
    } else {
      q = AxisAngle(Vec3(0.3 * n, 1.0, -0.5 + 0.1 * n).normalized(), 0.15 * n - 1.0);
    }
    joint.rest_local.rotation = q;
    ++n;
    for (RawJoint& child : joint.children) twist(child);
  };
  for (RawJoint& root : raw.roots) twist(root);
  Result<Skeleton> s = BuildSkeleton(raw);
  EXPECT_TRUE(s) << s.error().ToString();
  return std::move(s).value();
}

// l_shoulder keeps turning about a tilted axis (100 deg per second, 400 deg
// in all) and the waist about its Y axis (-300 deg): past 180 deg, so
// the exported angles must go past it too, without jumping back by 360.
inline KeyPoseTrack SpinTrack(const Skeleton& s) {
  KeyPoseTrack track;
  for (int k = 0; k <= 4; ++k) {
    KeyPose key;
    key.time_s = k;
    key.pose = Pose::Rest(s);
    const auto rest = s.rest_locals();
    const auto shoulder = Joint(s, "l_shoulder");
    const auto waist = Joint(s, "waist");
    key.pose.local_rotations[shoulder] =
        rest[shoulder].rotation * AxisAngle(Vec3(0.2, 0.1, 1).normalized(), 100 * kDeg * k);
    key.pose.local_rotations[waist] =
        rest[waist].rotation * AxisAngle(Vec3::UnitY(), -75 * kDeg * k);
    EXPECT_TRUE(track.Insert(s, key).has_value());
  }
  return track;
}

// Through gimbal lock: r_shoulder's rotation relative to its rest reaches
// exactly Rz(40) Ry(90) Rx(-30) at the key at 1 s (a sample: 25 fps) and
// goes on to Ry(170) Rx(20); l_hip turns about Y alone, 0 -> 90 -> 180 deg,
// and r_hip about Y to -90 deg and back.
inline KeyPoseTrack GimbalTrack(const Skeleton& s) {
  KeyPoseTrack track;
  const auto rest = s.rest_locals();
  const Quat shoulder[] = {
      Quat::Identity(),
      QuatFromEulerZyx({40 * kDeg, 90 * kDeg, -30 * kDeg}),
      QuatFromEulerZyx({0, 170 * kDeg, 20 * kDeg})};
  for (int k = 0; k < 3; ++k) {
    KeyPose key;
    key.time_s = k;
    key.pose = Pose::Rest(s);
    auto set = [&](const char* name, const Quat& delta) {
      const auto j = Joint(s, name);
      key.pose.local_rotations[j] = rest[j].rotation * delta;
    };
    set("r_shoulder", shoulder[k]);
    set("l_hip", AxisAngle(Vec3::UnitY(), 90 * kDeg * k));
    set("r_hip", AxisAngle(Vec3::UnitY(), k == 1 ? -90 * kDeg : 0.0));
    EXPECT_TRUE(track.Insert(s, key).has_value());
  }
  return track;
}

}  // namespace pb::testing
