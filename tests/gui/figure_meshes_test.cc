// A COLLADA document's meshes on the figure: where the document puts them
// at the rest pose, moved by their joints' motion in a pose, and drawn.
#include "gui/figure_meshes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/io/file.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/skeleton_builder.h"
#include "gui/skeleton_renderer.h"
#include "tests/helpers/test_data.h"

namespace pb::gui {
namespace {

// tests/data/render/wooden-puppet.dae: a square (facing +Z) under each of
// two joints, the lower joint half a metre below the upper.
const std::string kPuppet = testing::SourcePath("tests/data/render/wooden-puppet.dae");

struct Loaded {
  Skeleton skeleton;
  FigureMeshes meshes;
};

std::optional<Loaded> Load(std::string_view bytes, const std::string& name) {
  auto collada = ReadColladaSkeleton(bytes, name);
  EXPECT_TRUE(collada.has_value()) << collada.error().ToString();
  if (!collada) return std::nullopt;
  auto geometry = ReadColladaGeometry(bytes, name, *collada);
  EXPECT_TRUE(geometry.has_value()) << geometry.error().ToString();
  auto skeleton = BuildSkeleton(collada->skeleton);
  EXPECT_TRUE(skeleton.has_value());
  if (!geometry || !skeleton) return std::nullopt;
  FigureMeshes meshes = BindFigureMeshes(std::move(*geometry), *collada, *skeleton);
  return Loaded{std::move(*skeleton), std::move(meshes)};
}

std::vector<Transform> Models(const Skeleton& s, const Pose& pose) {
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(LocalToModel(s, pose, m));
  return m;
}

std::vector<Vec3> Positions(const SkeletonMesh& mesh) {
  std::vector<Vec3> out;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const float* f = mesh.vertices.data() + v * SkeletonMesh::kFloatsPerVertex;
    out.emplace_back(f[0], f[1], f[2]);
  }
  return out;
}

TEST(FigureMeshes, RigidLimbsSitWhereTheDocumentPutsThemAndFollowTheirJoints) {
  auto loaded = Load(*ReadFile(kPuppet), kPuppet);
  ASSERT_TRUE(loaded.has_value());
  const Skeleton& s = loaded->skeleton;
  ASSERT_EQ(loaded->meshes.geometry.meshes.size(), 2u);
  EXPECT_EQ(loaded->meshes.triangles(), 4u);
  const Pose rest = Pose::Rest(s);
  const auto rest_models = Models(s, rest);
  SkeletonMesh at_rest;
  AppendPosedMeshes(loaded->meshes, rest_models, rest_models, Colour{1, 0, 0}, &at_rest);
  ASSERT_EQ(at_rest.vertex_count(), 12u);
  // Triangle corners 0 1 2 0 2 3 of the square under (0, 1, 0), then under
  // (0, 0.5, 0).
  const Vec3 corners[4] = {{-0.1, -0.4, 0}, {0.1, -0.4, 0}, {0.1, 0, 0}, {-0.1, 0, 0}};
  const int order[6] = {0, 1, 2, 0, 2, 3};
  const std::vector<Vec3> p = Positions(at_rest);
  for (int k = 0; k < 6; ++k) {
    EXPECT_LT((p[static_cast<size_t>(k)] - (Vec3(0, 1, 0) + corners[order[k]])).norm(), 1e-6) << k;
    EXPECT_LT((p[static_cast<size_t>(6 + k)] - (Vec3(0, 0.5, 0) + corners[order[k]])).norm(), 1e-6)
        << k;
  }
  // Bend the upper joint 90 degrees about +Z: the lower limb swings about
  // (0, 1, 0) to the +X side, square and all.
  Pose bent = rest;
  const int upper = *s.FindJoint("upper");
  const Quat turn(Eigen::AngleAxisd(0.5 * std::numbers::pi, Vec3::UnitZ()));
  bent.local_rotations[static_cast<size_t>(upper)] =
      turn * bent.local_rotations[static_cast<size_t>(upper)];
  SkeletonMesh posed;
  AppendPosedMeshes(loaded->meshes, rest_models, Models(s, bent), Colour{1, 0, 0}, &posed);
  const std::vector<Vec3> q = Positions(posed);
  const Vec3 pivot(0, 1, 0);
  for (size_t k = 0; k < 12; ++k) {
    EXPECT_LT((q[k] - (pivot + turn * (p[k] - pivot))).norm(), 1e-6) << k;
  }
  // Lit from the eye: the normals face +Z, turned about Z they still do.
  const float* n = posed.vertices.data() + 3;
  EXPECT_NEAR(std::abs(n[2]), 1.0f, 1e-6f);
}

TEST(FigureMeshes, ASkinTurnsWithTheWholeSkeletonAboutItsRoot) {
  PB_REQUIRE_SHARED_DATA("collada/collada-dom/1.4/Seymour.dae");
  const std::string path = testing::SharedDataPath("collada/collada-dom/1.4/Seymour.dae");
  auto bytes = ReadFile(path);
  ASSERT_TRUE(bytes.has_value());
  auto loaded = Load(*bytes, path);
  ASSERT_TRUE(loaded.has_value());
  const Skeleton& s = loaded->skeleton;
  ASSERT_EQ(loaded->meshes.geometry.meshes.size(), 1u);
  ASSERT_EQ(loaded->meshes.geometry.meshes[0].kind, ColladaMeshKind::kSkinned);
  const auto rest_models = Models(s, Pose::Rest(s));
  SkeletonMesh at_rest;
  AppendPosedMeshes(loaded->meshes, rest_models, rest_models, Colour{1, 0, 0}, &at_rest);
  // Turning the root turns every joint the same way about the root, and
  // so every skinned vertex.
  Pose turned = Pose::Rest(s);
  const Quat turn(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  turned.local_rotations[0] = turn * turned.local_rotations[0];
  SkeletonMesh posed;
  AppendPosedMeshes(loaded->meshes, rest_models, Models(s, turned), Colour{1, 0, 0}, &posed);
  const std::vector<Vec3> a = Positions(at_rest), b = Positions(posed);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 1000u);
  const Vec3 root = rest_models[0].translation_m;
  double worst = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    worst = std::max(worst, (b[k] - (root + turn * (a[k] - root))).norm());
  }
  EXPECT_LT(worst, 1e-5);  // float vertices
}

