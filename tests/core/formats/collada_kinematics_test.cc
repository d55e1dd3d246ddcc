// tests/core/formats/collada_kinematics_test.cc: skeletons, limits and
// chains from COLLADA 1.5 kinematics models (core/formats/collada_reader.h).
//
// The real files are OpenRAVE's PUMA arm and the Khronos conformance
// files in ../shared/data/collada; the expected frames are worked out here
// from the transforms the files write, with Eigen, not read back from the
// reader.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <string>

#include "core/formats/collada_reader.h"
#include "core/formats/collada_writer.h"
#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/kinematics/ik_solver.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/collada_schema.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

#include <Eigen/Geometry>

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// A COLLADA 1.5 document with `libraries` and no visual scene.
std::string Doc15(const std::string& libraries, const std::string& scene = "",
                  const std::string& unit = "1") {
  return "<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"http://www.collada.org/2008/03/"
         "COLLADASchema\" version=\"1.5.0\">\n<asset><unit meter=\"" +
         unit + "\"/><up_axis>Y_UP</up_axis></asset>\n" + libraries + "\n" + scene +
         "</COLLADA>\n";
}

// One model "m" with revolute joint "r" (axis z, `limits`) attached at
// x = 1 below the root link.
std::string OneHinge(const std::string& limits, const std::string& more_links = "") {
  return Doc15(
      "<library_joints><joint id=\"rj\" name=\"elbow\"><revolute sid=\"ax\"><axis>0 0 1</axis>" +
      limits +
      "</revolute></joint></library_joints>\n"
      "<library_kinematics_models><kinematics_model id=\"m\"><technique_common>\n"
      "<instance_joint url=\"#rj\" sid=\"r\"/>\n"
      "<link sid=\"base\"><attachment_full joint=\"m/r\"><translate>1 0 0</translate>"
      "<link sid=\"arm\"><translate>0 2 0</translate></link></attachment_full>" +
      more_links + "</link>\n</technique_common></kinematics_model></library_kinematics_models>");
}

Result<ColladaSkeleton> Read(const std::string& doc, const ColladaReadOptions& options = {}) {
  return ReadColladaSkeleton(doc, "kin.dae", options);
}

const ColladaJoint* Find(const ColladaSkeleton& s, const std::string& name) {
  for (const ColladaJoint& j : s.joints) {
    if (j.name == name) return &j;
  }
  ADD_FAILURE() << "no joint " << name;
  return nullptr;
}

const RawJoint* FindRaw(const std::vector<RawJoint>& joints, const std::string& name) {
  for (const RawJoint& j : joints) {
    if (j.name == name) return &j;
    if (const RawJoint* c = FindRaw(j.children, name)) return c;
  }
  return nullptr;
}

bool HasNote(const ColladaSkeleton& s, const std::string& part) {
  for (const std::string& n : s.notes) {
    if (n.find(part) != std::string::npos) return true;
  }
  return false;
}

// World positions of the rest pose through our FK, by joint name.
Pose Rest(const Skeleton& s) {
  Pose rest = Pose::Rest(s);
  rest.root_translation_m = s.rest_locals()[0].translation_m;
  return rest;
}

