// The renderer, offscreen through OSMesa (llvmpipe): the figure lands where
// the camera's own projection says, in its side's colour, and the whole
// image matches the reviewed reference within a tolerance.
#include "gui/skeleton_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>

#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "gui/image.h"
#include "gui/osmesa_context.h"
#include "tests/helpers/test_data.h"

namespace pb::gui {
namespace {

Rgba Expected(const Colour& c) {
  const auto byte = [](float v) { return static_cast<uint8_t>(std::lround(v * 255.0f)); };
  return Rgba{byte(c.r), byte(c.g), byte(c.b), 255};
}

// Each channel within `tolerance` (llvmpipe rounds, shading varies a little
// across a sphere's centre pixel).
::testing::AssertionResult Near(const Rgba& got, const Rgba& want, int tolerance = 6) {
  const int d = std::max({std::abs(got.r - want.r), std::abs(got.g - want.g),
                          std::abs(got.b - want.b), std::abs(got.a - want.a)});
  if (d <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "got (" << int{got.r} << "," << int{got.g} << "," << int{got.b} << "," << int{got.a}
         << "), want (" << int{want.r} << "," << int{want.g} << "," << int{want.b} << ","
         << int{want.a} << ")";
}

std::vector<Transform> Models(const Skeleton& s, const Pose& pose) {
  std::vector<Transform> m(static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(LocalToModel(s, pose, m));
  return m;
}

// The pixel Camera::Project puts `p` in (ViewCamera: 1 mm = 1 pixel).
std::pair<int, int> Pixel(const Camera& camera, const Vec3& p) {
  const auto s = camera.Project(p);
  EXPECT_TRUE(s.has_value());
  return {static_cast<int>(std::floor(s->x_mm)), static_cast<int>(std::floor(s->y_mm))};
}

TEST(JointSide, ReadsTheUsualNamingSchemes) {
  EXPECT_EQ(JointSide("l_wrist"), -1);
  EXPECT_EQ(JointSide("r_knee"), 1);
  EXPECT_EQ(JointSide("LeftArm"), -1);
  EXPECT_EQ(JointSide("mixamorig:RightHand"), 1);
  EXPECT_EQ(JointSide("hand.L"), -1);
  EXPECT_EQ(JointSide("upperarm_r"), 1);
  EXPECT_EQ(JointSide("pelvis_root"), 0);
  EXPECT_EQ(JointSide("chest"), 0);
  EXPECT_EQ(JointSide("l"), 0);
}

TEST(ClipFromModel, PutsPointsWhereCameraProjectPutsThem) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Projection projection : {Projection::kOrthographic, Projection::kPerspective}) {
    Camera c;
    c.projection = projection;
    c.width_mm = 640;
    c.height_mm = 360;
    c.yaw_rad = 0.7;
    c.pitch_rad = -0.3;
    c.target_m = Vec3(0.2, 1.1, -0.4);
    c.distance_m = 4.0;
    c.ortho_height_m = 2.5;
    const Eigen::Matrix4d clip = ClipFromModel(c, 1.0, 7.0);
    for (int i = 0; i < 200; ++i) {
      const Vec3 p = c.target_m + Vec3(u(rng), u(rng), u(rng));
      const Eigen::Vector4d h = clip * p.homogeneous();
      const Vec3 ndc = h.head<3>() / h.w();
      const ScreenPoint s = *c.Project(p);
      EXPECT_NEAR((ndc.x() + 1.0) * 0.5 * c.width_mm, s.x_mm, 1e-9);
      EXPECT_NEAR((1.0 - ndc.y()) * 0.5 * c.height_mm, s.y_mm, 1e-9);
      // Depth: near -> -1, far -> +1, increasing with the distance.
      EXPECT_GT(ndc.z(), -1.0);
      EXPECT_LT(ndc.z(), 1.0);
    }
    const Vec3 at_near = c.Eye() + 1.0 * c.Forward(), at_far = c.Eye() + 7.0 * c.Forward();
    const Eigen::Vector4d hn = clip * at_near.homogeneous(), hf = clip * at_far.homogeneous();
    EXPECT_NEAR(hn.z() / hn.w(), -1.0, 1e-12);
    EXPECT_NEAR(hf.z() / hf.w(), 1.0, 1e-12);
  }
}

TEST(BuildSkeletonMesh, HasASpherePerJointAndACylinderPerBone) {
  const Skeleton s = DefaultHumanoid();
  const auto models = Models(s, Pose::Rest(s));
  const RenderStyle style;
  const SkeletonMesh mesh = BuildSkeletonMesh(s, models, style);
  int bones = 0;
  for (int j = 0; j < s.num_joints(); ++j) bones += s.parent(j) >= 0 ? 1 : 0;
  // 10 rings x 18 segments x 2 triangles per sphere, 14 sides x 2 per bone.
  EXPECT_EQ(mesh.vertex_count(),
            static_cast<size_t>(3 * (s.num_joints() * 10 * 18 * 2 + bones * 14 * 2)));
  Vec3 lo = models[0].translation_m, hi = lo;
  for (const Transform& m : models) {
    lo = lo.cwiseMin(m.translation_m);
    hi = hi.cwiseMax(m.translation_m);
  }
  const double r = style.joint_radius_share * (hi - lo).norm();
  // The spheres reach out by r on the axes their rings and segments hit,
  // by r cos(10 degrees) at least (18 segments of 20 degrees).
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(mesh.lo_m[a], lo[a] - r * std::cos(std::numbers::pi / 18) + 1e-9) << a;
    EXPECT_GE(mesh.lo_m[a], lo[a] - r - 1e-9) << a;
    EXPECT_GE(mesh.hi_m[a], hi[a] + r * std::cos(std::numbers::pi / 18) - 1e-9) << a;
    EXPECT_LE(mesh.hi_m[a], hi[a] + r + 1e-9) << a;
  }
  // Every normal is a unit vector.
  for (size_t v = 0; v < mesh.vertex_count(); v += 97) {
    const float* n = mesh.vertices.data() + v * SkeletonMesh::kFloatsPerVertex + 3;
    EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0f, 1e-5f);
  }
}

