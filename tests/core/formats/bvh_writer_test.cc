// Tests for core/formats/bvh_writer.h. A small BVH reader written here (not
// the writer's code) parses the file back and runs BVH forward kinematics
// with the channel order the file declares; every joint at every frame must
// land where posebridge FK of KeyPoseTrack::Sample puts it, within 1e-6 m.
//
// Built twice (tests/core/CMakeLists.txt): bvh_writer_test runs the unit
// tests; bvh_blender_test (PB_BVH_BLENDER_TEST, label "blender") imports the
// file into Blender with its stock BVH importer and compares the pose-bone
// heads at every frame within 0.1 mm. It skips with a message when `blender`
// is not on PATH.
#include "core/formats/bvh_writer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/file.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

#ifdef PB_BVH_BLENDER_TEST
#include <nlohmann/json.hpp>
#endif

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------
// A minimal BVH reader, independent of the writer.

struct BvhJoint {
  std::string name;
  int parent = -1;
  Vec3 offset = Vec3::Zero();
  std::vector<std::string> channels;
  std::optional<Vec3> end_site;
};

struct Bvh {
  std::vector<BvhJoint> joints;  // in file order
  size_t frames = 0;
  double frame_time = 0.0;
  std::vector<std::vector<double>> motion;  // one row per frame
  size_t channel_count = 0;
};

// Parses `text`; reports problems as gtest failures and returns what it got.
Bvh ParseBvh(const std::string& text) {
  Bvh bvh;
  std::istringstream lines(text);
  std::string line;
  std::vector<std::string> tokens;
  std::vector<size_t> line_of_token;
  size_t line_no = 0;
  size_t motion_line = 0;
  while (std::getline(lines, line)) {
    ++line_no;
    std::istringstream words(line);
    std::string w;
    while (words >> w) {
      if (w == "MOTION") motion_line = line_no;
      tokens.push_back(w);
      line_of_token.push_back(line_no);
    }
  }
  size_t i = 0;
  auto next = [&]() -> std::string {
    if (i >= tokens.size()) {
      ADD_FAILURE() << "BVH ends early";
      return "";
    }
    return tokens[i++];
  };
  auto number = [&]() { return std::stod(next()); };
  EXPECT_EQ(next(), "HIERARCHY");
  std::vector<int> stack;  // open joints; -2 marks an End Site
  while (i < tokens.size() && tokens[i] != "MOTION") {
    const std::string t = next();
    if (t == "ROOT" || t == "JOINT") {
      BvhJoint j;
      j.name = next();
      j.parent = stack.empty() ? -1 : stack.back();
      EXPECT_EQ(t == "ROOT", stack.empty()) << j.name;
      EXPECT_EQ(next(), "{");
      EXPECT_EQ(next(), "OFFSET");
      j.offset.x() = number();
      j.offset.y() = number();
      j.offset.z() = number();
      EXPECT_EQ(next(), "CHANNELS");
      const int n = std::stoi(next());
      for (int c = 0; c < n; ++c) j.channels.push_back(next());
      bvh.channel_count += static_cast<size_t>(n);
      stack.push_back(static_cast<int>(bvh.joints.size()));
      bvh.joints.push_back(std::move(j));
    } else if (t == "End") {
      EXPECT_EQ(next(), "Site");
      EXPECT_EQ(next(), "{");
      EXPECT_EQ(next(), "OFFSET");
      Vec3 o;
      o.x() = number();
      o.y() = number();
      o.z() = number();
      EXPECT_EQ(next(), "}");
      EXPECT_FALSE(stack.empty());
      if (!stack.empty()) {
        bvh.joints[static_cast<size_t>(stack.back())].end_site = o;
      }
    } else if (t == "}") {
      EXPECT_FALSE(stack.empty());
      if (!stack.empty()) stack.pop_back();
    } else {
      ADD_FAILURE() << "unexpected token '" << t << "' at line "
                    << line_of_token[i - 1];
      return bvh;
    }
  }
  EXPECT_TRUE(stack.empty()) << "unclosed braces";
  EXPECT_EQ(next(), "MOTION");
  EXPECT_EQ(next(), "Frames:");
  bvh.frames = std::stoul(next());
  EXPECT_EQ(next(), "Frame");
  EXPECT_EQ(next(), "Time:");
  bvh.frame_time = number();
  // Frame lines: exactly one per frame, each with every channel (Blender's
  // importer reads them line by line).
  const size_t first_frame_line = motion_line + 3;
  for (size_t f = 0; f < bvh.frames; ++f) {
    std::vector<double> row;
    while (i < tokens.size() && line_of_token[i] == first_frame_line + f) {
      row.push_back(number());
    }
    EXPECT_EQ(row.size(), bvh.channel_count) << "frame " << f;
    bvh.motion.push_back(std::move(row));
  }
  EXPECT_EQ(i, tokens.size()) << "values after the last frame";
  return bvh;
}