std::map<std::string, Vec3> RestPositions(const Skeleton& s) {
  std::vector<Transform> models(static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(LocalToModel(s, Rest(s), models));
  std::map<std::string, Vec3> out;
  for (int j = 0; j < s.num_joints(); ++j) out[s.name(j)] = models[static_cast<size_t>(j)].translation_m;
  return out;
}

TEST(ColladaKinematicsTest, AttachmentsBecomeJointsWithHingeLimits) {
  const auto r = Read(OneHinge("<limits><min>-30</min><max>60</max></limits>"));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_EQ(r->source, ColladaSkeletonSource::kKinematicsModels);
  ASSERT_EQ(r->joints.size(), 2u);
  EXPECT_EQ(r->joints[0].name, "base");
  EXPECT_EQ(r->joints[1].name, "elbow");
  EXPECT_EQ(r->joints[1].parent, 0);
  EXPECT_VEC3_NEAR(r->joints[1].model_position_m, Vec3(1, 0, 0), 1e-12);
  const RawJoint* elbow = FindRaw(r->skeleton.roots, "elbow");
  ASSERT_NE(elbow, nullptr);
  EXPECT_EQ(elbow->limit.type, JointType::kHinge);
  EXPECT_VEC3_NEAR(elbow->limit.hinge_axis, Vec3::UnitZ(), 1e-15);
  EXPECT_NEAR(elbow->limit.min_rad, -30 * kDeg, 1e-15);
  EXPECT_NEAR(elbow->limit.max_rad, 60 * kDeg, 1e-15);
  ASSERT_EQ(r->kinematic_axes.size(), 1u);
  const ColladaKinematicAxis& axis = r->kinematic_axes[0];
  EXPECT_EQ(axis.model_id, "m");
  EXPECT_EQ(axis.joint_sid, "r");
  EXPECT_EQ(axis.joint_id, "rj");
  EXPECT_EQ(axis.axis_sid, "ax");
  EXPECT_EQ(axis.type, ColladaAxisType::kRevolute);
  EXPECT_EQ(axis.min, -30.0);
  EXPECT_EQ(axis.max, 60.0);
  EXPECT_EQ(axis.joint, 1);
  // One chain from the root link to the leaf; the leaf link's translation
  // (after the joint's motion) is the end effector.
  ASSERT_EQ(r->skeleton.chains.size(), 1u);
  EXPECT_EQ(r->skeleton.chains[0].name, "base");
  EXPECT_EQ(r->skeleton.chains[0].root, "elbow");
  EXPECT_EQ(r->skeleton.chains[0].tip, "elbow");
  EXPECT_VEC3_NEAR(r->skeleton.chains[0].effector_offset_m, Vec3(0, 2, 0), 1e-15);

  // The limit works: IK cannot bend the elbow past 60 degrees.
  auto s = BuildSkeleton(r->skeleton);
  ASSERT_TRUE(s.has_value()) << s.error().ToString();
  ASSERT_NE(s->FindChain("base"), nullptr);
  auto ccd = MakeIkSolver("ccd");
  ASSERT_TRUE(ccd.has_value());
  IkTarget target;
  target.chain = "base";
  target.position_m = Vec3(1, 0, 0) + 2.0 * Vec3(-std::sin(90 * kDeg), std::cos(90 * kDeg), 0);
  const auto solved = (*ccd)->Solve(*s, Rest(*s), {&target, 1}, IkOptions{});
  ASSERT_TRUE(solved.has_value()) << solved.error().ToString();
  const Quat& q = solved->pose.local_rotations[1];
  EXPECT_NEAR(2.0 * std::atan2(q.z(), q.w()), 60 * kDeg, 1e-6);
}

TEST(ColladaKinematicsTest, RangesAreShiftedByWholeTurnsOrCut) {
  {
    const auto r = Read(OneHinge("<limits><min>200</min><max>300</max></limits>"));
    ASSERT_TRUE(r.has_value()) << r.error().ToString();
    const RawJoint* j = FindRaw(r->skeleton.roots, "elbow");
    EXPECT_NEAR(j->limit.min_rad, -160 * kDeg, 1e-12);
    EXPECT_NEAR(j->limit.max_rad, -60 * kDeg, 1e-12);
    EXPECT_EQ(r->kinematic_axes[0].min, 200.0);  // as written
  }
  {
    // OpenRAVE's PUMA joint 2: -40..240 degrees is more than 180 from 0.
    const auto r = Read(OneHinge("<limits><min>-40</min><max>240</max></limits>"));
    ASSERT_TRUE(r.has_value());
    const RawJoint* j = FindRaw(r->skeleton.roots, "elbow");
    EXPECT_NEAR(j->limit.min_rad, -40 * kDeg, 1e-12);
    EXPECT_NEAR(j->limit.max_rad, kPi, 1e-12);
    EXPECT_TRUE(HasNote(*r, "is kept as -40..180")) << r->notes.front();
  }
  for (const char* free : {"", "<limits><min>-30</min></limits>",
                           "<limits><min>-180</min><max>180</max></limits>"}) {
    SCOPED_TRACE(free);
    const auto r = Read(OneHinge(free));
    ASSERT_TRUE(r.has_value());
    const RawJoint* j = FindRaw(r->skeleton.roots, "elbow");
    EXPECT_EQ(j->limit.type, JointType::kHinge);
    EXPECT_NEAR(j->limit.min_rad, -kPi, 1e-15);
    EXPECT_NEAR(j->limit.max_rad, kPi, 1e-15);
  }
}

TEST(ColladaKinematicsTest, BadKinematicsGetLocatedErrors) {
  struct Case {
    std::string doc;
    ErrorCode code;
    const char* message;
  };
  const Case cases[] = {
      {OneHinge("<limits><min>10</min><max>-10</max></limits>"), ErrorCode::kParse,
       "<min> is above <max>"},
      {OneHinge("<limits><min>ten</min></limits>"), ErrorCode::kParse, "not a finite number"},
      {OneHinge("", "<attachment_full joint=\"m/nope\"><link/></attachment_full>"),
       ErrorCode::kParse, "names no joint of kinematics model 'm'"},
      {OneHinge("", "<attachment_full joint=\"m/r\"><scale>2 2 2</scale><link/></attachment_full>"),
       ErrorCode::kParse, "not rigid"},
      {Doc15("<library_joints><joint id=\"rj\"><revolute sid=\"a\"><axis>0 0 0</axis></revolute>"
             "</joint></library_joints><library_kinematics_models><kinematics_model id=\"m\">"
             "<technique_common><instance_joint url=\"#rj\" sid=\"r\"/><link><attachment_full "
             "joint=\"m/r\"/></link></technique_common></kinematics_model>"
             "</library_kinematics_models>"),
       ErrorCode::kParse, "<axis> is zero"},
      {Doc15("<library_kinematics_models><kinematics_model id=\"m\"><technique_common>"
             "<instance_joint url=\"#missing\" sid=\"r\"/><link/></technique_common>"
             "</kinematics_model></library_kinematics_models>"),
       ErrorCode::kParse, "names no <joint>"},
      {Doc15("<library_kinematics_models><kinematics_model id=\"m\"/></library_kinematics_models>"),
       ErrorCode::kParse, "has no <technique_common>"},
      {Doc15("<library_articulated_systems><articulated_system id=\"a\"><motion>"
             "<instance_articulated_system url=\"#a\"/></motion></articulated_system>"
             "</library_articulated_systems><library_kinematics_models><kinematics_model "
             "id=\"m\"><technique_common><link/></technique_common></kinematics_model>"
             "</library_kinematics_models><library_kinematics_scenes><kinematics_scene id=\"ks\">"
             "<instance_articulated_system url=\"#a\"/></kinematics_scene>"
             "</library_kinematics_scenes>",
             "<scene><instance_kinematics_scene url=\"#ks\"/></scene>"),
       ErrorCode::kParse, "(a cycle)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.message);
    const auto r = Read(c.doc);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, c.code) << r.error().ToString();
    EXPECT_NE(r.error().message.find(c.message), std::string::npos) << r.error().ToString();
    EXPECT_EQ(r.error().file, "kin.dae");
    EXPECT_GT(r.error().line, 1) << r.error().ToString();
  }
}

TEST(ColladaKinematicsTest, SourceAndRootOptions) {
  ColladaReadOptions kin;
  kin.source = ColladaSkeletonSource::kKinematicsModels;
  // A visual-scene skeleton asked for its kinematics models.
  const std::string visual =
      "<?xml version=\"1.0\"?><COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" "
      "version=\"1.4.1\"><asset/><library_visual_scenes><visual_scene id=\"S\"><node id=\"a\" "
      "type=\"JOINT\"/></visual_scene></library_visual_scenes><scene><instance_visual_scene "
      "url=\"#S\"/></scene></COLLADA>";
  const auto none = Read(visual, kin);
  ASSERT_FALSE(none.has_value());
  EXPECT_EQ(none.error().code, ErrorCode::kNotFound);
  EXPECT_NE(none.error().message.find("no <kinematics_model>"), std::string::npos);
  // A kinematics document asked for its visual scene.
  ColladaReadOptions vis;
  vis.source = ColladaSkeletonSource::kVisualScene;
  const auto visual_only = Read(OneHinge(""), vis);
  ASSERT_FALSE(visual_only.has_value());
  EXPECT_EQ(visual_only.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(visual_only.error().message.find("no <visual_scene>"), std::string::npos)
      << visual_only.error().ToString();
  // Root chooses a model by id, or names the ones there are.
  ColladaReadOptions root;
  root.root = "m";
  EXPECT_TRUE(Read(OneHinge(""), root).has_value());
  root.root = "other";
  const auto wrong = Read(OneHinge(""), root);
  ASSERT_FALSE(wrong.has_value());
  EXPECT_EQ(wrong.error().code, ErrorCode::kNotFound);
  EXPECT_NE(wrong.error().message.find("(models: m)"), std::string::npos)
      << wrong.error().ToString();
}

TEST(ColladaKinematicsTest, HostileStructuresStayCheap) {
  // Sixteen levels of articulated systems, each instancing the next ten
  // times: each system is expanded once, not once per path (10^15).
  std::string systems;
  for (int i = 1; i <= 16; ++i) {
    systems += "<articulated_system id=\"a" + std::to_string(i) + "\">";
    if (i < 16) {
      systems += "<motion>";
      for (int k = 0; k < 10; ++k) {
        systems += "<instance_articulated_system url=\"#a" + std::to_string(i + 1) + "\"/>";
      }
      systems += "</motion>";
    } else {
      systems += "<kinematics><instance_kinematics_model url=\"#m\"/></kinematics>";
    }
    systems += "</articulated_system>";
  }
  const std::string diamond =
      Doc15("<library_articulated_systems>" + systems +
                "</library_articulated_systems><library_kinematics_models><kinematics_model "
                "id=\"m\"><technique_common><link sid=\"base\"/></technique_common>"
                "</kinematics_model></library_kinematics_models><library_kinematics_scenes>"
                "<kinematics_scene id=\"ks\"><instance_articulated_system url=\"#a1\"/>"
                "</kinematics_scene></library_kinematics_scenes>",
            "<scene><instance_kinematics_scene url=\"#ks\"/></scene>");
  const auto r = Read(diamond);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_EQ(r->joints.size(), 1u);
  // Thousands of attachments of one joint: unique names, one pass.
  std::string many;
  for (int k = 0; k < 3000; ++k) many += "<attachment_full joint=\"m/r\"><link/></attachment_full>";
  const auto named = Read(OneHinge("", many));
  ASSERT_TRUE(named.has_value()) << named.error().ToString();
  ASSERT_EQ(named->joints.size(), 3002u);
  EXPECT_EQ(named->joints.back().name, "elbow_3001");
  EXPECT_TRUE(BuildSkeleton(named->skeleton).has_value());
  // Bounds far past any joint are refused, not wrapped into nonsense.
  const auto huge = Read(OneHinge("<limits><min>7e298</min><max>7e298</max></limits>"));
  ASSERT_FALSE(huge.has_value());
  EXPECT_NE(huge.error().message.find("lies beyond"), std::string::npos) << huge.error().ToString();
  // A model with no name, id or sid anywhere still names its root.
  const auto nameless = Read(Doc15("<library_kinematics_models><kinematics_model>"
                                   "<technique_common><link/></technique_common>"
                                   "</kinematics_model></library_kinematics_models>"));
  ASSERT_TRUE(nameless.has_value()) << nameless.error().ToString();
  EXPECT_EQ(nameless->joints[0].name, "link0");
  EXPECT_TRUE(BuildSkeleton(nameless->skeleton).has_value());
}

TEST(ColladaKinematicsTest, ChainsNameLinksOfTheModelsRead) {
  // An articulated system whose frames name model "other" (not read: the
  // root option picks "m"), with a link sid that "m" has too.
  const std::string two = Doc15(
      "<library_joints><joint id=\"rj\"><revolute sid=\"ax\"><axis>0 0 1</axis></revolute>"
      "</joint></library_joints><library_kinematics_models>"
      "<kinematics_model id=\"m\"><technique_common><instance_joint url=\"#rj\" sid=\"r\"/>"
      "<link sid=\"base\"><attachment_full joint=\"m/r\"><link sid=\"tip\"/>"
      "</attachment_full></link></technique_common></kinematics_model>"
      "<kinematics_model id=\"other\"><technique_common><instance_joint url=\"#rj\" sid=\"r\"/>"
      "<link sid=\"base\"><attachment_full joint=\"other/r\"><translate>0 5 0</translate>"
      "<link sid=\"tip\"/></attachment_full></link></technique_common></kinematics_model>"
      "</library_kinematics_models><library_articulated_systems><articulated_system "
      "id=\"arm\"><kinematics><instance_kinematics_model url=\"#other\"/><technique_common>"
      "<frame_origin link=\"other/base\"/><frame_tip link=\"other/tip\"/>"
      "</technique_common></kinematics></articulated_system></library_articulated_systems>");
  ColladaReadOptions only_m;
  only_m.root = "m";
  const auto r = Read(two, only_m);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_EQ(r->joints.size(), 2u);
  EXPECT_TRUE(r->skeleton.chains.empty());
  EXPECT_TRUE(HasNote(*r, "chain 'arm': link \"other/base\" is no link of the models read"))
      << ::testing::PrintToString(r->notes);
  // Both models read: the chain is "other"'s, the joint 5 up.
  const auto both = Read(two);
  ASSERT_TRUE(both.has_value());
  ASSERT_EQ(both->skeleton.chains.size(), 1u);
  EXPECT_EQ(both->skeleton.chains[0].root, "r_2");
  // The root option also picks one root link by sid.
  ColladaReadOptions by_link;
  by_link.root = "base";
  by_link.source = ColladaSkeletonSource::kKinematicsModels;
  const auto links = Read(two, by_link);
  ASSERT_TRUE(links.has_value());
  EXPECT_EQ(links->roots.size(), 2u);  // both models' root links are "base"
}

TEST(ColladaKinematicsTest, LinkTransformsFollowTheJointsMotion) {
  // The leaf link is translated by (0 2 0) after the elbow's motion; a
  // second joint below it sits there, so turning the elbow moves it.
  const std::string doc = Doc15(
      "<library_joints><joint id=\"rj\"><revolute sid=\"ax\"><axis>0 0 1</axis></revolute>"
      "</joint></library_joints><library_kinematics_models><kinematics_model id=\"m\">"
      "<technique_common><instance_joint url=\"#rj\" sid=\"r1\"/><instance_joint url=\"#rj\" "
      "sid=\"r2\"/><link sid=\"base\"><attachment_full joint=\"m/r1\"><translate>1 0 0</translate>"
      "<link sid=\"upper\"><translate>0 2 0</translate><attachment_full joint=\"m/r2\">"
      "<translate>0 1 0</translate><link sid=\"lower\"/></attachment_full></link>"
      "</attachment_full></link></technique_common></kinematics_model>"
      "</library_kinematics_models>",
      "", "0.5");
  const auto r = Read(doc);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  ASSERT_EQ(r->joints.size(), 3u);
  // Half-metre units.
  EXPECT_VEC3_NEAR(Find(*r, "r1")->model_position_m, Vec3(0.5, 0, 0), 1e-15);
  EXPECT_VEC3_NEAR(Find(*r, "r2")->model_position_m, Vec3(0.5, 1.5, 0), 1e-15);
  auto s = BuildSkeleton(r->skeleton);
  ASSERT_TRUE(s.has_value());
  Pose pose = Rest(*s);
  pose.local_rotations[1] = Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));
  std::vector<Transform> models(3);
  ASSERT_TRUE(LocalToModel(*s, pose, models));
  EXPECT_VEC3_NEAR(models[2].translation_m, Vec3(0.5 - 1.5, 0, 0), 1e-12);
}