TEST(BuildPosedMesh, IsTheFiguresPosedMeshAlone) {
  const Skeleton s = DefaultHumanoid();
  Pose pose = Pose::Rest(s);
  pose.local_rotations[static_cast<size_t>(*s.FindJoint("r_elbow"))] =
      Quat(Eigen::AngleAxisd(1.0, Vec3::UnitX()));
  auto figure = BuildFigure(s, pose, RenderStyle{});
  auto posed = BuildPosedMesh(s, pose, RenderStyle{});
  ASSERT_TRUE(figure.has_value() && posed.has_value());
  EXPECT_EQ(posed->vertices, figure->posed.vertices);
  EXPECT_EQ(posed->lo_m, figure->posed.lo_m);
  EXPECT_NE(figure->rest.vertices, figure->posed.vertices);
  Pose wrong;
  EXPECT_FALSE(BuildPosedMesh(s, wrong, RenderStyle{}).has_value());
}

TEST(RenderPose, DrawsEveryJointWhereTheCameraProjectsItInItsSidesColour) {
  const Skeleton s = DefaultHumanoid();
  const Pose rest = Pose::Rest(s);
  RenderOptions options;
  options.width = 400;
  options.height = 300;
  auto r = RenderPose(s, rest, options);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  ASSERT_EQ(r->image.width, 400);
  ASSERT_EQ(r->image.height, 300);
  const RenderStyle& style = options.style;
  const auto models = Models(s, rest);
  for (int j = 0; j < s.num_joints(); ++j) {
    const auto [x, y] = Pixel(r->camera, models[static_cast<size_t>(j)].translation_m);
    ASSERT_TRUE(x >= 0 && x < 400 && y >= 0 && y < 300) << s.name(j);
    const int side = JointSide(s.name(j));
    const Colour& c = side < 0 ? style.left : side > 0 ? style.right : style.centre;
    EXPECT_TRUE(Near(r->image.At(x, y), Expected(c))) << s.name(j);
  }
  // Front view: the figure's left (+X) on the image's right.
  const auto [lx, ly] =
      Pixel(r->camera, models[static_cast<size_t>(*s.FindJoint("l_wrist"))].translation_m);
  const auto [rx, ry] =
      Pixel(r->camera, models[static_cast<size_t>(*s.FindJoint("r_wrist"))].translation_m);
  EXPECT_GT(lx, rx);
  EXPECT_EQ(ly, ry);
  // Background in the corners and between the legs below the pelvis.
  const Rgba background = Expected(style.background);
  EXPECT_TRUE(Near(r->image.At(0, 0), background, 1));
  EXPECT_TRUE(Near(r->image.At(399, 299), background, 1));
  const auto [kx, ky] =
      Pixel(r->camera, 0.5 * (models[static_cast<size_t>(*s.FindJoint("l_knee"))].translation_m +
                              models[static_cast<size_t>(*s.FindJoint("r_knee"))].translation_m));
  EXPECT_TRUE(Near(r->image.At(kx, ky), background, 1));
}