#ifndef PB_BVH_BLENDER_TEST
Quat AxisRotationDeg(char axis, double deg) {
  const Vec3 a = axis == 'X'   ? Vec3::UnitX()
                 : axis == 'Y' ? Vec3::UnitY()
                               : Vec3::UnitZ();
  return AxisAngle(a, deg * kPi / 180.0);
}

// BVH forward kinematics of one frame: for each joint, translation (its
// position channels, or OFFSET) then its rotation channels multiplied in the
// order listed; returns model-space positions in file order.
std::vector<Vec3> BvhFk(const Bvh& bvh, size_t frame) {
  std::vector<Transform> models(bvh.joints.size());
  size_t c = 0;
  const std::vector<double>& row = bvh.motion[frame];
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    const BvhJoint& joint = bvh.joints[j];
    Transform local;
    local.translation_m = joint.offset;
    bool has_position = false;
    Vec3 position = Vec3::Zero();
    for (const std::string& ch : joint.channels) {
      const double v = c < row.size() ? row[c] : 0.0;
      ++c;
      if (ch.size() == 9 && ch.substr(1) == "position") {
        has_position = true;
        position[ch[0] - 'X'] = v;
      } else if (ch.size() == 9 && ch.substr(1) == "rotation") {
        local.rotation = local.rotation * AxisRotationDeg(ch[0], v);
      } else {
        ADD_FAILURE() << "unknown channel " << ch;
      }
    }
    if (has_position) local.translation_m = position;
    models[j] = joint.parent < 0
                    ? local
                    : models[static_cast<size_t>(joint.parent)] * local;
  }
  std::vector<Vec3> positions;
  for (const Transform& m : models) positions.push_back(m.translation_m);
  return positions;
}
#endif  // !PB_BVH_BLENDER_TEST

// ---------------------------------------------------------------------------
// Test data.

void SetRotation(Pose& pose, const Skeleton& s, const char* joint,
                 const Quat& q) {
  const std::optional<int> j = s.FindJoint(joint);
  ASSERT_TRUE(j.has_value()) << joint;
  pose.local_rotations[static_cast<size_t>(*j)] = q;
}

Quat Aa(const Vec3& axis, double angle_rad) {
  return AxisAngle(axis.normalized(), angle_rad);
}

// Four key poses (0, 0.8, 1.6, 2.2 s): shoulders swing and twist, elbows
// bend, the spine turns, the root moves and dips.
KeyPoseTrack GestureTrack(const Skeleton& s) {
  KeyPoseTrack track;
  const double times[] = {0.0, 0.8, 1.6, 2.2};
  const double amounts[] = {0.0, 1.2, -0.8, 0.4};
  for (int k = 0; k < 4; ++k) {
    const double a = amounts[k];
    KeyPose key;
    key.time_s = times[k];
    key.frame = std::lround(times[k] * 25.0);
    key.pose = Pose::Rest(s);
    SetRotation(key.pose, s, "l_shoulder", Aa(Vec3(0.2, 0.3, 1), 1.1 * a));
    SetRotation(key.pose, s, "r_shoulder", Aa(Vec3(1, 0.4, -0.3), -a));
    SetRotation(key.pose, s, "l_elbow", Aa(Vec3(1, 0, 0.1), -1.3 * std::abs(a)));
    SetRotation(key.pose, s, "r_elbow", Aa(Vec3(1, 0.2, 0), -0.9 * std::abs(a)));
    SetRotation(key.pose, s, "waist", Aa(Vec3(0.3, 1, 0.2), 0.5 * a));
    SetRotation(key.pose, s, "chest", Aa(Vec3(1, 0, 0), 0.2 * a));
    SetRotation(key.pose, s, "neck", Aa(Vec3(0, 1, 0), -0.3 * a));
    SetRotation(key.pose, s, "l_wrist", Aa(Vec3(0, 1, 0.5), 0.7 * a));
    SetRotation(key.pose, s, "r_hip", Aa(Vec3(1, 0, 0), -0.6 * a));
    key.pose.root_translation_m +=
        Vec3(0.15 * a, -0.05 * std::abs(a), 0.3 * a);
    EXPECT_TRUE(track.Insert(s, key).has_value());
  }
  return track;
}