// ../shared/data ------------------------------------------------------------

TEST(ColladaKinematicsConformanceTest, PumaArm) {
  PB_REQUIRE_SHARED_DATA("collada/openrave/pumaarm.dae");
  const auto r = LoadColladaSkeleton(testing::SharedDataPath("collada/openrave/pumaarm.dae"));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_EQ(r->source, ColladaSkeletonSource::kKinematicsModels);
  ASSERT_EQ(r->joints.size(), 7u);
  const char* names[] = {"Base", "J0", "J1", "J2", "J3", "J4", "J5"};
  for (size_t j = 0; j < 7; ++j) EXPECT_EQ(r->joints[j].name, names[j]);
  // The file's limits, in degrees: J0 -160..160, J1 -223..43 (cut at
  // -180), J2 -40..240 (cut at 180), J3 -130..180, J4 -100..100, J5 free.
  const double lo[] = {-160, -180, -40, -130, -100, -180};
  const double hi[] = {160, 43, 180, 180, 100, 180};
  for (int k = 0; k < 6; ++k) {
    SCOPED_TRACE(k);
    const RawJoint* j = FindRaw(r->skeleton.roots, "J" + std::to_string(k));
    ASSERT_NE(j, nullptr);
    EXPECT_EQ(j->limit.type, JointType::kHinge);
    EXPECT_VEC3_NEAR(j->limit.hinge_axis, Vec3::UnitZ(), 1e-15);
    EXPECT_NEAR(j->limit.min_rad, lo[k] * kDeg, 1e-12);
    EXPECT_NEAR(j->limit.max_rad, hi[k] * kDeg, 1e-12);
  }
  // The manipulator OpenRAVE writes as an extra is the chain.
  ASSERT_EQ(r->skeleton.chains.size(), 1u);
  const RawChain& arm = r->skeleton.chains[0];
  EXPECT_EQ(arm.name, "arm_nogripper");
  EXPECT_EQ(arm.root, "J0");
  EXPECT_EQ(arm.tip, "J5");
  EXPECT_VEC3_NEAR(arm.effector_offset_m, Vec3(0, 0, 0.094), 1e-15);
  // Frames worked out from the file's attachments (Z_UP, so z becomes y):
  // J0 at z 1.371; J1 0.2435 along y from it, turned -90 about x; J2
  // 0.4318 along x and -0.0934 along y of J1's link, which turns back +90.
  const Eigen::Matrix4d z_up_to_y_up = r->document_to_model;
  auto T = [](double x, double y, double z) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topRightCorner<3, 1>() = Vec3(x, y, z);
    return m;
  };
  auto Rx = [](double deg) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(deg * kDeg, Vec3::UnitX()).toRotationMatrix();
    return m;
  };
  auto Position = [](const Eigen::Matrix4d& m) -> Vec3 { return m.topRightCorner<3, 1>(); };
  const Eigen::Matrix4d j0 = T(0, 0, 1.371);
  const Eigen::Matrix4d j1 = j0 * T(0, 0.2435, 0) * Rx(-90);
  const Eigen::Matrix4d j2 = j1 * Rx(90) * T(0.4318, -0.0934, 0) * Rx(-90);
  EXPECT_VEC3_NEAR(Find(*r, "J0")->model_position_m,
                   Position(z_up_to_y_up * j0), 1e-12);
  EXPECT_VEC3_NEAR(Find(*r, "J1")->model_position_m,
                   Position(z_up_to_y_up * j1), 1e-12);
  EXPECT_VEC3_NEAR(Find(*r, "J2")->model_position_m,
                   Position(z_up_to_y_up * j2), 1e-12);
  // And the built skeleton's FK at rest puts every joint there.
  auto s = BuildSkeleton(r->skeleton);
  ASSERT_TRUE(s.has_value()) << s.error().ToString();
  const auto fk = RestPositions(*s);
  for (const ColladaJoint& j : r->joints) EXPECT_VEC3_NEAR(fk.at(j.name), j.model_position_m, 1e-12);
  EXPECT_EQ(s->FindChain("arm_nogripper")->joints.size(), 6u);
}