TEST(RenderPose, ARaisedArmMovesTheWristInTheImage) {
  const Skeleton s = DefaultHumanoid();
  Pose pose = Pose::Rest(s);
  const int shoulder = *s.FindJoint("l_shoulder");
  const int wrist = *s.FindJoint("l_wrist");
  // Abduct the left arm 90 degrees about +Z: the hanging arm points to +X.
  pose.local_rotations[static_cast<size_t>(shoulder)] =
      Quat(Eigen::AngleAxisd(0.5 * std::numbers::pi, Vec3::UnitZ())) *
      pose.local_rotations[static_cast<size_t>(shoulder)];
  RenderOptions options;
  options.width = 400;
  options.height = 300;
  auto raised = RenderPose(s, pose, options);
  ASSERT_TRUE(raised.has_value()) << raised.error().ToString();
  const auto models = Models(s, pose);
  const auto rest_models = Models(s, Pose::Rest(s));
  const Vec3 hand = models[static_cast<size_t>(wrist)].translation_m;
  ASSERT_GT(hand.x(), rest_models[static_cast<size_t>(wrist)].translation_m.x() + 0.3);
  const auto [x, y] = Pixel(raised->camera, hand);
  EXPECT_TRUE(Near(raised->image.At(x, y), Expected(options.style.left)));
  // Where the hanging wrist was, there is background now.
  const auto [ox, oy] =
      Pixel(raised->camera, rest_models[static_cast<size_t>(wrist)].translation_m);
  EXPECT_TRUE(Near(raised->image.At(ox, oy), Expected(options.style.background), 1));
  // From the side, the raised arm points at the eye: the wrist hides
  // behind nothing and shows at the shoulder's height.
  options.view = View::kSide;
  auto side = RenderPose(s, pose, options);
  ASSERT_TRUE(side.has_value());
  const auto [sx, sy] = Pixel(side->camera, hand);
  EXPECT_TRUE(Near(side->image.At(sx, sy), Expected(options.style.left)));
}

TEST(RenderPose, TopViewLooksDownWithTheFigureFrontAtTheBottom) {
  const Skeleton s = DefaultHumanoid();
  Pose pose = Pose::Rest(s);
  // Reach the left arm forward (+Z): about -X turns the hanging arm to +Z.
  const int shoulder = *s.FindJoint("l_shoulder");
  pose.local_rotations[static_cast<size_t>(shoulder)] =
      Quat(Eigen::AngleAxisd(-0.5 * std::numbers::pi, Vec3::UnitX())) *
      pose.local_rotations[static_cast<size_t>(shoulder)];
  RenderOptions options;
  options.view = View::kTop;
  options.width = 300;
  options.height = 300;
  auto top = RenderPose(s, pose, options);
  ASSERT_TRUE(top.has_value()) << top.error().ToString();
  const auto models = Models(s, pose);
  const Vec3 wrist = models[static_cast<size_t>(*s.FindJoint("l_wrist"))].translation_m;
  const Vec3 head = models[static_cast<size_t>(*s.FindJoint("head"))].translation_m;
  ASSERT_GT(wrist.z(), head.z() + 0.3);
  const auto [wx, wy] = Pixel(top->camera, wrist);
  const auto [hx, hy] = Pixel(top->camera, head);
  EXPECT_GT(wy, hy);  // forward is down the image
  EXPECT_TRUE(Near(top->image.At(wx, wy), Expected(options.style.left)));
  EXPECT_TRUE(Near(top->image.At(hx, hy), Expected(options.style.centre)));
}

TEST(RenderPose, RejectsAPoseOfAnotherSkeletonAndBadSizes) {
  const Skeleton s = DefaultHumanoid();
  Pose pose;
  pose.local_rotations.resize(3, Quat::Identity());
  auto r = RenderPose(s, pose, RenderOptions{});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  RenderOptions huge;
  huge.width = OsMesaContext::kMaxSide + 1;
  auto h = RenderPose(s, Pose::Rest(s), huge);
  ASSERT_FALSE(h.has_value());
  EXPECT_NE(h.error().message.find("8192"), std::string::npos) << h.error().message;
}

// The reviewed reference: tests/data/render/default_humanoid_front.png, the
// rest pose from the front at 320 x 240, made by this renderer and looked at
// (PB_UPDATE_RENDER_REFERENCES=1 rewrites it; review the new image before
// committing it). Another Mesa may round edges differently: a pixel may
// differ by a little anywhere and by more on 1 % of the pixels (the
// silhouettes), never more.
TEST(RenderPose, MatchesTheReviewedReferenceImage) {
  const Skeleton s = DefaultHumanoid();
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  auto r = RenderPose(s, Pose::Rest(s), options);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  const std::string reference = testing::SourcePath("tests/data/render/default_humanoid_front.png");
  if (const char* update = std::getenv("PB_UPDATE_RENDER_REFERENCES"); update && *update == '1') {
    ASSERT_TRUE(SavePng(reference, r->image).has_value());
    GTEST_SKIP() << "rewrote " << reference << ": review it before committing";
  }
  auto want = LoadPng(reference);
  ASSERT_TRUE(want.has_value()) << want.error().ToString();
  auto d = CompareImages(r->image, *want, 8);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  EXPECT_LE(d->share_over_tolerance, 0.01)
      << "max channel difference " << d->max_channel_difference;
}

}  // namespace
}  // namespace pb::gui