#ifndef PB_BVH_BLENDER_TEST

struct Comparison {
  double max_error_m = 0.0;
  size_t frames = 0;
};

// Parses `text` and compares BVH FK with posebridge FK at every frame.
// Joints are matched by file order against `skeleton` order through names
// (`names`: the BVH name of each skeleton joint).
Comparison CompareWithFk(const std::string& text, const Skeleton& s,
                         const KeyPoseTrack& track, double fps,
                         int64_t first_frame, double units_per_m,
                         const std::vector<std::string>& names) {
  const Bvh bvh = ParseBvh(text);
  Comparison c;
  c.frames = bvh.frames;
  std::map<std::string, size_t> file_index;
  for (size_t j = 0; j < bvh.joints.size(); ++j) file_index[bvh.joints[j].name] = j;
  std::vector<Transform> fk(static_cast<size_t>(s.num_joints()));
  for (size_t f = 0; f < bvh.frames; ++f) {
    const double t = static_cast<double>(first_frame + static_cast<int64_t>(f)) / fps;
    Result<Pose> pose = track.Sample(s, t);
    EXPECT_TRUE(pose);
    if (!pose || !LocalToModel(s, *pose, fk)) return c;
    const std::vector<Vec3> positions = BvhFk(bvh, f);
    for (int j = 0; j < s.num_joints(); ++j) {
      const auto it = file_index.find(names[static_cast<size_t>(j)]);
      if (it == file_index.end()) {
        ADD_FAILURE() << "no BVH joint " << names[static_cast<size_t>(j)];
        continue;
      }
      const Vec3 got_m = positions[it->second] / units_per_m;
      const Vec3& want_m = fk[static_cast<size_t>(j)].translation_m;
      c.max_error_m = std::max(c.max_error_m, (got_m - want_m).norm());
      EXPECT_VEC3_NEAR(want_m, got_m, 1e-6)
          << s.name(j) << " at frame " << f << " (t=" << t << " s)";
    }
  }
  return c;
}

std::vector<std::string> SkeletonNames(const Skeleton& s) {
  return {s.names().begin(), s.names().end()};
}

TEST(BvhWriter, EveryJointAtEveryFrameMatchesFk) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  BvhExportOptions options;
  options.fps = 25.0;
  Result<std::string> text = WriteBvhAnimation(s, track, options);
  ASSERT_TRUE(text) << text.error().ToString();
  const Comparison c = CompareWithFk(*text, s, track, 25.0, 0, 1.0, SkeletonNames(s));
  EXPECT_EQ(c.frames, 56u);  // frames 0 .. 55 (2.2 s at 25 fps)
  std::cout << "max joint error vs FK: " << c.max_error_m << " m over " << c.frames
            << " frames\n";
  // Not vacuous: the wrist moves by decimetres.
  std::vector<Transform> rest(static_cast<size_t>(s.num_joints()));
  std::vector<Transform> key(static_cast<size_t>(s.num_joints()));
  ASSERT_TRUE(LocalToModel(s, Pose::Rest(s), rest));
  ASSERT_TRUE(LocalToModel(s, *track.Sample(s, 0.8), key));
  const auto wrist = static_cast<size_t>(*s.FindJoint("l_wrist"));
  EXPECT_GT((key[wrist].translation_m - rest[wrist].translation_m).norm(), 0.3);
}