TEST(ColladaKinematicsConformanceTest, KhronosGripper) {
  // kin15_link_rotate_translate: the root link is turned 45 degrees about y
  // and raised 2 mm; the prismatic j1 sits 525 mm along its x, the two
  // revolute fingers j2 and j3 another 525 mm on (j3 flipped about x).
  PB_REQUIRE_SHARED_DATA("collada/cts/kin15_link_rotate_translate.dae");
  const auto r = LoadColladaSkeleton(
      testing::SharedDataPath("collada/cts/kin15_link_rotate_translate.dae"));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  ASSERT_EQ(r->joints.size(), 4u);
  EXPECT_EQ(r->joints[0].name, "KIN_GREIFER");
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(45 * kDeg, Vec3::UnitY()).toRotationMatrix();
  const Vec3 root = ry * Vec3(0, 0.002, 0);
  EXPECT_VEC3_NEAR(r->joints[0].model_position_m, root, 1e-15);
  EXPECT_VEC3_NEAR(Find(*r, "j1")->model_position_m, root + ry * Vec3(0.525, 0, 0), 1e-15);
  EXPECT_VEC3_NEAR(Find(*r, "j2")->model_position_m, root + ry * Vec3(1.05, 0, 0), 1e-15);
  EXPECT_VEC3_NEAR(Find(*r, "j3")->model_position_m, root + ry * Vec3(1.05, 0, 0), 1e-15);
  // j1 is prismatic: locked, with a note; j2 and j3 turn -15..15 degrees.
  const RawJoint* j1 = FindRaw(r->skeleton.roots, "j1");
  EXPECT_EQ(j1->limit.type, JointType::kHinge);
  EXPECT_EQ(j1->limit.min_rad, 0.0);
  EXPECT_EQ(j1->limit.max_rad, 0.0);
  EXPECT_TRUE(HasNote(*r, "\"j1\" is prismatic"));
  EXPECT_NEAR(r->kinematic_axes[0].max.value(), 0.0, 0.0);
  EXPECT_NEAR(r->kinematic_axes[0].min.value(), -500.0, 0.0);
  for (const char* finger : {"j2", "j3"}) {
    const RawJoint* j = FindRaw(r->skeleton.roots, finger);
    EXPECT_NEAR(j->limit.min_rad, -15 * kDeg, 1e-15);
    EXPECT_NEAR(j->limit.max_rad, 15 * kDeg, 1e-15);
  }
  // Two leaves: a chain to each.
  ASSERT_EQ(r->skeleton.chains.size(), 2u);
  EXPECT_EQ(r->skeleton.chains[0].name, "KIN_GREIFER/j2");
  EXPECT_EQ(r->skeleton.chains[0].root, "j1");
  EXPECT_EQ(r->skeleton.chains[1].tip, "j3");
  EXPECT_TRUE(BuildSkeleton(r->skeleton).has_value());
}

