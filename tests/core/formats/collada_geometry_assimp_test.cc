// tests/core/formats/collada_geometry_assimp_test.cc: our COLLADA meshes
// against assimp 5.2.5 (Debian's libassimp-dev), label "assimp".
//
// For every file in ../shared/data/collada that has geometry, assimp imports
// it in a child process (it crashes on one file, see kAssimpCannot) with no
// post-processing flag, and per node that holds meshes we compare the number
// of triangles (assimp keeps polygons: a face of n corners counts n - 2) and
// the model-space bounding box of the vertices within 1e-5 m: assimp's
// vertices are in the node's frame, so its box is of root * ... * node *
// vertex (the root holds unit and up axis, see collada_assimp_test.cc);
// ours is of joint_frame * position (rigid) or position (skinned). assimp
// names nodes by id, else sid, else name; ColladaMesh::node is the id, else
// the name. A COLLADA geometry with several primitive groups is several
// aiMeshes in one node: they are summed per node.
//
// Skinned meshes are compared at the scene pose (each vertex skinned by
// the joints' visual-scene transforms; assimp: bone node world * offset
// matrix), which checks bind shape, weights, joints and INV_BIND_MATRIX
// together. (Their raw vertices differ by design: ours are the bind shape
// in model space, bind_shape_matrix applied and the instancing node's
// transform not; assimp keeps the file's vertices under that node and folds
// bind_shape_matrix into the bone offsets.)
//
// Vertex counts differ by design and are printed only: assimp makes one
// vertex per face corner, we one per distinct (position, normal) pair.
//
// Among the files assimp reads and binds as COLLADA says, no node differs
// by more than 1e-5 m; the others are listed in AssimpCannot().
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/formats/collada_geometry.h"
#include "core/io/file.h"
#include "tests/helpers/assimp_child.h"
#include "tests/helpers/collada_files.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);
  void Add(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void Add(const Box& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  double Distance(const Box& b) const {
    return std::max((lo - b.lo).cwiseAbs().maxCoeff(), (hi - b.hi).cwiseAbs().maxCoeff());
  }
};

struct NodeMeshes {
  int64_t triangles = 0;
  int64_t vertices = 0;
  Box box;
};

struct AssimpResult {
  bool ok = false;
  std::string failure;
  std::map<std::string, NodeMeshes> nodes;
};

void Collect(const aiScene* scene, const aiNode* n, const aiMatrix4x4& parent_world,
             FILE* out) {
  const aiMatrix4x4 world = parent_world * n->mTransformation;
  for (unsigned k = 0; k < n->mNumMeshes; ++k) {
    const aiMesh* mesh = scene->mMeshes[n->mMeshes[k]];
    int64_t triangles = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      if (mesh->mFaces[f].mNumIndices >= 3) triangles += mesh->mFaces[f].mNumIndices - 2;
    }
    // Skinned meshes at the scene pose: sum of weight * bone node world *
    // offset matrix * vertex (the offset is INV_BIND_MATRIX times
    // bind_shape_matrix), divided by the vertex's total weight.
    std::vector<aiVector3D> skinned(mesh->mNumVertices, aiVector3D(0, 0, 0));
    std::vector<float> total(mesh->mNumVertices, 0.0f);
    for (unsigned b = 0; b < mesh->mNumBones; ++b) {
      const aiBone* bone = mesh->mBones[b];
      const aiNode* joint = scene->mRootNode->FindNode(bone->mName);
      if (joint == nullptr) continue;
      aiMatrix4x4 joint_world = joint->mTransformation;
      for (const aiNode* p = joint->mParent; p != nullptr; p = p->mParent) {
        joint_world = p->mTransformation * joint_world;
      }
      const aiMatrix4x4 m = joint_world * bone->mOffsetMatrix;
      for (unsigned w = 0; w < bone->mNumWeights; ++w) {
        const aiVertexWeight& vw = bone->mWeights[w];
        skinned[vw.mVertexId] += vw.mWeight * (m * mesh->mVertices[vw.mVertexId]);
        total[vw.mVertexId] += vw.mWeight;
      }
    }
    Box box;
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = total[v] > 0.0f ? skinned[v] / total[v] : world * mesh->mVertices[v];
      box.Add(Eigen::Vector3d(p.x, p.y, p.z));
    }
    std::fprintf(out, "M\t%u\t%lld\t%.17g %.17g %.17g %.17g %.17g %.17g\t%s\n",
                 mesh->mNumVertices, static_cast<long long>(triangles), box.lo.x(), box.lo.y(),
                 box.lo.z(), box.hi.x(), box.hi.y(), box.hi.z(), n->mName.C_Str());
  }
  for (unsigned i = 0; i < n->mNumChildren; ++i) Collect(scene, n->mChildren[i], world, out);
}