TEST(BvhWriter, OtherRateAndRangeHoldThePosesOutsideTheKeys) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  BvhExportOptions options;
  options.fps = 30.0;
  options.start_s = -0.2;
  options.end_s = 2.5;
  Result<std::string> text = WriteBvhAnimation(s, track, options);
  ASSERT_TRUE(text) << text.error().ToString();
  const Comparison c = CompareWithFk(*text, s, track, 30.0, -6, 1.0, SkeletonNames(s));
  EXPECT_EQ(c.frames, 82u);  // frames -6 .. 75
  const Bvh bvh = ParseBvh(*text);
  EXPECT_DOUBLE_EQ(bvh.frame_time, 1.0 / 30.0);
  const Result<BvhFrameRange> range = BvhFrames(track, options);
  ASSERT_TRUE(range);
  EXPECT_EQ(range->first_frame, -6);
  EXPECT_EQ(range->num_frames, bvh.frames);
}

TEST(BvhWriter, FrameRangeToleratesRoundingAtWholeFrames) {
  const Skeleton s = DefaultHumanoid();
  KeyPoseTrack track;
  for (const double t : {0.28, 0.44}) {  // 0.28 * 25 = 7.000000000000001
    KeyPose key;
    key.time_s = t;
    key.pose = Pose::Rest(s);
    ASSERT_TRUE(track.Insert(s, key));
  }
  const Result<BvhFrameRange> range = BvhFrames(track, {});
  ASSERT_TRUE(range);
  EXPECT_EQ(range->first_frame, 7);
  EXPECT_EQ(range->num_frames, 5u);  // frames 7 .. 11
  EXPECT_EQ(ParseBvh(*WriteBvhAnimation(s, track, {})).frames, 5u);
  EXPECT_FALSE(BvhFrames(KeyPoseTrack{}, {}));
}

TEST(BvhWriter, HierarchyFollowsTheSkeletonWithDocumentedChannels) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  Result<std::string> text = WriteBvhAnimation(s, track, {});
  ASSERT_TRUE(text) << text.error().ToString();
  EXPECT_EQ(text->rfind("HIERARCHY\nROOT pelvis_root\n", 0), 0u);
  const Bvh bvh = ParseBvh(*text);
  ASSERT_EQ(bvh.joints.size(), static_cast<size_t>(s.num_joints()));
  EXPECT_DOUBLE_EQ(bvh.frame_time, 0.04);
  const std::vector<std::string> root_channels{"Xposition", "Yposition", "Zposition",
                                               "Zrotation", "Xrotation", "Yrotation"};
  const std::vector<std::string> joint_channels{"Zrotation", "Xrotation", "Yrotation"};
  for (const BvhJoint& j : bvh.joints) {
    const std::optional<int> sj = s.FindJoint(j.name);
    ASSERT_TRUE(sj.has_value()) << j.name;
    const int parent = s.parent(*sj);
    if (parent == Skeleton::kNoParent) {
      EXPECT_EQ(j.parent, -1);
      EXPECT_EQ(j.channels, root_channels);
      EXPECT_EQ(j.offset, Vec3::Zero());  // the root moves by its channels
    } else {
      ASSERT_GE(j.parent, 0) << j.name;
      EXPECT_EQ(bvh.joints[static_cast<size_t>(j.parent)].name, s.name(parent));
      EXPECT_EQ(j.channels, joint_channels);
      // Offsets read back bit for bit.
      EXPECT_EQ(j.offset, s.rest_locals()[static_cast<size_t>(*sj)].translation_m)
          << j.name;
    }
    bool leaf = true;
    for (int k = 0; k < s.num_joints(); ++k) leaf = leaf && s.parent(k) != *sj;
    EXPECT_EQ(j.end_site.has_value(), leaf) << j.name;
  }
  // The wrist's End Site is the arm chain's effector.
  const Chain* arm = s.FindChain("l_arm");
  ASSERT_NE(arm, nullptr);
  for (const BvhJoint& j : bvh.joints) {
    if (j.name == "l_wrist") {
      ASSERT_TRUE(j.end_site.has_value());
      EXPECT_EQ(*j.end_site, arm->effector_offset_m);
    }
  }
  // Root position channels of frame 0 are the first key's root translation.
  EXPECT_EQ(Vec3(bvh.motion[0][0], bvh.motion[0][1], bvh.motion[0][2]),
            track.keys()[0].pose.root_translation_m);
}