TEST(ColladaKinematicsConformanceTest, CompoundJointsGiveOneJointPerAxis) {
  for (const char* file : {"cts/kin15_library_joints_compound.dae",
                           "cts/kin15_library_joints_revolute_limit.dae",
                           "cts/kin15_kmodel_prismatic_limit.dae"}) {
    SCOPED_TRACE(file);
    PB_REQUIRE_SHARED_DATA(std::string("collada/") + file);
    const auto r = LoadColladaSkeleton(testing::SharedDataPath(std::string("collada/") + file));
    ASSERT_TRUE(r.has_value()) << r.error().ToString();
    const bool prismatic = std::string(file).find("prismatic") != std::string::npos;
    const std::string j = prismatic ? "j1" : "j2";
    // Three axes at one place, each the child of the one before.
    const ColladaJoint* a1 = Find(*r, j + ".axis1");
    const ColladaJoint* a2 = Find(*r, j + ".axis2");
    const ColladaJoint* a3 = Find(*r, j + ".axis3");
    ASSERT_TRUE(a1 && a2 && a3);
    EXPECT_EQ(r->joints[static_cast<size_t>(a3->parent)].name, j + ".axis2");
    EXPECT_EQ(r->joints[static_cast<size_t>(a2->parent)].name, j + ".axis1");
    EXPECT_VEC3_NEAR(a1->model_position_m, Vec3(0.525, 0, 0), 1e-15);
    EXPECT_VEC3_NEAR(a3->model_position_m, Vec3(0.525, 0, 0), 1e-15);
    const RawJoint* r2 = FindRaw(r->skeleton.roots, j + ".axis2");
    EXPECT_VEC3_NEAR(r2->limit.hinge_axis, Vec3::UnitY(), 1e-15);
    if (prismatic) {
      EXPECT_EQ(r2->limit.max_rad, 0.0);
    } else if (std::string(file).find("revolute_limit") != std::string::npos) {
      // axis1 -15..15; axis2 and axis3 give one bound each: free.
      EXPECT_NEAR(FindRaw(r->skeleton.roots, "j2.axis1")->limit.max_rad, 15 * kDeg, 1e-15);
      EXPECT_NEAR(r2->limit.max_rad, kPi, 1e-15);
      EXPECT_TRUE(HasNote(*r, "one bound only"));
    }
    EXPECT_TRUE(BuildSkeleton(r->skeleton).has_value());
  }
}

