// Blender 3.4 reads posebridge's COLLADA export back exactly: an animation of
// the default humanoid goes out through SaveColladaAnimation, Blender imports
// it (tests/scripts/blender_joint_positions.py) and reports every bone head
// in world space at each sampled frame and at times between frames; those
// must match posebridge FK of KeyPoseTrack::Sample within 0.1 mm. The
// decomposed (Maya) form, translate / jointOrientZ/Y/X / rotateZ/Y/X with
// angle channels, is checked the same way at every sampled frame (between
// frames Blender interpolates the angles, not the rotations: not SLERP).
//
// Label "blender"; skipped with a message when `blender` is not on PATH.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/formats/collada_writer.h"
#include "core/io/file.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/collada_tracks.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr double kToleranceM = 1e-4;

using testing::FindOnPath;

void SetRotation(Pose& pose, const Skeleton& s, const char* joint,
                 const Vec3& axis, double angle_rad) {
  const std::optional<int> j = s.FindJoint(joint);
  ASSERT_TRUE(j.has_value()) << joint;
  pose.local_rotations[static_cast<size_t>(*j)] =
      AxisAngle(axis.normalized(), angle_rad);
}

// Four key poses on whole frames at 25 and 30 fps (0, 0.8, 1.6, 2.2 s):
// shoulders swing and twist, elbows bend, the waist turns and leans, the root
// moves and dips.
KeyPoseTrack GestureTrack(const Skeleton& s) {
  KeyPoseTrack track;
  const double times[] = {0.0, 0.8, 1.6, 2.2};
  const double amounts[] = {0.0, 1.2, -0.8, 0.4};
  for (int k = 0; k < 4; ++k) {
    const double a = amounts[k];
    KeyPose key;
    key.time_s = times[k];
    key.pose = Pose::Rest(s);
    SetRotation(key.pose, s, "l_shoulder", Vec3(0.2, 0.3, 1), 1.1 * a);
    SetRotation(key.pose, s, "r_shoulder", Vec3(1, 0.4, -0.3), -a);
    SetRotation(key.pose, s, "l_elbow", Vec3(1, 0, 0.1), -1.3 * std::abs(a));
    SetRotation(key.pose, s, "r_elbow", Vec3(1, 0.2, 0), -0.9 * std::abs(a));
    SetRotation(key.pose, s, "waist", Vec3(0.3, 1, 0.2), 0.5 * a);
    SetRotation(key.pose, s, "chest", Vec3(1, 0, 0), 0.2 * a);
    SetRotation(key.pose, s, "neck", Vec3(0, 1, 0), -0.3 * a);
    key.pose.root_translation_m += Vec3(0.15 * a, -0.05 * std::abs(a), 0.3 * a);
    EXPECT_TRUE(track.Insert(s, key).has_value());
  }
  return track;
}

// Blender's world is Z up; its importer rotates the Y-up armature into it
// through the armature object's matrix: posebridge (x, y, z) is Blender's
// (x, -z, y).
Vec3 FromBlenderWorld(const nlohmann::json& v) {
  return Vec3(v.at(0).get<double>(), v.at(2).get<double>(),
              -v.at(1).get<double>());
}

struct RoundTrip {
  std::vector<double> times_s;
  nlohmann::json result;
};

// Exports `track`, runs Blender on it, returns what Blender reported.
void RunBlender(const std::string& blender, const std::string& name,
                const Skeleton& s, const KeyPoseTrack& track,
                const ColladaExportOptions& options,
                const std::vector<double>& times_s, RoundTrip& out) {
  const std::string dir = testing::TempDir("blender-" + name);
  const std::string dae = dir + "/" + name + ".dae";
  Result<void> saved = SaveColladaAnimation(dae, s, track, options);
  ASSERT_TRUE(saved) << saved.error().ToString();

  nlohmann::json request;
  request["dae"] = dae;
  request["fps"] = options.fps;
  request["times_s"] = times_s;
  const std::string request_path = dir + "/request.json";
  const std::string result_path = dir + "/result.json";
  const std::string log_path = dir + "/blender.log";
  ASSERT_TRUE(WriteFileAtomic(request_path, request.dump()));
  const std::string script =
      testing::SourcePath("tests/scripts/blender_joint_positions.py");
  const std::string command = "'" + blender +
                              "' -b --factory-startup --python-exit-code 3 "
                              "--python '" +
                              script + "' -- '" + request_path + "' '" +
                              result_path + "' > '" + log_path + "' 2>&1";
  const int rc = std::system(command.c_str());
  ASSERT_EQ(rc, 0) << command << "\n"
                   << ReadFile(log_path).value_or("(no log)");
  Result<std::string> text = ReadFile(result_path);
  ASSERT_TRUE(text) << text.error().ToString();
  out.result = nlohmann::json::parse(*text);
  out.times_s = times_s;
}