TEST(BvhWriter, CentimetresScaleOffsetsAndPositionsOnly) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  BvhExportOptions options;
  options.length_unit = BvhLengthUnit::kCentimetre;
  Result<std::string> cm = WriteBvhAnimation(s, track, options);
  ASSERT_TRUE(cm) << cm.error().ToString();
  CompareWithFk(*cm, s, track, 25.0, 0, 100.0, SkeletonNames(s));
  const Bvh bvh_cm = ParseBvh(*cm);
  const Bvh bvh_m = ParseBvh(*WriteBvhAnimation(s, track, {}));
  ASSERT_EQ(bvh_cm.joints.size(), bvh_m.joints.size());
  for (size_t j = 0; j < bvh_m.joints.size(); ++j) {
    EXPECT_VEC3_NEAR(100.0 * bvh_m.joints[j].offset, bvh_cm.joints[j].offset, 1e-12);
  }
  // Rotations are the same numbers.
  EXPECT_DOUBLE_EQ(bvh_cm.motion[20][3], bvh_m.motion[20][3]);
  EXPECT_NEAR(bvh_cm.motion[20][0], 100.0 * bvh_m.motion[20][0], 1e-12);
}

// Rotations at the ZXY gimbal lock (x = +-90 degrees), half turns, and a
// joint that keeps turning: FK still matches, and channels never jump.
TEST(BvhWriter, GimbalLockHalfTurnsAndContinuousChannels) {
  const Skeleton s = DefaultHumanoid();
  KeyPoseTrack track;
  const Quat lock_up = AxisAngle(Vec3::UnitZ(), 0.4) * AxisAngle(Vec3::UnitX(), kPi / 2) *
                       AxisAngle(Vec3::UnitY(), -0.7);
  const Quat lock_down = AxisAngle(Vec3::UnitZ(), -1.1) *
                         AxisAngle(Vec3::UnitX(), -kPi / 2) *
                         AxisAngle(Vec3::UnitY(), 0.3);
  const double turns_deg[] = {0.0, 120.0, 240.0, 350.0, 100.0};
  for (int k = 0; k < 5; ++k) {
    KeyPose key;
    key.time_s = 0.4 * k;
    key.pose = Pose::Rest(s);
    SetRotation(key.pose, s, "l_shoulder", k % 2 == 0 ? lock_up : lock_down);
    SetRotation(key.pose, s, "r_shoulder", AxisAngle(Vec3(0, 0.6, 0.8), kPi));
    SetRotation(key.pose, s, "neck", AxisAngle(Vec3::UnitY(), turns_deg[k] * kPi / 180));
    SetRotation(key.pose, s, "l_elbow", AxisAngle(Vec3::UnitX(), k % 2 ? 1e-9 : -kPi / 2));
    ASSERT_TRUE(track.Insert(s, key));
  }
  Result<std::string> text = WriteBvhAnimation(s, track, {});
  ASSERT_TRUE(text) << text.error().ToString();
  const Comparison c = CompareWithFk(*text, s, track, 25.0, 0, 1.0, SkeletonNames(s));
  std::cout << "max joint error vs FK near gimbal lock: " << c.max_error_m << " m\n";
  // The neck turns by at most 120 degrees over 10 frames: no channel of any
  // joint jumps by 90 degrees or more between frames.
  const Bvh bvh = ParseBvh(*text);
  for (size_t f = 1; f < bvh.frames; ++f) {
    for (size_t v = 3; v < bvh.channel_count; ++v) {
      EXPECT_LT(std::abs(bvh.motion[f][v] - bvh.motion[f - 1][v]), 90.0)
          << "channel " << v << " between frames " << f - 1 << " and " << f;
    }
  }
}