// COLLADA 1.5 export: chains and limits out and back -------------------------

void ExpectSameLimit(const JointLimit& a, const JointLimit& b, const std::string& joint) {
  SCOPED_TRACE(joint);
  ASSERT_EQ(a.type, b.type);
  if (a.type == JointType::kHinge) {
    EXPECT_VEC3_NEAR(a.hinge_axis, b.hinge_axis, 1e-12);
    EXPECT_NEAR(a.min_rad, b.min_rad, 1e-12);
    EXPECT_NEAR(a.max_rad, b.max_rad, 1e-12);
  } else if (a.type == JointType::kBall) {
    EXPECT_VEC3_NEAR(a.twist_axis, b.twist_axis, 1e-12);
    EXPECT_VEC3_NEAR(a.swing_axis_a, b.swing_axis_a, 1e-12);
    EXPECT_NEAR(a.swing_a_neg_rad, b.swing_a_neg_rad, 1e-12);
    EXPECT_NEAR(a.swing_a_pos_rad, b.swing_a_pos_rad, 1e-12);
    EXPECT_NEAR(a.swing_b_neg_rad, b.swing_b_neg_rad, 1e-12);
    EXPECT_NEAR(a.swing_b_pos_rad, b.swing_b_pos_rad, 1e-12);
    EXPECT_NEAR(a.twist_min_rad, b.twist_min_rad, 1e-12);
    EXPECT_NEAR(a.twist_max_rad, b.twist_max_rad, 1e-12);
  }
}