// Compares every bone head at every requested time with posebridge FK.
// Returns the largest distance found at each requested time.
std::vector<double> ExpectHeadsMatchFk(const Skeleton& s,
                                       const KeyPoseTrack& track,
                                       const RoundTrip& rt) {
  const nlohmann::json& samples = rt.result.at("samples");
  EXPECT_EQ(samples.size(), rt.times_s.size());
  const auto n = static_cast<size_t>(s.num_joints());
  std::vector<Transform> fk(n);
  std::vector<double> max_error_m(rt.times_s.size(), 0.0);
  for (size_t i = 0; i < samples.size() && i < rt.times_s.size(); ++i) {
    const double t = rt.times_s[i];
    Result<Pose> pose = track.Sample(s, t);
    EXPECT_TRUE(pose);
    if (!pose || !LocalToModel(s, *pose, fk)) {
      max_error_m[i] = std::numeric_limits<double>::infinity();
      continue;
    }
    const nlohmann::json& heads = samples[i].at("heads");
    EXPECT_EQ(heads.size(), n) << "bones in Blender at t=" << t;
    for (size_t j = 0; j < n; ++j) {
      const std::string& joint = s.name(static_cast<int>(j));
      if (!heads.contains(joint)) {
        ADD_FAILURE() << "Blender has no bone '" << joint << "'";
        continue;
      }
      const Vec3 blender = FromBlenderWorld(heads.at(joint));
      const double error_m = (blender - fk[j].translation_m).norm();
      max_error_m[i] = std::max(max_error_m[i], error_m);
      EXPECT_VEC3_NEAR(fk[j].translation_m, blender, kToleranceM)
          << joint << " at t=" << t << " s (Blender frame "
          << samples[i].at("frame") << " + " << samples[i].at("subframe")
          << ")";
    }
  }
  return max_error_m;
}

class ColladaBlenderRoundTripTest : public ::testing::Test {
 protected:
  void SetUp() override {
    blender_ = FindOnPath("blender");
    if (blender_.empty()) {
      GTEST_SKIP() << "blender not on PATH: Blender round-trip test skipped";
    }
  }
  std::string blender_;
};

TEST_F(ColladaBlenderRoundTripTest, BoneHeadsFollowFkAtEveryFrameAndBetween) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  ColladaExportOptions options;
  options.fps = 25.0;
  options.source_comment = "blender_roundtrip_test";
  // Every sampled frame (0..55, including the key frames 0, 20, 40, 55),
  // then times between frames inside every key interval.
  std::vector<double> times;
  for (int k = 0; k <= 55; ++k) times.push_back(k / 25.0);
  for (double t : {0.02, 0.33, 0.5, 0.79, 1.01, 1.3, 1.59, 1.7, 2.0, 2.19}) {
    times.push_back(t);
  }
  RoundTrip rt;
  ASSERT_NO_FATAL_FAILURE(
      RunBlender(blender_, "humanoid25", s, track, options, times, rt));
  EXPECT_EQ(rt.result.at("scene_fps").get<int>(), 25);
  EXPECT_EQ(rt.result.at("armatures").size(), 1u);

  // The rest pose (armature space keeps the file's Y up) is the skeleton's.
  std::vector<Transform> rest(static_cast<size_t>(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, Pose::Rest(s), rest));
  for (int j = 0; j < s.num_joints(); ++j) {
    const nlohmann::json& h = rt.result.at("rest_heads").at(s.name(j));
    EXPECT_VEC3_NEAR(rest[static_cast<size_t>(j)].translation_m,
                     Vec3(h.at(0).get<double>(), h.at(1).get<double>(),
                          h.at(2).get<double>()),
                     kToleranceM)
        << s.name(j);
  }

  // Not vacuous: the gesture moves the hands by decimetres.
  std::vector<Transform> at_key(static_cast<size_t>(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, *track.Sample(s, 0.8), at_key));
  const auto l_wrist = static_cast<size_t>(*s.FindJoint("l_wrist"));
  EXPECT_GT(
      (at_key[l_wrist].translation_m - rest[l_wrist].translation_m).norm(),
      0.3);

  const std::vector<double> errors_m = ExpectHeadsMatchFk(s, track, rt);
  const auto on_frames = errors_m.begin() + 56;
  const double frames_max_m = *std::max_element(errors_m.begin(), on_frames);
  const double between_max_m = *std::max_element(on_frames, errors_m.end());
  RecordProperty("max_error_frames_m", std::to_string(frames_max_m));
  RecordProperty("max_error_between_frames_m", std::to_string(between_max_m));
  std::cout << "max bone-head error vs FK: " << frames_max_m
            << " m at the 56 frames, " << between_max_m
            << " m between frames\n";
}