// Imports `path` with assimp in a child process (tests/helpers/assimp_child.h).
AssimpResult ImportInChild(const std::string& path) {
  AssimpResult result;
  const testing::ChildImport child =
      testing::ImportInChild(path, [](const aiScene& scene, FILE* out) {
        Collect(&scene, scene.mRootNode, aiMatrix4x4(), out);
        std::fprintf(out, "D\n");
      });
  if (!child.failure.empty()) {
    result.failure = child.failure;
    return result;
  }
  const std::string& text = child.text;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line == "D") result.ok = true;
    if (line.rfind("M\t", 0) != 0) continue;
    std::istringstream in(line.substr(2));
    NodeMeshes m;
    Box b;
    in >> m.vertices >> m.triangles >> b.lo.x() >> b.lo.y() >> b.lo.z() >> b.hi.x() >>
        b.hi.y() >> b.hi.z();
    in.get();
    std::string name;
    std::getline(in, name);
    NodeMeshes& n = result.nodes[name];
    n.vertices += m.vertices;
    n.triangles += m.triangles;
    n.box.Add(b);
  }
  if (!result.ok && result.failure.empty()) result.failure = "assimp gave no scene";
  return result;
}

// A skinned vertex at the scene pose: sum of weight * the joint's frame
// (model_matrix / unit_m) * inverse_bind_model * position over its resolved influences (the bind
// shape entry -1 keeps the position), divided by their total weight.
Eigen::Vector3d SkinnedAtScenePose(const ColladaMesh& m, const ColladaSkeleton& skeleton,
                                   size_t v) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double total = 0.0;
  for (uint32_t i = m.influence_begin[v]; i < m.influence_begin[v + 1]; ++i) {
    const int joint = m.influence_joints[i];
    const int entry = m.influence_entries[i];
    const double w = m.influence_weights[i];
    if (entry < 0) {
      sum += w * m.positions[v];
    } else if (joint >= 0) {
      // The joint's frame at the scene pose, metres: model_matrix / unit_m.
      Eigen::Matrix4d frame = skeleton.joints[static_cast<size_t>(joint)].model_matrix;
      frame.topLeftCorner<3, 3>() /= skeleton.unit_m;
      sum += w * (frame * m.inverse_bind_model[static_cast<size_t>(entry)] *
                  m.positions[v].homogeneous())
                     .head<3>();
    } else {
      continue;
    }
    total += w;
  }
  return total > 0.0 ? Eigen::Vector3d(sum / total) : m.positions[v];
}

std::map<std::string, NodeMeshes> Ours(const ColladaGeometry& g, const ColladaSkeleton& skeleton) {
  std::map<std::string, NodeMeshes> nodes;
  for (const ColladaMesh& m : g.meshes) {
    NodeMeshes& n = nodes[m.node];
    n.vertices += static_cast<int64_t>(m.positions.size());
    n.triangles += static_cast<int64_t>(m.triangles.size() / 3);
    for (size_t v = 0; v < m.positions.size(); ++v) {
      n.box.Add(m.kind == ColladaMeshKind::kRigid
                    ? Eigen::Vector3d((m.joint_frame * m.positions[v].homogeneous()).head<3>())
                    : SkinnedAtScenePose(m, skeleton, v));
    }
  }
  return nodes;
}

