// tests/core/formats/collada_export_assimp_test.cc: posebridge's COLLADA
// export read by assimp 5.2.5 (libassimp-dev), label "assimp", built only
// when assimp is found.
//
// The decomposed (Maya) form: assimp evaluates each node's transform stack
// (translate, jointOrientZ/Y/X, rotateZ/Y/X) with the animated angles and
// the root's translate channel at every key time, and stores position /
// rotation / scale keys per node (document units and axes; the file is
// metres and Y up, so assimp's root node needs no conversion). This test
// rebuilds each joint's world position from those keys at every sampled
// frame (un-animated nodes keep mTransformation) and compares it with
// posebridge FK of KeyPoseTrack::Sample: within 0.1 mm (assimp computes in
// float). The matrix form is checked the same way as a reference.
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/formats/collada_writer.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/collada_tracks.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr double kToleranceM = 1e-4;

// `track` with the root moved by a different offset at each key, so that
// the export has a translate channel.
KeyPoseTrack WithMovingRoot(const Skeleton& s, const KeyPoseTrack& track) {
  KeyPoseTrack out;
  int k = 0;
  for (const KeyPose& key : track.keys()) {
    KeyPose moved = key;
    moved.pose.root_translation_m +=
        Vec3(0.1 * std::sin(k), -0.05 * k, 0.2 * std::cos(k) - 0.2);
    EXPECT_TRUE(out.Insert(s, moved).has_value());
    ++k;
  }
  return out;
}

const aiNodeAnim* FindChannel(const aiScene* scene, const std::string& node) {
  const aiNodeAnim* found = nullptr;
  for (unsigned a = 0; a < scene->mNumAnimations; ++a) {
    const aiAnimation* animation = scene->mAnimations[a];
    for (unsigned c = 0; c < animation->mNumChannels; ++c) {
      if (node == animation->mChannels[c]->mNodeName.C_Str()) {
        EXPECT_EQ(found, nullptr) << "two assimp channels for " << node;
        found = animation->mChannels[c];
      }
    }
  }
  return found;
}

struct Walk {
  const aiScene* scene;
  double ticks_per_s;
  double t_s;
  std::map<std::string, Vec3> world_m;  // by node name
};

// The node's local matrix at key `t_s` (a key of every animated node).
aiMatrix4x4 LocalAt(const aiNode* node, const Walk& w) {
  const aiNodeAnim* channel = FindChannel(w.scene, node->mName.C_Str());
  if (channel == nullptr) return node->mTransformation;
  auto key_index = [&](double key_time, unsigned count, auto time_of) {
    for (unsigned k = 0; k < count; ++k) {
      if (std::abs(time_of(k) / w.ticks_per_s - key_time) < 1e-6) return static_cast<int>(k);
    }
    return -1;
  };
  const int r = key_index(w.t_s, channel->mNumRotationKeys,
                          [&](unsigned k) { return channel->mRotationKeys[k].mTime; });
  const int p = key_index(w.t_s, channel->mNumPositionKeys,
                          [&](unsigned k) { return channel->mPositionKeys[k].mTime; });
  const int s = key_index(w.t_s, channel->mNumScalingKeys,
                          [&](unsigned k) { return channel->mScalingKeys[k].mTime; });
  EXPECT_TRUE(r >= 0 && p >= 0 && s >= 0)
      << node->mName.C_Str() << ": no assimp key at t=" << w.t_s;
  if (r < 0 || p < 0 || s < 0) return node->mTransformation;
  return aiMatrix4x4(channel->mScalingKeys[s].mValue, channel->mRotationKeys[r].mValue,
                     channel->mPositionKeys[p].mValue);
}

void Accumulate(const aiNode* node, const aiMatrix4x4& parent, Walk& w) {
  const aiMatrix4x4 world = parent * LocalAt(node, w);
  w.world_m[node->mName.C_Str()] = Vec3(world.a4, world.b4, world.c4);
  for (unsigned i = 0; i < node->mNumChildren; ++i) Accumulate(node->mChildren[i], world, w);
}