TEST_F(ColladaBlenderRoundTripTest, Collada15ExportWithKinematicsImportsAlike) {
  // The 1.5 document adds a kinematics model; Blender reads its visual
  // scene and animation as it reads 1.4.1.
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  ColladaExportOptions options;
  options.version = ColladaVersion::k150;
  std::vector<double> times;
  for (int k = 0; k <= 55; ++k) times.push_back(k / 25.0);
  RoundTrip rt;
  ASSERT_NO_FATAL_FAILURE(RunBlender(blender_, "humanoid15", s, track, options, times, rt));
  EXPECT_EQ(rt.result.at("armatures").size(), 1u);
  const std::vector<double> errors_m = ExpectHeadsMatchFk(s, track, rt);
  std::cout << "COLLADA 1.5: max bone-head error vs FK: "
            << *std::max_element(errors_m.begin(), errors_m.end()) << " m at the 56 frames\n";
}

TEST_F(ColladaBlenderRoundTripTest, OtherFrameRateAndHeldPosesOutsideTheKeys) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  ColladaExportOptions options;
  options.fps = 30.0;
  options.start_s = -0.2;  // before the first key: the first pose, held
  options.end_s = 2.5;     // after the last key: the last pose, held
  std::vector<double> times;
  for (int k = -6; k <= 75; k += 3) times.push_back(k / 30.0);
  for (double t : {0.41, 1.234, 1.95}) times.push_back(t);
  RoundTrip rt;
  ASSERT_NO_FATAL_FAILURE(
      RunBlender(blender_, "humanoid30", s, track, options, times, rt));
  EXPECT_EQ(rt.result.at("scene_fps").get<int>(), 30);
  const std::vector<double> errors_m = ExpectHeadsMatchFk(s, track, rt);
  std::cout << "max bone-head error vs FK: "
            << *std::max_element(errors_m.begin(), errors_m.end()) << " m over "
            << times.size() << " times\n";
}

// `track` with the root held at its rest translation.
KeyPoseTrack WithStillRoot(const Skeleton& s, const KeyPoseTrack& track) {
  KeyPoseTrack out;
  for (const KeyPose& key : track.keys()) {
    KeyPose still = key;
    still.pose.root_translation_m = s.rest_locals()[0].translation_m;
    EXPECT_TRUE(out.Insert(s, still).has_value());
  }
  return out;
}

std::vector<double> EveryFrame(int last_frame) {
  std::vector<double> times;
  for (int k = 0; k <= last_frame; ++k) times.push_back(k / 25.0);
  return times;
}

ColladaExportOptions MayaOptions() {
  ColladaExportOptions options;
  options.fps = 25.0;
  options.transform_form = ColladaTransformForm::kDecomposedRotations;
  return options;
}

