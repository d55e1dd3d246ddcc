// tests/core/formats/collada_assimp_test.cc: our COLLADA joints against
// assimp 5.2.5 (Debian's libassimp-dev), label "assimp".
//
// For every file in ../shared/data/collada that has joints, assimp imports it
// in a child process (it crashes on one of them, see below) and every
// joint's world position is compared with ours within 1e-5 m.
//
// How assimp 5.2.5's COLLADA importer converts (measured on these files and
// read in its ColladaLoader): it names each aiNode after the COLLADA node's
// id, else its sid, else "$ColladaAutoName$_N"; it keeps the file's own axes
// and units in every node and puts both conversions into the root node's
// transformation: unit meter times the up-axis rotation (Z_UP: rows
// (1 0 0) (0 0 1) (0 -1 0), the same as COLLADA's Z_UP -> Y_UP).
// So world = root * ... * node, accumulated here from the root, is in metres
// and Y up like ours, and the test also checks that assimp's root transform
// equals our ColladaSkeleton::document_to_model. No aiProcess flag is set.
// assimp stores floats, hence the 1e-5 m tolerance.
//
// Where assimp cannot give an answer, the test asserts what the COLLADA
// specification says instead (see kAssimpCannot below). Among the files
// assimp reads, no joint disagrees with it by more than 1e-5 m.
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/formats/collada_reader.h"
#include "core/formats/collada_writer.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/assimp_child.h"
#include "tests/helpers/collada_files.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

struct AssimpNode {
  std::string name;
  int parent = -1;
  Vec3 world = Vec3::Zero();
};

struct AssimpScene {
  bool ok = false;
  std::string failure;  // assimp's error, or how the child died
  Eigen::Matrix3d root_linear = Eigen::Matrix3d::Identity();
  std::vector<AssimpNode> nodes;  // depth-first, parents first
};

void Collect(const aiNode* n, const aiMatrix4x4& parent_world, int parent, int* counter,
             FILE* out) {
  const aiMatrix4x4 world = parent_world * n->mTransformation;
  const int index = (*counter)++;
  std::fprintf(out, "N\t%d\t%.17g %.17g %.17g\t%s\n", parent, static_cast<double>(world.a4),
               static_cast<double>(world.b4), static_cast<double>(world.c4),
               n->mName.C_Str());
  for (unsigned i = 0; i < n->mNumChildren; ++i) Collect(n->mChildren[i], world, index, counter, out);
}

// Imports `path` with assimp in a child process (tests/helpers/assimp_child.h).
AssimpScene ImportInChild(const std::string& path) {
  AssimpScene result;
  const testing::ChildImport child =
      testing::ImportInChild(path, [](const aiScene& scene, FILE* out) {
        const aiMatrix4x4& r = scene.mRootNode->mTransformation;
        std::fprintf(out, "R\t%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
                     static_cast<double>(r.a1), static_cast<double>(r.a2),
                     static_cast<double>(r.a3), static_cast<double>(r.b1),
                     static_cast<double>(r.b2), static_cast<double>(r.b3),
                     static_cast<double>(r.c1), static_cast<double>(r.c2),
                     static_cast<double>(r.c3));
        int counter = 0;
        Collect(scene.mRootNode, aiMatrix4x4(), -1, &counter, out);
      });
  if (!child.failure.empty()) {
    result.failure = child.failure;
    return result;
  }
  const std::string& text = child.text;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind("R\t", 0) == 0) {
      std::istringstream in(line.substr(2));
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) in >> result.root_linear(r, c);
      }
      continue;
    }
    if (line.rfind("N\t", 0) != 0) continue;
    std::istringstream in(line.substr(2));
    AssimpNode n;
    in >> n.parent >> n.world.x() >> n.world.y() >> n.world.z();
    in.get();  // the tab
    std::getline(in, n.name);
    result.nodes.push_back(std::move(n));
  }
  result.ok = !result.nodes.empty();
  if (!result.ok) result.failure = "assimp gave no nodes";
  return result;
}

bool Descends(const AssimpScene& s, int node, int ancestor) {
  for (int n = s.nodes[static_cast<size_t>(node)].parent; n >= 0;
       n = s.nodes[static_cast<size_t>(n)].parent) {
    if (n == ancestor) return true;
  }
  return false;
}