// The skeleton `read` gives equals `original`: joints, places, limits,
// chains.
void ExpectSameSkeleton(const Skeleton& original, const ColladaSkeleton& read) {
  auto back = BuildSkeleton(read.skeleton);
  ASSERT_TRUE(back.has_value()) << back.error().ToString();
  ASSERT_EQ(back->num_joints(), original.num_joints());
  const auto fk_a = RestPositions(original);
  const auto fk_b = RestPositions(*back);
  for (int j = 0; j < original.num_joints(); ++j) {
    const auto u = static_cast<size_t>(j);
    ASSERT_EQ(back->name(j), original.name(j));
    EXPECT_EQ(back->parents()[u], original.parents()[u]);
    EXPECT_VEC3_NEAR(fk_a.at(original.name(j)), fk_b.at(original.name(j)), 1e-12);
    if (original.parents()[u] != Skeleton::kNoParent) {
      ExpectSameLimit(original.limits()[u], back->limits()[u], original.name(j));
    }
  }
  ASSERT_EQ(back->chains().size(), original.chains().size());
  for (size_t c = 0; c < original.chains().size(); ++c) {
    const Chain& a = original.chains()[c];
    const Chain& b = back->chains()[c];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.joints, b.joints) << a.name;
    EXPECT_VEC3_NEAR(a.effector_offset_m, b.effector_offset_m, 1e-12);
  }
}

KeyPoseTrack TwoKeys(const Skeleton& s) {
  KeyPoseTrack track;
  for (int k = 0; k < 2; ++k) {
    KeyPose key;
    key.time_s = k;
    key.frame = 25 * k;
    key.pose = Pose::Rest(s);
    key.pose.local_rotations[static_cast<size_t>(*s.FindJoint("l_elbow"))] =
        Quat(Eigen::AngleAxisd(0.5 * k, Vec3::UnitX()));
    EXPECT_TRUE(track.Insert(s, key).has_value());
  }
  return track;
}

std::string Export15(const Skeleton& s) {
  ColladaExportOptions options;
  options.version = ColladaVersion::k150;
  auto text = WriteColladaAnimation(s, TwoKeys(s), options);
  EXPECT_TRUE(text.has_value()) << text.error().ToString();
  return text ? *text : "";
}

TEST(ColladaKinematicsExportTest, ChainsAndLimitsComeBack) {
  const Skeleton humanoid = DefaultHumanoid();
  // The humanoid has hinge, ball and free joints; all come back exactly.
  bool hinge = false, ball = false;
  for (const JointLimit& l : humanoid.limits()) {
    hinge |= l.type == JointType::kHinge;
    ball |= l.type == JointType::kBall;
  }
  ASSERT_TRUE(hinge && ball);
  const std::string text = Export15(humanoid);
  EXPECT_NE(text.find("version=\"1.5.0\""), std::string::npos);
  // Read as usual, the visual scene's joints take the model's limits and
  // chains.
  const auto visual = ReadColladaSkeleton(text, "h15.dae");
  ASSERT_TRUE(visual.has_value()) << visual.error().ToString();
  EXPECT_EQ(visual->source, ColladaSkeletonSource::kVisualScene);
  EXPECT_TRUE(HasNote(*visual, "mirrors the visual scene"));
  ExpectSameSkeleton(humanoid, *visual);
  // Read from the kinematics model alone, the same skeleton.
  ColladaReadOptions kin;
  kin.source = ColladaSkeletonSource::kKinematicsModels;
  const auto model = ReadColladaSkeleton(text, "h15.dae", kin);
  ASSERT_TRUE(model.has_value()) << model.error().ToString();
  ExpectSameSkeleton(humanoid, *model);
  // The 1.4.1 export has neither.
  const auto plain = ReadColladaSkeleton(*WriteColladaAnimation(humanoid, TwoKeys(humanoid), {}),
                                         "h14.dae");
  ASSERT_TRUE(plain.has_value());
  EXPECT_TRUE(plain->skeleton.chains.empty());
}

TEST(ColladaKinematicsExportTest, AModelThatDoesNotMirrorTheSceneIsLeftAside) {
  const Skeleton humanoid = DefaultHumanoid();
  std::string text = Export15(humanoid);
  // Move the elbow's attachment: the model no longer mirrors the scene.
  const size_t j = text.find("<attachment_full joint=\"posebridge-kinematics/l_elbow\">");
  ASSERT_NE(j, std::string::npos);
  const size_t open = text.find("<translate>", j) + 11;
  text.replace(open, text.find("</translate>", open) - open, "0.5 0 0");
  const auto r = ReadColladaSkeleton(text, "h15.dae");
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_TRUE(HasNote(*r, "do not mirror")) << ::testing::PrintToString(r->notes);
  EXPECT_TRUE(r->skeleton.chains.empty());
}