// A skeleton with rest rotations, two roots and names that are not BVH
// tokens.
Skeleton OddSkeleton() {
  RawSkeleton raw;
  RawJoint hips{"hips", Transform{Vec3(0.1, 0.9, -0.2), AxisAngle(Vec3::UnitY(), 0.5)}, {}, {}};
  RawJoint arm{"left arm", Transform{Vec3(0.2, 0.3, 0.0), AxisAngle(Vec3(1, 1, 0).normalized(), 0.8)},
               {}, {}};
  RawJoint arm2{"left_arm", Transform{Vec3(0.0, -0.25, 0.05), AxisAngle(Vec3::UnitZ(), -0.3)},
                {}, {}};
  arm2.children.push_back(
      RawJoint{"hand{1}", Transform{Vec3(0.0, -0.2, 0.0), Quat::Identity()}, {}, {}});
  arm.children.push_back(std::move(arm2));
  hips.children.push_back(std::move(arm));
  hips.children.push_back(
      RawJoint{"spine", Transform{Vec3(0.0, 0.2, 0.0), AxisAngle(Vec3::UnitX(), 0.2)}, {}, {}});
  raw.roots.push_back(std::move(hips));
  raw.roots.push_back(
      RawJoint{"prop", Transform{Vec3(1.0, 0.0, 0.5), AxisAngle(Vec3::UnitZ(), 1.0)}, {}, {}});
  Result<Skeleton> s = BuildSkeleton(raw);
  EXPECT_TRUE(s) << s.error().ToString();
  return std::move(*s);
}

TEST(BvhWriter, RestRotationsSecondRootsAndUntokenizableNames) {
  const Skeleton s = OddSkeleton();
  KeyPoseTrack track;
  for (int k = 0; k < 3; ++k) {
    KeyPose key;
    key.time_s = 0.5 * k;
    key.pose = Pose::Rest(s);
    for (int j = 0; j < s.num_joints(); ++j) {
      key.pose.local_rotations[static_cast<size_t>(j)] =
          AxisAngle(Vec3(1.0 + j, 2.0 - k, 0.5 * k).normalized(), 0.3 * (k + 1) + 0.1 * j);
    }
    key.pose.root_translation_m = Vec3(0.1 * k, 0.9, -0.2 + 0.05 * k);
    ASSERT_TRUE(track.Insert(s, key));
  }
  Result<std::string> text = WriteBvhAnimation(s, track, {});
  ASSERT_TRUE(text) << text.error().ToString();
  const Bvh bvh = ParseBvh(*text);
  std::vector<std::string> names;
  for (const BvhJoint& j : bvh.joints) names.push_back(j.name);
  // Names in skeleton order, made unique single tokens.
  std::vector<std::string> by_skeleton(static_cast<size_t>(s.num_joints()));
  const std::map<std::string, std::string> expected{{"hips", "hips"},
                                                    {"left arm", "left_arm"},
                                                    {"left_arm", "left_arm_2"},
                                                    {"hand{1}", "hand_1_"},
                                                    {"spine", "spine"},
                                                    {"prop", "prop"}};
  for (int j = 0; j < s.num_joints(); ++j) {
    by_skeleton[static_cast<size_t>(j)] = expected.at(s.name(j));
    EXPECT_NE(std::find(names.begin(), names.end(), by_skeleton[static_cast<size_t>(j)]),
              names.end())
        << s.name(j);
  }
  CompareWithFk(*text, s, track, 25.0, 0, 1.0, by_skeleton);
  // The second root holds its rest translation in its position channels.
  size_t c = 0;
  for (const BvhJoint& j : bvh.joints) {
    if (j.name == "prop") {
      EXPECT_EQ(Vec3(bvh.motion[3][c], bvh.motion[3][c + 1], bvh.motion[3][c + 2]),
                Vec3(1.0, 0.0, 0.5));
    }
    c += j.channels.size();
  }
}