TEST(FigureMeshes, RenderDrawsTheLimbsInTheMeshColour) {
  auto loaded = Load(*ReadFile(kPuppet), kPuppet);
  ASSERT_TRUE(loaded.has_value());
  RenderOptions options;
  options.width = 300;
  options.height = 300;
  options.meshes = &loaded->meshes;
  const Pose rest = Pose::Rest(loaded->skeleton);
  auto r = RenderPose(loaded->skeleton, rest, options);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  // A point of the upper square beside the joint spheres and the bone.
  const auto at = r->camera.Project(Vec3(0.07, 0.8, 0.0));
  ASSERT_TRUE(at.has_value());
  const Rgba got = r->image.At(static_cast<int>(at->x_mm), static_cast<int>(at->y_mm));
  const Colour& c = options.style.mesh;
  EXPECT_NEAR(got.r, std::round(c.r * 255.0f), 6);
  EXPECT_NEAR(got.g, std::round(c.g * 255.0f), 6);
  EXPECT_NEAR(got.b, std::round(c.b * 255.0f), 6);
  // Without the meshes, that point is background.
  options.meshes = nullptr;
  auto bare = RenderPose(loaded->skeleton, rest, options);
  ASSERT_TRUE(bare.has_value());
  const auto at2 = bare->camera.Project(Vec3(0.07, 0.8, 0.0));
  const Rgba bg = bare->image.At(static_cast<int>(at2->x_mm), static_cast<int>(at2->y_mm));
  EXPECT_NEAR(bg.r, std::round(options.style.background.r * 255.0f), 2);
}

}  // namespace
}  // namespace pb::gui