// Our joint -> assimp node: the node named like assimp names it (id, else
// sid), not yet taken, below the node our parent joint matched.
std::vector<int> Match(const ColladaSkeleton& ours, const AssimpScene& theirs) {
  std::vector<int> match(ours.joints.size(), -1);
  std::vector<bool> taken(theirs.nodes.size(), false);
  for (size_t j = 0; j < ours.joints.size(); ++j) {
    const ColladaJoint& joint = ours.joints[j];
    const std::string& key = joint.id.empty() ? joint.sid : joint.id;
    const int parent = joint.parent < 0 ? -1 : match[static_cast<size_t>(joint.parent)];
    for (size_t n = 0; n < theirs.nodes.size(); ++n) {
      if (taken[n] || theirs.nodes[n].name != key) continue;
      if (parent >= 0 && !Descends(theirs, static_cast<int>(n), parent)) continue;
      match[j] = static_cast<int>(n);
      taken[n] = true;
      break;
    }
  }
  return match;
}

// Files on which assimp 5.2.5 gives no answer (SOURCES.md, and measured
// here), and what the test asserts instead.
const std::map<std::string, std::string>& AssimpCannot() {
  static const std::map<std::string, std::string> m = {
      // assimp: 'Cannot parse string "  0.0 0.0 0.0 1.0  " as a real
      // number'. COLLADA's float lists are XML Schema list types, whose
      // whitespace is collapsed: leading and trailing spaces are valid, so
      // this is assimp's bug. Instead: the Blender exporter writes the
      // armature's rest pose both as the node matrices and as the skin's
      // INV_BIND_MATRIX, and COLLADA defines the bind pose of a joint as
      // inverse(INV_BIND_MATRIX) in scene space, so both must agree.
      {"assimp/library_animation_clips.dae", "bind pose"},
      // assimp: "Unsupported URL format in instance_image" (a 1.5 effect,
      // nothing to do with joints). SOURCES.md: the same scene as the 1.4
      // file, converted to 1.5, so assimp's 1.4 positions must hold.
      {"collada-dom/1.5/Seymour.dae", "collada-dom/1.4/Seymour.dae"},
      // assimp segfaults (SIGSEGV) in its skin code. The file's own bind
      // pose is not its scene pose, so there is no second opinion; the
      // reader's FK consistency is checked in collada_reader_test.
      {"cts/skin_4_influence_softimage75.dae", "none"},
  };
  return m;
}

std::vector<std::string> FilesWithJoints() {
  std::vector<std::string> files;
  for (const std::string& f : testing::SharedColladaFiles(/*with_zae=*/false)) {
    const auto s = LoadColladaSkeleton(testing::SharedDataPath("collada/" + f));
    // Kinematics skeletons have no JOINT node to match by name; see
    // PumaArmKinematicsAgreeWithItsVisualScene.
    if (s && s->source == ColladaSkeletonSource::kVisualScene) files.push_back(f);
  }
  return files;
}

void ExpectAgrees(const std::string& file, const ColladaSkeleton& ours,
                  const AssimpScene& theirs) {
  EXPECT_LE((theirs.root_linear - ours.document_to_model.topLeftCorner<3, 3>())
                .cwiseAbs()
                .maxCoeff(),
            1e-6)
      << "assimp's unit/up-axis root transform differs from ours:\n"
      << theirs.root_linear;
  const std::vector<int> match = Match(ours, theirs);
  double worst = 0.0;
  for (size_t j = 0; j < ours.joints.size(); ++j) {
    const ColladaJoint& joint = ours.joints[j];
    ASSERT_GE(match[j], 0) << "assimp has no node for joint " << joint.name;
    const Vec3& p = theirs.nodes[static_cast<size_t>(match[j])].world;
    EXPECT_VEC3_NEAR(p, joint.model_position_m, 1e-5) << joint.name;
    worst = std::max(worst, (p - joint.model_position_m).norm());
  }
  std::printf("[ assimp   ] %-40s %2zu joints, largest difference %.3g m\n", file.c_str(),
              ours.joints.size(), worst);
}

TEST(ColladaAssimpTest, JointWorldPositionsAgreeWithAssimp) {
  PB_REQUIRE_SHARED_DATA("collada");
  const std::vector<std::string> files = FilesWithJoints();
  ASSERT_FALSE(files.empty());
  std::map<std::string, AssimpScene> imported;
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const std::string path = testing::SharedDataPath("collada/" + f);
    const auto ours = LoadColladaSkeleton(path);
    ASSERT_TRUE(ours.has_value());
    const AssimpScene theirs = ImportInChild(path);
    imported[f] = theirs;
    const auto cannot = AssimpCannot().find(f);
    if (cannot == AssimpCannot().end()) {
      ASSERT_TRUE(theirs.ok) << theirs.failure;
      ExpectAgrees(f, *ours, theirs);
      continue;
    }
    if (theirs.ok) {  // A newer assimp reads it: compare after all.
      ExpectAgrees(f, *ours, theirs);
      continue;
    }
    std::printf("[ assimp   ] %-40s assimp fails (%s); checked against: %s\n", f.c_str(),
                theirs.failure.c_str(), cannot->second.c_str());
    if (cannot->second == "bind pose") {
      for (const ColladaJoint& j : ours->joints) {
        ASSERT_TRUE(j.bind_model.has_value()) << j.name;
        EXPECT_VEC3_NEAR(j.bind_model->translation_m, j.model_position_m, 1e-5) << j.name;
      }
    } else if (cannot->second != "none") {
      const auto other = imported.find(cannot->second);
      ASSERT_NE(other, imported.end()) << "compare after " << cannot->second;
      ASSERT_TRUE(other->second.ok);
      ExpectAgrees(f + " (vs 1.4 by assimp)", *ours, other->second);
    }
  }
}