// Files on which assimp 5.2.5 gives no answer, and what is checked instead.
const std::map<std::string, std::string>& AssimpCannot() {
  static const std::map<std::string, std::string> m = {
      // assimp: "Cannot parse string '  0.0 0.0 ...' as a real number" (its
      // bug: COLLADA number lists are XML Schema lists, whitespace is
      // collapsed). Checked in collada_geometry_test (it reads) only.
      {"assimp/library_animation_clips.dae", "none"},
      // assimp: "Unsupported URL format in instance_image" (a 1.5 effect).
      // The same scene as the 1.4 file (SOURCES.md): compared with assimp's
      // result for that one.
      {"collada-dom/1.5/Seymour.dae", "collada-dom/1.4/Seymour.dae"},
      // assimp segfaults (SOURCES.md). valgrind shows why: an invalid
      // free() and invalid reads inside its importer on this file. Under
      // AddressSanitizer's allocator (the PB_SANITIZE build) it survives
      // and returns a skin that is 6 m off ours, built from that corrupt
      // memory, so an answer from it is never compared. Checked instead in
      // collada_geometry_test: bind-pose skinning gives back the bind shape,
      // 4 influences per vertex. (Rotating and translating
      // bind_shape_matrix values, which this file has, are compared on
      // skin_joints_maya85_zup and box_nested_animation.)
      {"cts/skin_4_influence_softimage75.dae", "assimp corrupts memory"},
      // Two skeletons: joint1..joint6 with ids (no sids) bend by +20
      // degrees per joint, joint7.. with sids joint1..joint6 (no ids) bend
      // by -20: mirror images in x. The skin's Name_array holds
      // "joint1 ... joint6" and <skeleton> is the visual scene. The COLLADA
      // 1.4.1 specification (<instance_controller>: <skeleton> says where
      // the skin starts searching for its joint nodes; a Name_array of a
      // JOINT source holds sids) makes the entries sids searched below the
      // skeleton root, which is what this CTS case ("Test a source of a
      // skin using Name_array to reference joints with the joint's sid")
      // checks; assimp 5.2.5 binds bones by node name/id instead and so
      // skins to the other skeleton. Checked: our box is assimp's mirrored
      // in x.
      {"cts/skin_search_sid_first_maya80.dae", "mirror x"},
      // assimp 5.2.5 reads no mesh for this instance_controller of a
      // <morph> whose source is a skin controller (measured: node "grid"
      // holds none; the only aiMesh is the bone stand-in that assimp's
      // SkeletonMeshBuilder puts into the root node of a scene without
      // meshes). Checked in collada_geometry_test (it reads, weights sum
      // to 1); here only that assimp still has no mesh in our nodes.
      {"cts/morph_on_skin_softimage8.dae", "assimp has no mesh"},
  };
  return m;
}

std::vector<std::string> FilesWithGeometry() {
  std::vector<std::string> files;
  for (const std::string& f : testing::SharedColladaFiles(/*with_zae=*/false)) {
    auto bytes = ReadFile(testing::SharedDataPath("collada/" + f));
    if (bytes && bytes->find("<geometry") != std::string::npos) files.push_back(f);
  }
  return files;
}