// The decomposed (Maya) form, every joint's rotation as rotateZ/Y/X angles,
// at every sampled frame: the gesture, a joint turning past 180 degrees and
// joints through gimbal lock, on the default humanoid with its root at rest.
// (What Blender 3.4 gets wrong in this form: the next test.)
TEST_F(ColladaBlenderRoundTripTest, MayaFormBoneHeadsFollowFkAtEveryFrame) {
  struct Case {
    const char* name;
    KeyPoseTrack track;
    int last_frame;
  };
  const Skeleton s = DefaultHumanoid();
  const Case cases[] = {
      {"maya-gesture", WithStillRoot(s, GestureTrack(s)), 55},
      {"maya-spin", testing::SpinTrack(s), 100},
      {"maya-gimbal", testing::GimbalTrack(s), 50},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::vector<double> times = EveryFrame(c.last_frame);
    RoundTrip rt;
    ASSERT_NO_FATAL_FAILURE(RunBlender(blender_, c.name, s, c.track, MayaOptions(), times, rt));
    const std::vector<double> errors_m = ExpectHeadsMatchFk(s, c.track, rt);
    const double max_m = *std::max_element(errors_m.begin(), errors_m.end());
    RecordProperty(std::string("max_error_m_") + c.name, std::to_string(max_m));
    std::cout << c.name << ": max bone-head error vs FK " << max_m << " m at "
              << times.size() << " frames\n";
  }
}

// Blender 3.4's COLLADA importer maps animated <translate> and rotateX/Y/Z
// of a JOINT node straight onto the pose bone's location and XYZ Euler
// channels (measured: the action holds pose.bones["waist"].rotation_euler
// curves, the bone is in XYZ mode). Both are relative to the bone's rest in
// Blender, so (1) the root's translate channel, which holds the joint's
// translation as COLLADA and Maya define it, is added to the rest
// translation: every bone head is off by exactly the root's rest
// translation; (2) where a joint's rest rotation (jointOrient) is not the
// identity, Blender's bone frame differs from the joint frame and the angles
// turn about the wrong axes. This test pins both, so that it fails (and the
// docs get updated) when a Blender version reads the form right. Use the
// matrix form for Blender.
TEST_F(ColladaBlenderRoundTripTest, MayaFormWhatBlender34ReadsWrong) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack moving = GestureTrack(s);
  RoundTrip rt;
  ASSERT_NO_FATAL_FAILURE(
      RunBlender(blender_, "maya-moving-root", s, moving, MayaOptions(), EveryFrame(55), rt));
  const Vec3 rest_root = s.rest_locals()[0].translation_m;
  ASSERT_GT(rest_root.norm(), 0.5);
  std::vector<Transform> fk(static_cast<size_t>(s.num_joints()));
  const nlohmann::json& samples = rt.result.at("samples");
  ASSERT_EQ(samples.size(), 56u);
  for (size_t i = 0; i < samples.size(); ++i) {
    const double t = rt.times_s[i];
    ASSERT_TRUE(LocalToModel(s, *moving.Sample(s, t), fk));
    for (int j = 0; j < s.num_joints(); ++j) {
      const Vec3 blender = FromBlenderWorld(samples[i].at("heads").at(s.name(j)));
      EXPECT_VEC3_NEAR(fk[static_cast<size_t>(j)].translation_m + rest_root, blender,
                       kToleranceM)
          << s.name(j) << " at t=" << t << ": Blender no longer adds the translate "
          << "channel to the rest? Update docs/formats/collada-export.md";
    }
  }

  const Skeleton twisted = testing::TwistedHumanoid();
  const KeyPoseTrack spin = testing::SpinTrack(twisted);
  RoundTrip rt2;
  ASSERT_NO_FATAL_FAILURE(
      RunBlender(blender_, "maya-twisted", twisted, spin, MayaOptions(), EveryFrame(100), rt2));
  std::vector<Transform> fk2(static_cast<size_t>(twisted.num_joints()));
  double max_error_m = 0.0;
  const nlohmann::json& samples2 = rt2.result.at("samples");
  for (size_t i = 0; i < samples2.size(); ++i) {
    ASSERT_TRUE(LocalToModel(twisted, *spin.Sample(twisted, rt2.times_s[i]), fk2));
    for (int j = 0; j < twisted.num_joints(); ++j) {
      const Vec3 blender = FromBlenderWorld(samples2[i].at("heads").at(twisted.name(j)));
      max_error_m =
          std::max(max_error_m, (blender - fk2[static_cast<size_t>(j)].translation_m).norm());
    }
  }
  std::cout << "maya form, non-identity rest rotations: Blender is off by up to "
            << max_error_m << " m\n";
  EXPECT_GT(max_error_m, 0.01) << "Blender now reads jointOrient right? Update "
                                  "docs/formats/collada-export.md and test it exactly";
}

}  // namespace
}  // namespace pb