TEST(ColladaKinematicsExportTest, TwoSkeletonsOddNamesAndTheMayaFormComeBack) {
  // Two roots; "arm.L" and "arm_L" both become the sid "arm_L" unless sids
  // are allocated; a chain in each skeleton.
  RawSkeleton raw;
  for (const char* root_name : {"a", "b"}) {
    RawJoint root;
    root.name = root_name;
    RawJoint upper;
    upper.name = std::string(root_name) == "a" ? "arm.L" : "arm_L";
    upper.rest_local.translation_m = Vec3(0.2, 0, 0);
    upper.limit = JointLimit::Ball(Vec3::UnitX(), Vec3::UnitY(), 0.3, 0.4, 0.5, 0.6, -0.2, 0.7);
    RawJoint lower;
    lower.name = std::string(root_name) + "_elbow";
    lower.rest_local = Transform{Vec3(0.3, 0, 0), Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ()))};
    lower.limit = JointLimit::Hinge(Vec3::UnitZ(), -0.1, 2.0);
    upper.children.push_back(lower);
    root.children.push_back(upper);
    root.rest_local.translation_m = Vec3(std::string(root_name) == "a" ? 0.0 : 1.0, 1, 0);
    raw.roots.push_back(root);
    raw.chains.push_back({std::string(root_name) + "_arm", upper.name, lower.name,
                          Vec3(0.25, 0, 0)});
  }
  auto s = BuildSkeleton(raw);
  ASSERT_TRUE(s.has_value()) << s.error().ToString();
  for (ColladaTransformForm form :
       {ColladaTransformForm::kMatrix, ColladaTransformForm::kDecomposedRotations}) {
    SCOPED_TRACE(ColladaTransformFormName(form));
    ColladaExportOptions options;
    options.version = ColladaVersion::k150;
    options.transform_form = form;
    KeyPoseTrack track;
    KeyPose key;
    key.pose = Pose::Rest(*s);
    ASSERT_TRUE(track.Insert(*s, key).has_value());
    const auto text = WriteColladaAnimation(*s, track, options);
    ASSERT_TRUE(text.has_value()) << text.error().ToString();
    const auto back = ReadColladaSkeleton(*text, "two.dae");
    ASSERT_TRUE(back.has_value()) << back.error().ToString();
    EXPECT_TRUE(HasNote(*back, "mirrors the visual scene")) << ::testing::PrintToString(back->notes);
    ExpectSameSkeleton(*s, *back);
    // One skeleton of the two: its chain and limits only.
    ColladaReadOptions only_b;
    only_b.root = "b";
    const auto b = ReadColladaSkeleton(*text, "two.dae", only_b);
    ASSERT_TRUE(b.has_value()) << b.error().ToString();
    ASSERT_EQ(b->skeleton.chains.size(), 1u);
    EXPECT_EQ(b->skeleton.chains[0].name, "b_arm");
    EXPECT_EQ(FindRaw(b->skeleton.roots, "b_elbow")->limit.type, JointType::kHinge);
    if (!testing::FindOnPath("xmllint").empty() &&
        std::filesystem::exists(testing::SharedDataPath("collada/schema/catalog.xml"))) {
      const std::string dir = testing::TempDir("collada15-two");
      const std::string path = dir + "/two.dae";
      ASSERT_TRUE(WriteFileAtomic(path, *text).has_value());
      EXPECT_EQ(testing::ColladaSchemaErrors(path, dir + "/two.log", "1.5"), "");
    }
  }
}

TEST(ColladaKinematicsExportTest, AChainFromARootCannotBeWritten) {
  RawSkeleton raw;
  RawJoint root;
  root.name = "root";
  RawJoint arm;
  arm.name = "arm";
  arm.rest_local.translation_m = Vec3(1, 0, 0);
  root.children.push_back(arm);
  raw.roots.push_back(root);
  raw.chains.push_back({"all", "root", "arm", Vec3::Zero()});
  auto s = BuildSkeleton(raw);
  ASSERT_TRUE(s.has_value());
  ColladaExportOptions options;
  options.version = ColladaVersion::k150;
  KeyPoseTrack track;
  KeyPose key;
  key.pose = Pose::Rest(*s);
  ASSERT_TRUE(track.Insert(*s, key).has_value());
  const auto r = WriteColladaAnimation(*s, track, options);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("chain 'all' starts at the root joint 'root'"),
            std::string::npos)
      << r.error().ToString();
}

TEST(ColladaKinematicsExportTest, ExportValidatesAgainstTheSchema) {
  PB_REQUIRE_COLLADA_SCHEMA();
  const std::string dir = testing::TempDir("collada15-schema");
  const std::string path = dir + "/humanoid15.dae";
  ASSERT_TRUE(WriteFileAtomic(path, Export15(DefaultHumanoid())).has_value());
  EXPECT_EQ(testing::ColladaSchemaErrors(path, dir + "/humanoid15.log", "1.5"), "");
  // Guards the guard: the 1.5 document is no 1.4.1 document.
  EXPECT_NE(testing::ColladaSchemaErrors(path, dir + "/as141.log", "1.4.1"), "");
}

}  // namespace
}  // namespace pb