void ExpectAgrees(const std::string& file, const ColladaGeometry& geo,
                  const ColladaSkeleton& skeleton, const AssimpResult& theirs) {
  const std::map<std::string, NodeMeshes> ours = Ours(geo, skeleton);
  double worst = 0.0;
  int64_t triangles = 0, our_vertices = 0, their_vertices = 0;
  for (const auto& [name, n] : ours) {
    const auto it = theirs.nodes.find(name);
    ASSERT_NE(it, theirs.nodes.end()) << "assimp has no meshes in node " << name;
    EXPECT_EQ(n.triangles, it->second.triangles) << name;
    const double d = n.box.Distance(it->second.box);
    EXPECT_LE(d, 1e-5) << name << ": ours " << n.box.lo.transpose() << " .. "
                       << n.box.hi.transpose() << ", assimp " << it->second.box.lo.transpose()
                       << " .. " << it->second.box.hi.transpose();
    worst = std::max(worst, d);
    triangles += n.triangles;
    our_vertices += n.vertices;
    their_vertices += it->second.vertices;
  }
  EXPECT_EQ(ours.size(), theirs.nodes.size()) << "nodes with meshes";
  std::printf("[ assimp   ] %-44s %2zu nodes, %6lld triangles, vertices %lld (assimp %lld), "
              "largest box difference %.3g m\n",
              file.c_str(), ours.size(), static_cast<long long>(triangles),
              static_cast<long long>(our_vertices), static_cast<long long>(their_vertices),
              worst);
}

TEST(ColladaGeometryAssimpTest, TrianglesAndBoxesAgreeWithAssimp) {
  PB_REQUIRE_SHARED_DATA("collada");
  const std::vector<std::string> files = FilesWithGeometry();
  ASSERT_FALSE(files.empty());
  std::map<std::string, AssimpResult> imported;
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const std::string path = testing::SharedDataPath("collada/" + f);
    ColladaSkeleton skeleton;
    const auto ours = LoadColladaGeometry(path, {}, {}, &skeleton);
    ASSERT_TRUE(ours.has_value()) << ours.error().ToString();
    const AssimpResult theirs = ImportInChild(path);
    imported[f] = theirs;
    const auto cannot = AssimpCannot().find(f);
    if (cannot != AssimpCannot().end() && cannot->second == "mirror x") {
      ASSERT_TRUE(theirs.ok) << theirs.failure;
      AssimpResult mirrored = theirs;
      for (auto& [name, n] : mirrored.nodes) {
        const double lo = n.box.lo.x();
        n.box.lo.x() = -n.box.hi.x();
        n.box.hi.x() = -lo;
      }
      std::printf("[ assimp   ] %-44s assimp binds the other skeleton; vs assimp mirrored:\n",
                  f.c_str());
      ExpectAgrees(f + " (mirrored)", *ours, skeleton, mirrored);
      continue;
    }
    if (cannot != AssimpCannot().end() && cannot->second == "assimp corrupts memory") {
      std::printf("[ assimp   ] %-44s assimp corrupts memory on it (%s); not compared\n",
                  f.c_str(), theirs.ok ? "survived this time" : theirs.failure.c_str());
      continue;
    }
    if (cannot != AssimpCannot().end() && cannot->second == "assimp has no mesh") {
      ASSERT_TRUE(theirs.ok) << theirs.failure;
      const auto ours_by_node = Ours(*ours, skeleton);
      if (std::none_of(ours_by_node.begin(), ours_by_node.end(),
                       [&](const auto& n) { return theirs.nodes.count(n.first) != 0; })) {
        std::printf("[ assimp   ] %-44s assimp gives no mesh; not compared\n", f.c_str());
        continue;
      }
    }
    if (cannot == AssimpCannot().end() || theirs.ok) {
      ASSERT_TRUE(theirs.ok) << theirs.failure;
      ExpectAgrees(f, *ours, skeleton, theirs);
      continue;
    }
    std::printf("[ assimp   ] %-44s assimp fails (%s); checked against: %s\n", f.c_str(),
                theirs.failure.c_str(), cannot->second.c_str());
    if (cannot->second != "none") {
      const auto other = imported.find(cannot->second);
      ASSERT_NE(other, imported.end()) << "compare after " << cannot->second;
      ASSERT_TRUE(other->second.ok);
      ExpectAgrees(f + " (vs 1.4 by assimp)", *ours, skeleton, other->second);
    }
  }
}

}  // namespace
}  // namespace pb