TEST(BvhWriter, RejectsWhatItCannotWrite) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  EXPECT_EQ(WriteBvhAnimation(s, KeyPoseTrack{}, {}).error().code,
            ErrorCode::kInvalidArgument);
  for (double fps : {0.0, -25.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    BvhExportOptions o;
    o.fps = fps;
    EXPECT_EQ(WriteBvhAnimation(s, track, o).error().code, ErrorCode::kInvalidArgument) << fps;
  }
  BvhExportOptions backwards;
  backwards.start_s = 2.0;
  backwards.end_s = 1.0;
  EXPECT_EQ(WriteBvhAnimation(s, track, backwards).error().code, ErrorCode::kInvalidArgument);
  BvhExportOptions huge;
  huge.fps = 1e9;
  const Result<std::string> too_big = WriteBvhAnimation(s, track, huge);
  ASSERT_FALSE(too_big);
  EXPECT_NE(too_big.error().message.find("limit"), std::string::npos);
  // Keys of the humanoid do not fit another skeleton.
  const Skeleton other = OddSkeleton();
  const Result<std::string> misfit = WriteBvhAnimation(other, track, {});
  ASSERT_FALSE(misfit);
  EXPECT_EQ(misfit.error().code, ErrorCode::kInvalidArgument);
}

TEST(BvhWriter, SaveWritesTheTextAndKeepsAnOldFileOnFailure) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  const std::string dir = testing::TempDir("bvh-save");
  const std::string path = dir + "/g.bvh";
  ASSERT_TRUE(SaveBvhAnimation(path, s, track, {}));
  EXPECT_EQ(*ReadFile(path), *WriteBvhAnimation(s, track, {}));
  BvhExportOptions bad;
  bad.fps = 0.0;
  const Result<void> failed = SaveBvhAnimation(path, s, track, bad);
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().file, path);
  EXPECT_EQ(*ReadFile(path), *WriteBvhAnimation(s, track, {}));
  EXPECT_FALSE(SaveBvhAnimation(dir + "/missing/dir/g.bvh", s, track, {}));
}

#else  // PB_BVH_BLENDER_TEST

// Imports a BVH file with Blender's stock importer (io_anim_bvh) and reports
// each pose bone's head in world space at every file frame.
constexpr const char* kBlenderScript = R"PY(
import json, os, sys, traceback

def main():
    import bpy
    args = sys.argv[sys.argv.index("--") + 1:]
    with open(args[0], encoding="utf-8") as f:
        request = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    # Blender 3.4's importer opens the file with mode "rU", which Python 3.11
    # (Debian's Blender build) rejects; give its module an open() that drops
    # the "U". Nothing else of the importer is touched.
    import builtins
    import io_anim_bvh.import_bvh as import_bvh
    def open_without_u(file, mode="r", *args, **kwargs):
        return builtins.open(file, mode.replace("U", ""), *args, **kwargs)
    import_bvh.open = open_without_u
    # BVH is Y up, Blender Z up: the importer's default axis conversion
    # (forward -Z, up Y) maps posebridge (x, y, z) to Blender (x, -z, y).
    # File frame i becomes Blender frame frame_start + i, one to one.
    result = bpy.ops.import_anim.bvh(
        filepath=request["bvh"], global_scale=request["global_scale"],
        frame_start=1, use_fps_scale=False, update_scene_fps=False,
        update_scene_duration=True, rotate_mode="NATIVE",
        axis_forward="-Z", axis_up="Y")
    if "FINISHED" not in result:
        raise RuntimeError("import_anim.bvh returned %r" % (result,))
    arms = [o for o in scene.objects if o.type == "ARMATURE"]
    if len(arms) != 1:
        raise RuntimeError("expected one armature, got %r" % [o.name for o in arms])
    arm = arms[0]
    frames = []
    for i in range(request["frames"]):
        scene.frame_set(1 + i)
        bpy.context.view_layer.update()
        frames.append({b.name: list(arm.matrix_world @ b.head) for b in arm.pose.bones})
    with open(args[1], "w", encoding="utf-8") as f:
        json.dump({"blender_version": bpy.app.version_string,
                   "bones": [b.name for b in arm.data.bones],
                   "frames": frames}, f)

try:
    main()
except BaseException:
    traceback.print_exc()
    sys.stderr.flush()
    os._exit(1)
sys.stdout.flush()
os._exit(0)
)PY";

using testing::FindOnPath;

class BvhBlenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    blender_ = FindOnPath("blender");
    if (blender_.empty()) GTEST_SKIP() << "blender not on PATH: BVH import test skipped";
  }

  // Exports, imports into Blender, and compares every bone head at every
  // frame with FK. Returns the largest error in metres.
  double RoundTrip(const std::string& name, const Skeleton& s, const KeyPoseTrack& track,
                   const BvhExportOptions& options, double global_scale) {
    const std::string dir = testing::TempDir("bvh-blender-" + name);
    const std::string bvh_path = dir + "/" + name + ".bvh";
    Result<void> saved = SaveBvhAnimation(bvh_path, s, track, options);
    EXPECT_TRUE(saved) << saved.error().ToString();
    const Bvh bvh = ParseBvh(*ReadFile(bvh_path));
    nlohmann::json request;
    request["bvh"] = bvh_path;
    request["frames"] = bvh.frames;
    request["global_scale"] = global_scale;
    const std::string request_path = dir + "/request.json";
    const std::string result_path = dir + "/result.json";
    const std::string script_path = dir + "/import_bvh.py";
    const std::string log_path = dir + "/blender.log";
    EXPECT_TRUE(WriteFileAtomic(request_path, request.dump()));
    EXPECT_TRUE(WriteFileAtomic(script_path, kBlenderScript));
    const std::string command = "'" + blender_ +
                                "' -b --factory-startup --python-exit-code 3 --python '" +
                                script_path + "' -- '" + request_path + "' '" + result_path +
                                "' > '" + log_path + "' 2>&1";
    const int rc = std::system(command.c_str());
    EXPECT_EQ(rc, 0) << command << "\n" << ReadFile(log_path).value_or("(no log)");
    Result<std::string> text = ReadFile(result_path);
    if (!text) {
      ADD_FAILURE() << text.error().ToString();
      return std::numeric_limits<double>::infinity();
    }
    const nlohmann::json result = nlohmann::json::parse(*text);
    const nlohmann::json& frames = result.at("frames");
    EXPECT_EQ(frames.size(), bvh.frames);
    EXPECT_EQ(result.at("bones").size(), static_cast<size_t>(s.num_joints()));
    const int64_t first = static_cast<int64_t>(
        std::floor(options.start_s.value_or(track.keys().front().time_s) * options.fps + 1e-9));
    std::vector<Transform> fk(static_cast<size_t>(s.num_joints()));
    double max_error_m = 0.0;
    for (size_t f = 0; f < frames.size(); ++f) {
      const double t = static_cast<double>(first + static_cast<int64_t>(f)) / options.fps;
      Result<Pose> pose = track.Sample(s, t);
      EXPECT_TRUE(pose && LocalToModel(s, *pose, fk));
      for (int j = 0; j < s.num_joints(); ++j) {
        const nlohmann::json& heads = frames[f];
        if (!heads.contains(s.name(j))) {
          ADD_FAILURE() << "Blender has no bone " << s.name(j);
          continue;
        }
        const nlohmann::json& h = heads.at(s.name(j));
        // Blender (x, y, z) is posebridge (x, z, -y); the import scale
        // makes Blender units metres.
        const Vec3 blender_m = Vec3(h.at(0).get<double>(), h.at(2).get<double>(),
                                    -h.at(1).get<double>());
        const Vec3& want_m = fk[static_cast<size_t>(j)].translation_m;
        max_error_m = std::max(max_error_m, (blender_m - want_m).norm());
        EXPECT_VEC3_NEAR(want_m, blender_m, 1e-4)
            << s.name(j) << " at file frame " << f << " (t=" << t << " s)";
      }
    }
    std::cout << name << ": Blender " << result.at("blender_version").get<std::string>()
              << ", max bone-head error vs FK " << max_error_m << " m over " << frames.size()
              << " frames\n";
    return max_error_m;
  }

  std::string blender_;
};

TEST_F(BvhBlenderTest, BoneHeadsFollowFkAtEveryFrame) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  BvhExportOptions options;
  options.fps = 25.0;
  RoundTrip("humanoid25", s, track, options, 1.0);
}

TEST_F(BvhBlenderTest, CentimetreFileScaledOnImport) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  BvhExportOptions options;
  options.fps = 30.0;
  options.start_s = -0.1;
  options.length_unit = BvhLengthUnit::kCentimetre;
  // Imported at 1/100 the file's numbers are metres again.
  RoundTrip("humanoid30cm", s, track, options, 0.01);
}

#endif  // PB_BVH_BLENDER_TEST

}  // namespace
}  // namespace pb