// Exports, imports with assimp, compares every joint at every sample;
// returns the largest distance in metres.
double ExpectAssimpMatchesFk(const std::string& name, const Skeleton& s,
                             const KeyPoseTrack& track, ColladaTransformForm form) {
  const std::string dir = testing::TempDir("assimp-export-" + name);
  const std::string path = dir + "/" + name + ".dae";
  ColladaExportOptions options;
  options.transform_form = form;
  Result<void> saved = SaveColladaAnimation(path, s, track, options);
  EXPECT_TRUE(saved) << saved.error().ToString();
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path, 0);
  EXPECT_NE(scene, nullptr) << importer.GetErrorString();
  if (scene == nullptr) return std::numeric_limits<double>::infinity();
  EXPECT_GE(scene->mNumAnimations, 1u);
  if (scene->mNumAnimations == 0) return std::numeric_limits<double>::infinity();
  const double ticks = scene->mAnimations[0]->mTicksPerSecond > 0
                           ? scene->mAnimations[0]->mTicksPerSecond
                           : 1.0;
  const int first = static_cast<int>(std::floor(track.keys().front().time_s * options.fps));
  const int last = static_cast<int>(std::ceil(track.keys().back().time_s * options.fps));
  std::vector<Transform> fk(static_cast<size_t>(s.num_joints()));
  double max_error_m = 0.0;
  for (int frame = first; frame <= last; ++frame) {
    const double t = frame / options.fps;
    Result<Pose> pose = track.Sample(s, t);
    EXPECT_TRUE(pose && LocalToModel(s, *pose, fk));
    Walk w{scene, ticks, t, {}};
    Accumulate(scene->mRootNode, aiMatrix4x4(), w);
    for (int j = 0; j < s.num_joints(); ++j) {
      const auto it = w.world_m.find(s.name(j));
      if (it == w.world_m.end()) {
        ADD_FAILURE() << "assimp has no node " << s.name(j);
        continue;
      }
      const Vec3& ours = fk[static_cast<size_t>(j)].translation_m;
      max_error_m = std::max(max_error_m, (it->second - ours).norm());
      EXPECT_VEC3_NEAR(ours, it->second, kToleranceM) << s.name(j) << " at t=" << t;
    }
  }
  std::cout << name << ": max joint error vs FK " << max_error_m << " m at "
            << (last - first + 1) << " frames\n";
  return max_error_m;
}

TEST(ColladaExportAssimpTest, MayaFormJointsFollowFkAtEveryFrame) {
  const Skeleton humanoid = DefaultHumanoid();
  const Skeleton twisted = testing::TwistedHumanoid();
  const auto maya = ColladaTransformForm::kDecomposedRotations;
  for (const Skeleton* s : {&humanoid, &twisted}) {
    const std::string tag = s == &humanoid ? "humanoid" : "twisted";
    ExpectAssimpMatchesFk(tag + "-spin", *s,
                          WithMovingRoot(*s, testing::SpinTrack(*s)), maya);
    ExpectAssimpMatchesFk(tag + "-gimbal", *s,
                          WithMovingRoot(*s, testing::GimbalTrack(*s)), maya);
  }
  // Not vacuous: the spin moves the left wrist by decimetres.
  std::vector<Transform> rest(static_cast<size_t>(humanoid.num_joints()));
  std::vector<Transform> turned(rest.size());
  const KeyPoseTrack spin = testing::SpinTrack(humanoid);
  ASSERT_TRUE(LocalToModel(humanoid, *spin.Sample(humanoid, 0.0), rest));
  ASSERT_TRUE(LocalToModel(humanoid, *spin.Sample(humanoid, 1.5), turned));
  const size_t wrist = testing::Joint(humanoid, "l_wrist");
  EXPECT_GT((turned[wrist].translation_m - rest[wrist].translation_m).norm(), 0.2);
}

TEST(ColladaExportAssimpTest, MatrixFormJointsFollowFkAtEveryFrame) {
  const Skeleton twisted = testing::TwistedHumanoid();
  ExpectAssimpMatchesFk("matrix-twisted-spin", twisted,
                        WithMovingRoot(twisted, testing::SpinTrack(twisted)),
                        ColladaTransformForm::kMatrix);
}

}  // namespace
}  // namespace pb