// assimp reads no COLLADA kinematics, but OpenRAVE writes the PUMA arm's
// visual scene to follow its kinematics model: each joint's
// <bind_joint_axis target="visual1/node_jointK_axis0"> is a <rotate> in
// node v1.node(K+1), after that node's attachment transforms and before
// its link transforms, which move nothing (zero translations). So joint JK
// sits at the origin of node v1.node(K+1), and the root link "Base" at
// v1.node0. The Khronos kin15_* files are left out: their visual scenes
// undo each joint's offset around its axis ("Kinematics transformation
// begin/end" blocks) and ignore the root link's own transforms, so they
// place no joint where the kinematics model does.
TEST(ColladaAssimpTest, PumaArmKinematicsAgreeWithItsVisualScene) {
  PB_REQUIRE_SHARED_DATA("collada/openrave/pumaarm.dae");
  const std::string path = testing::SharedDataPath("collada/openrave/pumaarm.dae");
  const auto ours = LoadColladaSkeleton(path);
  ASSERT_TRUE(ours.has_value()) << ours.error().ToString();
  ASSERT_EQ(ours->source, ColladaSkeletonSource::kKinematicsModels);
  const AssimpScene theirs = ImportInChild(path);
  ASSERT_TRUE(theirs.ok) << theirs.failure;
  ASSERT_EQ(ours->joints.size(), 7u);
  double worst = 0.0;
  for (size_t j = 0; j < ours->joints.size(); ++j) {
    const std::string node = "v1.node" + std::to_string(j);
    const auto it = std::find_if(theirs.nodes.begin(), theirs.nodes.end(),
                                 [&](const AssimpNode& n) { return n.name == node; });
    ASSERT_NE(it, theirs.nodes.end()) << node;
    EXPECT_VEC3_NEAR(it->world, ours->joints[j].model_position_m, 1e-5) << ours->joints[j].name;
    worst = std::max(worst, (it->world - ours->joints[j].model_position_m).norm());
  }
  std::printf("[ assimp   ] %-40s %2zu joints, largest difference %.3g m\n",
              "openrave/pumaarm.dae (kinematics)", ours->joints.size(), worst);
}

// Our COLLADA 1.5 export (a kinematics model beside the visual scene):
// assimp reads the JOINT nodes where we put them.
TEST(ColladaAssimpTest, Collada15ExportAgreesWithAssimp) {
  const Skeleton s = DefaultHumanoid();
  KeyPoseTrack track;
  KeyPose key;
  key.pose = Pose::Rest(s);
  ASSERT_TRUE(track.Insert(s, key).has_value());
  ColladaExportOptions options;
  options.version = ColladaVersion::k150;
  const std::string dir = testing::TempDir("assimp15");
  const std::string path = dir + "/humanoid15.dae";
  ASSERT_TRUE(SaveColladaAnimation(path, s, track, options).has_value());
  const auto ours = LoadColladaSkeleton(path);
  ASSERT_TRUE(ours.has_value()) << ours.error().ToString();
  ASSERT_EQ(ours->skeleton.chains.size(), s.chains().size());
  const AssimpScene theirs = ImportInChild(path);
  ASSERT_TRUE(theirs.ok) << theirs.failure;
  ExpectAgrees("humanoid export, COLLADA 1.5", *ours, theirs);
}

TEST(ColladaAssimpTest, ChildProcessSurvivesAssimpCrashes) {
  // The documented crash really is one (else the skip above is stale).
  PB_REQUIRE_SHARED_DATA("collada/cts/skin_4_influence_softimage75.dae");
  const AssimpScene s =
      ImportInChild(testing::SharedDataPath("collada/cts/skin_4_influence_softimage75.dae"));
  if (s.ok) GTEST_SKIP() << "this assimp no longer crashes on the Softimage file";
  EXPECT_NE(s.failure.find("signal"), std::string::npos) << s.failure;
}

}  // namespace
}  // namespace pb
