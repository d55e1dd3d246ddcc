// tests/core/formats/collada_reader_test.cc: COLLADA skeleton import.
//
// Unit tests on small documents written here (every transform element, unit
// and up-axis conversion, instance_node, skins and sid/id resolution, errors
// with positions), a round trip through posebridge's own COLLADA writer, and
// the conformance run over every file in ../shared/data/collada. Expected
// positions are worked out by hand in the comments, never taken from the
// reader.
#include "core/formats/collada_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <random>
#include <string>

#include "cli/common.h"
#include "core/animation/key_pose_track.h"
#include "core/formats/collada_animation.h"
#include "core/formats/collada_writer.h"
#include "core/formats/internal/collada_common.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/collada_files.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A COLLADA 1.4.1 document with `scene_nodes` in its visual scene and
// `libraries` (library_nodes, library_controllers, ...) before it.
std::string Doc(const std::string& scene_nodes, const std::string& libraries = "",
                const std::string& asset = "<unit meter=\"1\"/><up_axis>Y_UP</up_axis>",
                const std::string& xmlns = "http://www.collada.org/2005/11/COLLADASchema",
                const std::string& version = "1.4.1") {
  return "<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"" + xmlns + "\" version=\"" +
         version + "\">\n<asset>" + asset + "</asset>\n" + libraries +
         "\n<library_visual_scenes><visual_scene id=\"S\">\n" + scene_nodes +
         "\n</visual_scene></library_visual_scenes>\n"
         "<scene><instance_visual_scene url=\"#S\"/></scene>\n</COLLADA>\n";
}

ColladaSkeleton Read(const std::string& doc, const ColladaReadOptions& options = {}) {
  auto r = ReadColladaSkeleton(doc, "test.dae", options);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().ToString());
  return r ? std::move(*r) : ColladaSkeleton{};
}

const ColladaJoint* FindJoint(const ColladaSkeleton& s, const std::string& name) {
  for (const ColladaJoint& j : s.joints) {
    if (j.name == name) return &j;
  }
  ADD_FAILURE() << "no joint " << name;
  return nullptr;
}

// FK of the rest pose of the RawSkeleton the reader built: must reproduce
// the reader's model positions (the rest locals are consistent with them).
std::map<std::string, Vec3> RestPositions(const ColladaSkeleton& c) {
  std::map<std::string, Vec3> out;
  auto s = BuildSkeleton(c.skeleton);
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().ToString());
  if (!s) return out;
  std::vector<Transform> models(static_cast<size_t>(s->num_joints()));
  Pose rest = Pose::Rest(*s);
  rest.root_translation_m = s->rest_locals()[0].translation_m;
  EXPECT_TRUE(LocalToModel(*s, rest, models));
  for (int j = 0; j < s->num_joints(); ++j) {
    out[s->name(j)] = models[static_cast<size_t>(j)].translation_m;
  }
  return out;
}

std::string Joint(const std::string& id, const std::string& transforms,
                  const std::string& children = "") {
  return "<node id=\"" + id + "\" name=\"" + id + "\" sid=\"" + id +
         "\" type=\"JOINT\">" + transforms + children + "</node>";
}

// The nearest rotation: a rotation to rounding is returned as it is, a
// rotation off by more than rounding, a scaled or a mirrored matrix goes
// through the polar decomposition (orthonormal, det +1).
TEST(ColladaReaderTest, NearestRotationIsOrthonormal) {
  using collada_internal::NearestRotation;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_EQ(NearestRotation(r), r);
  Eigen::Matrix3d off = r;
  off(0, 1) += 1e-9;
  Eigen::Matrix3d mirrored = r;
  mirrored.col(1) = -mirrored.col(1);
  for (const Eigen::Matrix3d& m : {off, Eigen::Matrix3d(2.5 * r), mirrored}) {
    const Eigen::Matrix3d n = NearestRotation(m);
    EXPECT_LT((n.transpose() * n - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(n.determinant(), 1.0, 1e-14);
  }
  EXPECT_LT((NearestRotation(off) - r).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((NearestRotation(2.5 * r) - r).cwiseAbs().maxCoeff(), 1e-14);
  // Uniformly scaled (a document in centimetres), the rotation comes back
  // without the SVD: the same to rounding, orthonormal.
  for (const double s : {0.01, 2.54, 1e-100, 1e100}) {
    const Eigen::Matrix3d n = NearestRotation(s * r);
    EXPECT_LT((n - r).cwiseAbs().maxCoeff(), 1e-15) << s;
    EXPECT_LT((n.transpose() * n - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  }
  // Scaled, but also sheared or mirrored: the polar decomposition as before.
  const Eigen::Matrix3d sheared = 0.01 * off;
  EXPECT_LT((NearestRotation(sheared) - NearestRotation(off)).cwiseAbs().maxCoeff(), 1e-14);
  const Eigen::Matrix3d n = NearestRotation(0.01 * mirrored);
  EXPECT_NEAR(n.determinant(), 1.0, 1e-14);
}

// The document-order line look-up agrees with the plain one whatever the
// order: forward by one line, by many, backward, and twice the same node.
TEST(ColladaReaderTest, LineCursorMatchesLineLookUp) {
  std::string text = "<a>\n";
  for (int i = 0; i < 60; ++i) {
    text += std::string(static_cast<size_t>(i % 3), '\n') + "<b i=\"" + std::to_string(i) +
            "\"/>" + (i % 7 == 0 ? "\n\n\n\n\n\n\n\n\n\n\n\n" : "");
  }
  text += "\n</a>";
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_buffer(text.data(), text.size()));
  const collada_internal::LineIndex lines(text);
  std::vector<pugi::xml_node> nodes;
  for (pugi::xml_node b : doc.child("a").children("b")) nodes.push_back(b);
  std::vector<pugi::xml_node> order = nodes;
  order.insert(order.end(), nodes.rbegin(), nodes.rend());
  for (size_t k = 0; k < nodes.size(); k += 5) order.push_back(nodes[(k * 37) % nodes.size()]);
  order.push_back(order.back());
  size_t cursor = 0;
  for (pugi::xml_node n : order) {
    EXPECT_EQ(lines.LineOf(n, &cursor), lines.LineOf(n)) << n.attribute("i").value();
  }
  EXPECT_EQ(lines.LineOf(nodes.front()), 2);
  EXPECT_GT(lines.LineOf(nodes.back()), 60);
}

// The id index holds every element with a non-empty id, the root's
// included; of two with one id the first in document order wins, however
// deep it sits; and a deep document does not overflow the stack.
TEST(ColladaReaderTest, IdIndexKeepsTheFirstOfEachIdInDocumentOrder) {
  const std::string text =
      "<r id=\"root\"><a><b><c id=\"x\" n=\"1\"/></b></a><d id=\"x\" n=\"2\"/>"
      "<e id=\"\"/><f name=\"id\" id=\"y\"/><g id=\"z\" id2=\"w\"/>text<h id=\"w\"/></r>";
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_buffer(text.data(), text.size()));
  const collada_internal::IdIndex ids = collada_internal::IndexIds(doc.document_element());
  EXPECT_EQ(ids.size(), 5u);
  ASSERT_TRUE(ids.Find("root"));
  EXPECT_STREQ(ids.Find("root").name(), "r");
  ASSERT_TRUE(ids.Find("x"));
  EXPECT_STREQ(ids.Find("x").attribute("n").value(), "1");
  EXPECT_FALSE(ids.Find(""));
  EXPECT_FALSE(ids.Find("nope"));
  EXPECT_STREQ(ids.Find("y").name(), "f");
  EXPECT_STREQ(ids.Find("z").name(), "g");
  EXPECT_STREQ(ids.Find("w").name(), "h");

  std::string deep = "<r>";
  for (int i = 0; i < 200000; ++i) deep += "<n>";
  deep += "<leaf id=\"bottom\"/>";
  for (int i = 0; i < 200000; ++i) deep += "</n>";
  deep += "</r>";
  pugi::xml_document deep_doc;
  ASSERT_TRUE(deep_doc.load_buffer(deep.data(), deep.size()));
  const collada_internal::IdIndex deep_ids =
      collada_internal::IndexIds(deep_doc.document_element());
  ASSERT_EQ(deep_ids.size(), 1u);
  EXPECT_STREQ(deep_ids.Find("bottom").name(), "leaf");

  // Past the table's first sizes, every id is still found, the first of
  // each pair winning, and nothing else is.
  std::string many = "<r>";
  for (int i = 0; i < 10000; ++i) {
    many += "<a id=\"i" + std::to_string(i) + "\" n=\"1\"/><b id=\"i" + std::to_string(i) + "\"/>";
  }
  many += "</r>";
  pugi::xml_document many_doc;
  ASSERT_TRUE(many_doc.load_buffer(many.data(), many.size()));
  const collada_internal::IdIndex many_ids = collada_internal::IndexIds(many_doc.document_element());
  EXPECT_EQ(many_ids.size(), 10000u);
  for (int i = 0; i < 10000; ++i) {
    const pugi::xml_node n = many_ids.Find("i" + std::to_string(i));
    ASSERT_TRUE(n) << i;
    ASSERT_STREQ(n.name(), "a") << i;
  }
  EXPECT_FALSE(many_ids.Find("i10000"));
  EXPECT_FALSE(many_ids.Find("i"));
}

// ReadNumberList reads short decimals itself and the rest with from_chars;
// every token must come out as from_chars alone reads it, to the bit, and
// the same tokens must be reported bad.
TEST(ColladaReaderTest, NumberListReadsEveryTokenAsFromCharsDoes) {
  auto reference = [](std::string_view text) {
    collada_internal::NumberList out;
    for (std::string_view token : collada_internal::Tokens(text)) {
      std::string_view digits = token;
      if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
      double v = 0.0;
      const auto [stop, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      if (ec == std::errc() && stop == digits.data() + digits.size() && std::isfinite(v)) {
        out.values.push_back(v);
      } else {
        out.values.push_back(std::numeric_limits<double>::quiet_NaN());
        out.bad.push_back(token);
      }
    }
    return out;
  };
  std::vector<std::string> tokens = {
      "0", "-0", "+0", "0.0", "-0.0", "00012.3400", "1.", ".5", "-.5", "+", "-", "+-1", "--1",
      "1.2.3", "1e5", "1E-3", "0x10", "inf", "-nan", "1e400", "9007199254740992",
      "9007199254740993", "9007199254740993.5", "900719925474099.3", "0.9999999999999999",
      "1234567890123456", "12345678901234567", "0.000000000000001", "99999999999999999999999",
      "3.14159x", "-0.906307", "849.76001", "1,5", "1e-400", "4.9e-324", "2.2250738585072014e-308",
      "1e-310", "12345678901234567890", "1234567890123456789", "-0.1234567890123456789",
      "0.30000000000000004", "9.999999999999999e22", "0.0000000000000000001"};
  std::mt19937_64 rng(20261218);
  for (int i = 0; i < 20000; ++i) {
    std::string t;
    const auto pick = [&](uint64_t n) { return static_cast<size_t>(rng() % n); };
    t += "\0-+"[pick(3)];
    if (t[0] == '\0') t.clear();
    for (size_t k = pick(19); k > 0; --k) t += static_cast<char>('0' + pick(10));
    if (pick(4) != 0) t += '.';
    for (size_t k = pick(19); k > 0; --k) t += static_cast<char>('0' + pick(10));
    if (pick(10) == 0) t += "e" + std::to_string(static_cast<int>(pick(60)) - 30);
    if (pick(50) == 0) t += "x";
    tokens.push_back(t);
    std::array<char, 40> buf{};
    const double d = std::ldexp(static_cast<double>(rng() >> 11), static_cast<int>(pick(80)) - 60);
    const int n = std::snprintf(buf.data(), buf.size(), "%.*g", static_cast<int>(pick(17)) + 1,
                                pick(2) ? d : -d);
    tokens.emplace_back(buf.data(), static_cast<size_t>(n));
  }
  std::string text = " \n";
  for (size_t i = 0; i < tokens.size(); ++i) text += tokens[i] + (i % 9 == 0 ? "\r\n\t" : " ");
  for (std::string_view piece : {std::string_view(text), std::string_view("1.5"),
                                 std::string_view("+"), std::string_view("-7")}) {
    collada_internal::NumberList got;
    collada_internal::ReadNumberList(piece, &got);
    const collada_internal::NumberList want = reference(piece);
    ASSERT_EQ(got.values.size(), want.values.size());
    for (size_t i = 0; i < got.values.size(); ++i) {
      ASSERT_EQ(std::bit_cast<uint64_t>(got.values[i]), std::bit_cast<uint64_t>(want.values[i]))
          << "token " << i << " of " << piece.substr(0, 40);
    }
    EXPECT_EQ(got.bad, want.bad);
  }
}

TEST(ColladaReaderTest, MayaStackAppliesInDocumentOrder) {
  // Root: translate (1,0,0), then jointOrientZ 90 deg. Child: translate
  // (2,0,0) in the rotated frame -> world (1,2,0). Then the child's
  // rotateZ 90 turns its own frame only, so the grandchild's (1,0,0) goes
  // along world -X: (0,2,0).
  const std::string doc = Doc(Joint(
      "a",
      "<translate sid=\"translate\">1 0 0</translate>"
      "<rotate sid=\"jointOrientZ\">0 0 1 90</rotate>",
      Joint("b",
            "<translate>2 0 0</translate><rotate sid=\"rotateZ\">0 0 1 90</rotate>",
            Joint("c", "<translate>1 0 0</translate>"))));
  const ColladaSkeleton s = Read(doc);
  ASSERT_EQ(s.joints.size(), 3u);
  EXPECT_EQ(s.version, "1.4.1");
  EXPECT_VEC3_NEAR(Vec3(1, 0, 0), s.joints[0].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(1, 2, 0), s.joints[1].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 2, 0), s.joints[2].model_position_m, 1e-12);
  EXPECT_EQ(s.joints[1].parent, 0);
  EXPECT_EQ(s.joints[2].parent, 1);
  // b's world rotation is 180 deg about Z; its rest_local rotation is the
  // 90 deg of its own rotateZ (relative to a's 90 deg).
  ASSERT_EQ(s.skeleton.roots.size(), 1u);
  const RawJoint& b = s.skeleton.roots[0].children[0];
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), 90 * kDeg), b.rest_local.rotation, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(2, 0, 0), b.rest_local.translation_m, 1e-12);
  const auto fk = RestPositions(s);
  EXPECT_VEC3_NEAR(Vec3(0, 2, 0), fk.at("c"), 1e-12);
  EXPECT_TRUE(s.notes.empty());
}

TEST(ColladaReaderTest, MatrixIsRowMajor) {
  // Row-major text: the translation is the last column (3, 4, 5); the
  // linear part turns +X into +Y (90 deg about Z).
  const ColladaSkeleton s = Read(Doc(Joint(
      "m", "<matrix>0 -1 0 3  1 0 0 4  0 0 1 5  0 0 0 1</matrix>",
      Joint("n", "<translate>1 0 0</translate>"))));
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_VEC3_NEAR(Vec3(3, 4, 5), s.joints[0].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(3, 5, 5), s.joints[1].model_position_m, 1e-12);
}

TEST(ColladaReaderTest, UnitAndZUpBecomeMetresYUp) {
  // Z_UP, centimetres: a joint 100 units up (+Z) is 1 m up (+Y); one 50
  // units along -Y ("out of the screen" is -Y in Z_UP) is 0.5 m along +Z.
  const std::string asset = "<unit meter=\"0.01\" name=\"centimeter\"/><up_axis>Z_UP</up_axis>";
  const ColladaSkeleton s = Read(Doc(Joint("up", "<translate>0 0 100</translate>") +
                                         Joint("front", "<translate>0 -50 0</translate>"),
                                     "", asset));
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_DOUBLE_EQ(s.unit_m, 0.01);
  EXPECT_EQ(s.up_axis, ColladaUpAxis::kZ);
  EXPECT_VEC3_NEAR(Vec3(0, 1, 0), s.joints[0].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 0, 0.5), s.joints[1].model_position_m, 1e-12);
  // A unit conversion is no stretch.
  EXPECT_TRUE(s.joints[0].stretch.isIdentity(1e-12));
  EXPECT_TRUE(s.notes.empty());
}

TEST(ColladaReaderTest, XUpBecomesYUp) {
  // X_UP: up is +X, right is -Y. So (2, 0, 0) is 2 m up and (0, -3, 0) is
  // 3 m to the right (+X in Y_UP).
  const ColladaSkeleton s = Read(Doc(Joint("a", "<translate>2 0 0</translate>") +
                                         Joint("b", "<translate>0 -3 0</translate>"),
                                     "", "<up_axis>X_UP</up_axis>"));
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_VEC3_NEAR(Vec3(0, 2, 0), s.joints[0].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(3, 0, 0), s.joints[1].model_position_m, 1e-12);
}

TEST(ColladaReaderTest, ScaleIsBakedIntoChildTranslations) {
  // A scale of 2 on the root doubles the child's offset; the root's
  // rest rotation stays rigid and its stretch records the 2.
  const ColladaSkeleton s = Read(Doc(Joint(
      "root", "<rotate>0 1 0 90</rotate><scale>2 2 2</scale>",
      Joint("child", "<translate>1 0 0</translate>"))));
  ASSERT_EQ(s.joints.size(), 2u);
  // rotate 90 about Y sends +X to -Z.
  EXPECT_VEC3_NEAR(Vec3(0, 0, -2), s.joints[1].model_position_m, 1e-12);
  EXPECT_NEAR(s.joints[0].stretch(0, 0), 2.0, 1e-12);
  EXPECT_NEAR(s.joints[0].stretch(1, 1), 2.0, 1e-12);
  // The stretch is that of the world matrix, so the child inherits it.
  EXPECT_TRUE(s.joints[1].stretch.isApprox(2.0 * Eigen::Matrix3d::Identity(), 1e-12))
      << s.joints[1].stretch;
  const RawJoint& child = s.skeleton.roots[0].children[0];
  EXPECT_VEC3_NEAR(Vec3(2, 0, 0), child.rest_local.translation_m, 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitY(), 90 * kDeg), s.skeleton.roots[0].rest_local.rotation,
                   1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 0, -2), RestPositions(s).at("child"), 1e-12);
  ASSERT_FALSE(s.notes.empty());
  EXPECT_NE(s.notes[0].find("\"root\" is not rigid (world stretch 2, 2, 2)"), std::string::npos)
      << s.notes[0];
}

TEST(ColladaReaderTest, ChildOfScaledJointIsStretchedToo) {
  // The scale is inherited: the child's own world linear part has it.
  const ColladaSkeleton s = Read(Doc(Joint(
      "root", "<scale>1 3 1</scale>",
      Joint("child", "<rotate>0 0 1 90</rotate>", Joint("tip", "<translate>1 0 0</translate>")))));
  ASSERT_EQ(s.joints.size(), 3u);
  // tip: root scale (1,3,1) of child rotation (+X -> +Y): (0, 3, 0).
  EXPECT_VEC3_NEAR(Vec3(0, 3, 0), s.joints[2].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 3, 0), RestPositions(s).at("tip"), 1e-12);
  EXPECT_FALSE(s.joints[1].stretch.isIdentity(1e-6));
}

// The note on a non-rigid joint gives the stretch's singular values, six
// significant digits each, largest first, and says when it mirrors.
TEST(ColladaReaderTest, NonRigidNoteGivesTheStretch) {
  const ColladaSkeleton s =
      Read(Doc(Joint("root", "<scale>1 -3.25 0.0001234567</scale>")));
  ASSERT_EQ(s.notes.size(), 1u);
  EXPECT_NE(s.notes[0].find("(world stretch 3.25, 1, 0.000123457, mirrored)"),
            std::string::npos)
      << s.notes[0];
}

TEST(ColladaReaderTest, LookatAimsMinusZAtTheInterestPoint) {
  // Eye at (1,2,3), looking along +X with +Y up: the node's -Z is +X, its
  // +Y stays +Y. A child at local (0,0,-4) is 4 m along +X from the eye.
  const ColladaSkeleton s = Read(Doc(Joint(
      "cam", "<lookat>1 2 3  5 2 3  0 1 0</lookat>",
      Joint("ahead", "<translate>0 0 -4</translate>"))));
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_VEC3_NEAR(Vec3(1, 2, 3), s.joints[0].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(5, 2, 3), s.joints[1].model_position_m, 1e-12);
  const Quat q = s.skeleton.roots[0].rest_local.rotation;
  EXPECT_VEC3_NEAR(Vec3(1, 0, 0), q * Vec3(0, 0, -1), 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 1, 0), q * Vec3(0, 1, 0), 1e-12);
  // An up vector that is not perpendicular to the view is made so.
  const ColladaSkeleton tilted = Read(Doc(Joint("cam", "<lookat>0 0 0  0 0 -1  0 1 1</lookat>")));
  ASSERT_EQ(tilted.joints.size(), 1u);
  EXPECT_TRUE(tilted.joints[0].stretch.isIdentity(1e-12));
  EXPECT_QUAT_NEAR(Quat::Identity(), tilted.skeleton.roots[0].rest_local.rotation, 1e-12);
}

TEST(ColladaReaderTest, SkewFollowsRenderMan) {
  // skew 45 deg, rotated axis +Y, translation axis +X: +Y turns 45 deg
  // towards +X, so (0,1,0) goes to (1,1,0); (1,0,0) stays.
  const ColladaSkeleton s = Read(Doc(Joint(
      "s", "<skew>45 0 1 0 1 0 0</skew>",
      Joint("y", "<translate>0 1 0</translate>") + Joint("x", "<translate>1 0 0</translate>"))));
  ASSERT_EQ(s.joints.size(), 3u);
  EXPECT_VEC3_NEAR(Vec3(1, 1, 0), s.joints[1].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(1, 0, 0), s.joints[2].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(1, 1, 0), RestPositions(s).at("y"), 1e-12);
  // Axes that are not perpendicular: the rotated axis (1,1,0) lies 45 deg
  // from +Y towards +X; a 10 deg skew turns it to 55 deg from +Y.
  const ColladaSkeleton t = Read(Doc(Joint(
      "s", "<skew>10 1 1 0 1 0 0</skew>", Joint("a", "<translate>1 1 0</translate>"))));
  ASSERT_EQ(t.joints.size(), 2u);
  const Vec3 a = t.joints[1].model_position_m;
  EXPECT_NEAR(std::atan2(a.x(), a.y()), 55 * kDeg, 1e-12);
  EXPECT_NEAR(a.z(), 0.0, 1e-12);
}

TEST(ColladaReaderTest, NonJointNodesFoldIntoTheChildJoint) {
  // group (translate 0 1 0) > joint a (translate 1 0 0) > offset node
  // (rotate 90 about Y) > joint b (translate 1 0 0 -> world -Z).
  const std::string doc = Doc(
      "<node id=\"group\" type=\"NODE\"><translate>0 1 0</translate>" +
      Joint("a", "<translate>1 0 0</translate>",
            "<node id=\"offset\"><rotate>0 1 0 90</rotate>" +
                Joint("b", "<translate>1 0 0</translate>") + "</node>") +
      "</node>");
  const ColladaSkeleton s = Read(doc);
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_EQ(s.joints[1].parent, 0);
  EXPECT_VEC3_NEAR(Vec3(1, 1, 0), s.joints[0].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(1, 1, -1), s.joints[1].model_position_m, 1e-12);
  const RawJoint& root = s.skeleton.roots[0];
  EXPECT_VEC3_NEAR(Vec3(1, 1, 0), root.rest_local.translation_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 0, -1), root.children[0].rest_local.translation_m, 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitY(), 90 * kDeg), root.children[0].rest_local.rotation,
                   1e-12);
}

TEST(ColladaReaderTest, InstanceNodePlacesLibraryJoints) {
  const std::string library =
      "<library_nodes>" +
      Joint("hip", "<translate>0 1 0</translate>", Joint("knee", "<translate>0 -0.5 0</translate>")) +
      "</library_nodes>";
  const ColladaSkeleton s = Read(Doc(
      "<node id=\"place\"><translate>2 0 0</translate><instance_node url=\"#hip\"/></node>",
      library));
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_VEC3_NEAR(Vec3(2, 1, 0), s.joints[0].model_position_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(2, 0.5, 0), s.joints[1].model_position_m, 1e-12);
  EXPECT_EQ(s.roots, std::vector<std::string>{"hip"});

  // Placed twice: the second copy's joints are renamed, with notes.
  const ColladaSkeleton twice = Read(Doc(
      "<node id=\"l\"><translate>1 0 0</translate><instance_node url=\"#hip\"/></node>"
      "<node id=\"r\"><translate>-1 0 0</translate><instance_node url=\"#hip\"/></node>",
      library));
  ASSERT_EQ(twice.joints.size(), 4u);
  EXPECT_EQ(twice.joints[2].name, "hip_2");
  EXPECT_EQ(twice.joints[3].name, "knee_2");
  EXPECT_EQ(twice.joints[2].id, "hip");
  EXPECT_VEC3_NEAR(Vec3(-1, 0.5, 0), twice.joints[3].model_position_m, 1e-12);
  EXPECT_EQ(twice.notes.size(), 2u);
  EXPECT_TRUE(BuildSkeleton(twice.skeleton).has_value());
}

TEST(ColladaReaderTest, SkinResolvesSidBeforeIdAndReadsBindMatrices) {
  // Two skeletons: one whose nodes have ids j1, j2 (no sids) and one whose
  // nodes have sids j1, j2 (no ids). The skin's Name_array says "j1 j2"
  // with <skeleton>#S (the visual scene): sids win, so the second tree is
  // bound. Its INV_BIND_MATRIX puts the bind pose of j2 at (0, 3, 0), while
  // the visual scene has it at (0, 2, 0).
  const std::string controllers =
      "<library_controllers><controller id=\"skin\"><skin source=\"#mesh\">"
      "<bind_shape_matrix>1 0 0 0 0 1 0 5 0 0 1 0 0 0 0 1</bind_shape_matrix>"
      "<source id=\"names\"><Name_array id=\"names-a\" count=\"2\">j1 j2</Name_array></source>"
      "<source id=\"ibm\"><float_array id=\"ibm-a\" count=\"32\">"
      "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1  1 0 0 0 0 1 0 -3 0 0 1 0 0 0 0 1"
      "</float_array></source>"
      "<joints><input semantic=\"JOINT\" source=\"#names\"/>"
      "<input semantic=\"INV_BIND_MATRIX\" source=\"#ibm\"/></joints>"
      "</skin></controller></library_controllers>";
  const std::string scene =
      "<node id=\"j1\" name=\"first\" type=\"JOINT\"><node id=\"j2\" name=\"first_b\" "
      "type=\"JOINT\"><translate>0 1 0</translate></node></node>"
      "<node sid=\"j1\" name=\"second\" type=\"JOINT\"><node sid=\"j2\" name=\"second_b\" "
      "type=\"JOINT\"><translate>0 2 0</translate></node></node>"
      "<node id=\"mesh-node\"><instance_controller url=\"#skin\">"
      "<skeleton>#S</skeleton></instance_controller></node>";
  const ColladaSkeleton s = Read(Doc(scene, controllers));
  ASSERT_EQ(s.joints.size(), 4u);
  EXPECT_EQ(s.roots.size(), 2u);
  ASSERT_EQ(s.skins.size(), 1u);
  const ColladaSkin& skin = s.skins[0];
  EXPECT_EQ(skin.controller_id, "skin");
  EXPECT_EQ(skin.skeleton_urls, std::vector<std::string>{"#S"});
  EXPECT_DOUBLE_EQ(skin.bind_shape_matrix(1, 3), 5.0);
  ASSERT_EQ(skin.joints.size(), 2u);
  EXPECT_EQ(s.joints[static_cast<size_t>(skin.joints[0])].name, "second");
  EXPECT_EQ(s.joints[static_cast<size_t>(skin.joints[1])].name, "second_b");
  EXPECT_FALSE(FindJoint(s, "first_b")->inverse_bind_matrix.has_value());
  const ColladaJoint* b = FindJoint(s, "second_b");
  ASSERT_TRUE(b->bind_model.has_value());
  EXPECT_VEC3_NEAR(Vec3(0, 3, 0), b->bind_model->translation_m, 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 2, 0), b->model_position_m, 1e-12);

  // The bind pose as the rest pose.
  ColladaReadOptions bind;
  bind.rest_pose = ColladaRestPose::kBindPose;
  const ColladaSkeleton sb = Read(Doc(scene, controllers), bind);
  const auto fk = RestPositions(sb);
  EXPECT_VEC3_NEAR(Vec3(0, 3, 0), fk.at("second_b"), 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 1, 0), fk.at("first_b"), 1e-12);  // unbound: scene

  // Pick one skeleton by its root's name or sid.
  ColladaReadOptions pick;
  pick.root = "second";
  const ColladaSkeleton one = Read(Doc(scene, controllers), pick);
  ASSERT_EQ(one.joints.size(), 2u);
  EXPECT_EQ(one.joints[0].name, "second");
  EXPECT_EQ(one.skins[0].joints, (std::vector<int>{0, 1}));
  pick.root = "j1";  // the first root's id (the second's sid is j1 too)
  const ColladaSkeleton first = Read(Doc(scene, controllers), pick);
  ASSERT_EQ(first.joints.size(), 2u);
  EXPECT_EQ(first.joints[0].name, "first");
  EXPECT_EQ(first.skins[0].joints, (std::vector<int>{-1, -1}));
  pick.root = "nobody";
  auto missing = ReadColladaSkeleton(Doc(scene, controllers), "t.dae", pick);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message.find("first, second"), std::string::npos)
      << missing.error().message;
}

TEST(ColladaReaderTest, IdrefNamesIdsAndBindsNonJointNodes) {
  // IDREF_array entries are ids; a node of type NODE that a skin binds is
  // read as a joint (with a note).
  const std::string controllers =
      "<library_controllers><controller id=\"c\"><skin source=\"#g\">"
      "<source id=\"n\"><IDREF_array count=\"1\">bone</IDREF_array></source>"
      "<joints><input semantic=\"JOINT\" source=\"#n\"/></joints>"
      "</skin></controller></library_controllers>";
  const ColladaSkeleton s = Read(Doc(
      "<node id=\"bone\" name=\"Bone\"><translate>0 0 7</translate></node>"
      "<node id=\"m\"><instance_controller url=\"#c\"/></node>",
      controllers));
  ASSERT_EQ(s.joints.size(), 1u);
  EXPECT_EQ(s.joints[0].name, "Bone");
  EXPECT_FALSE(s.joints[0].typed_joint);
  EXPECT_FALSE(s.joints[0].inverse_bind_matrix.has_value());
  EXPECT_VEC3_NEAR(Vec3(0, 0, 7), s.joints[0].model_position_m, 1e-12);
}

TEST(ColladaReaderTest, Collada15NamespaceReads) {
  const ColladaSkeleton s = Read(Doc(Joint("a", "<translate>0 1 0</translate>"), "",
                                     "<unit meter=\"1\"/><up_axis>Y_UP</up_axis>",
                                     "http://www.collada.org/2008/03/COLLADASchema", "1.5.0"));
  EXPECT_EQ(s.version, "1.5.0");
  EXPECT_EQ(s.joints.size(), 1u);
}

// Errors ------------------------------------------------------------------

Error ReadError(const std::string& doc, const ColladaReadOptions& options = {}) {
  auto r = ReadColladaSkeleton(doc, "bad.dae", options);
  EXPECT_FALSE(r.has_value());
  return r ? Error{} : r.error();
}

TEST(ColladaReaderTest, WrongNumberCountSaysWhere) {
  const std::string doc = Doc(Joint("a", "<translate>1 0 0</translate>\n<rotate>0 0 1</rotate>"));
  const Error e = ReadError(doc);
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_EQ(e.file, "bad.dae");
  EXPECT_NE(e.message.find("<rotate> needs 4 numbers, has 3"), std::string::npos) << e.message;
  // Doc() puts the scene nodes on line 6; the rotate starts line 7, col 1.
  EXPECT_EQ(e.line, 7);
  EXPECT_EQ(e.column, 1);
  EXPECT_EQ(e.element_path,
            "/COLLADA/library_visual_scenes[1]/visual_scene[1]/node[1]/rotate[1]");
}

// The node trees' numbers are read once per document, for every reader;
// a bad element is an error where a reader reaches its node, in document
// order within the node.
TEST(ColladaReaderTest, TransformErrorsComeWhereTheWalkReachesThem) {
  // A library node that nothing instances may be broken: the skeleton
  // never reaches it (the animation reader, which reads every node tree,
  // says where it is).
  const std::string unused =
      "<library_nodes><node id=\"spare\"><rotate>0 0 1</rotate></node></library_nodes>";
  const ColladaSkeleton s = Read(Doc(Joint("a", "<translate>1 0 0</translate>"), unused));
  ASSERT_EQ(s.joints.size(), 1u);
  EXPECT_VEC3_NEAR(Vec3(1, 0, 0), s.joints[0].model_position_m, 1e-12);
  // Placed, it is the error, at its element.
  const Error placed = ReadError(
      Doc(Joint("a", "<translate>1 0 0</translate>", "<instance_node url=\"#spare\"/>"), unused));
  EXPECT_NE(placed.message.find("<rotate> needs 4 numbers, has 3"), std::string::npos)
      << placed.message;
  EXPECT_EQ(placed.element_path, "/COLLADA/library_nodes[1]/node[1]/rotate[1]");
  // A zero rotation axis before a short element: the first one is the
  // error, as the elements come.
  const Error first = ReadError(
      Doc(Joint("a", "<rotate>0 0 0 30</rotate><translate>1 0</translate>")));
  EXPECT_NE(first.message.find("<rotate> has a zero axis"), std::string::npos) << first.message;
  const Error second = ReadError(
      Doc(Joint("a", "<translate>1 0</translate><rotate>0 0 0 30</rotate>")));
  EXPECT_NE(second.message.find("<translate> needs 3 numbers, has 2"), std::string::npos)
      << second.message;
  // A node outside the node trees (in an <extra>), which only an
  // <instance_node> against the schema reaches, is read from its text.
  const ColladaSkeleton odd = Read(Doc(
      "<node id=\"holder\"><instance_node url=\"#odd\"/><extra><technique profile=\"x\">" +
      Joint("odd", "<translate>0 2 0</translate><rotate>0 0 1 90</rotate>",
            Joint("tip", "<translate>1 0 0</translate>")) +
      "</technique></extra></node>"));
  ASSERT_EQ(odd.joints.size(), 2u);
  EXPECT_VEC3_NEAR(Vec3(0, 2, 0), odd.joints[0].model_position_m, 1e-12);
  // The tip: 1 along the odd node's x, which the rotation turned onto +y.
  EXPECT_VEC3_NEAR(Vec3(0, 3, 0), odd.joints[1].model_position_m, 1e-12);
}

TEST(ColladaReaderTest, MalformedInputFailsPrecisely) {
  EXPECT_EQ(ReadError(Doc(Joint("a", "<translate>1 x 0</translate>"))).code, ErrorCode::kParse);
  EXPECT_EQ(ReadError(Doc(Joint("a", "<translate>1 nan 0</translate>"))).code, ErrorCode::kParse);
  EXPECT_EQ(ReadError(Doc(Joint("a", "<rotate>0 0 0 30</rotate>"))).code, ErrorCode::kParse);
  EXPECT_EQ(ReadError(Doc(Joint("a", "<lookat>0 0 0 0 0 0 0 1 0</lookat>"))).code,
            ErrorCode::kParse);
  EXPECT_EQ(ReadError(Doc(Joint("a", "<skew>10 1 0 0 2 0 0</skew>"))).code, ErrorCode::kParse);
  EXPECT_EQ(ReadError(Doc(Joint("a", ""), "", "<up_axis>W_UP</up_axis>")).code, ErrorCode::kParse);
  EXPECT_EQ(ReadError(Doc(Joint("a", ""), "", "<unit meter=\"-1\"/>")).code, ErrorCode::kParse);
  const Error xml = ReadError("<COLLADA>\n<asset>\n</COLLADA>");
  EXPECT_EQ(xml.code, ErrorCode::kParse);
  EXPECT_EQ(xml.line, 3);
  EXPECT_EQ(ReadError("<scene/>").code, ErrorCode::kParse);
  const Error dangling = ReadError(Doc("<node><instance_node url=\"#nothing\"/></node>"));
  EXPECT_EQ(dangling.code, ErrorCode::kParse);
  EXPECT_NE(dangling.message.find("names no <node>"), std::string::npos);
}

TEST(ColladaReaderTest, OutOfScopeInputIsUnsupported) {
  // COLLADA 1.3 had no namespace and another schema.
  const Error old = ReadError(Doc(Joint("a", ""), "", "", "", "1.3.1"));
  EXPECT_EQ(old.code, ErrorCode::kUnsupported);
  EXPECT_NE(old.message.find("1.3.1"), std::string::npos);
  // No joints.
  const Error none = ReadError(Doc("<node id=\"box\"><translate>1 0 0</translate></node>"));
  EXPECT_EQ(none.code, ErrorCode::kUnsupported);
  EXPECT_NE(none.message.find("no skeleton"), std::string::npos) << none.message;
  // Kinematics joints that no model links into a skeleton.
  const Error kin = ReadError(Doc("<node id=\"link\"/>",
                                  "<library_joints><joint id=\"j\"><revolute sid=\"a\">"
                                  "<axis>0 0 1</axis></revolute></joint></library_joints>"));
  EXPECT_EQ(kin.code, ErrorCode::kUnsupported);
  EXPECT_NE(kin.message.find("lone <library_joints>"), std::string::npos) << kin.message;
  // A zip archive.
  const Error zip = ReadError(std::string("PK\x03\x04rest of a zip", 18));
  EXPECT_EQ(zip.code, ErrorCode::kUnsupported);
  EXPECT_NE(zip.message.find(".zae"), std::string::npos);
}

TEST(ColladaReaderTest, HostileNestingAndInstancingStop) {
  // 400 nested joints: deeper than max_depth (256), an error, no crash.
  std::string nested;
  for (int i = 0; i < 400; ++i) nested += "<node type=\"JOINT\" id=\"n" + std::to_string(i) + "\">";
  for (int i = 0; i < 400; ++i) nested += "</node>";
  EXPECT_EQ(ReadError(Doc(nested)).code, ErrorCode::kUnsupported);
  // A cycle through instance_node.
  const Error cycle = ReadError(Doc(Joint("a", "", "<instance_node url=\"#a\"/>")));
  EXPECT_EQ(cycle.code, ErrorCode::kParse);
  EXPECT_NE(cycle.message.find("cycle"), std::string::npos);
  // 2^40 instances by doubling: stops at max_scene_nodes.
  std::string lib = "<library_nodes><node id=\"l0\" type=\"JOINT\"/>";
  for (int i = 1; i <= 40; ++i) {
    lib += "<node id=\"l" + std::to_string(i) + "\"><instance_node url=\"#l" +
           std::to_string(i - 1) + "\"/><instance_node url=\"#l" + std::to_string(i - 1) +
           "\"/></node>";
  }
  lib += "</library_nodes>";
  ColladaReadOptions small;
  small.max_scene_nodes = 10'000;
  EXPECT_EQ(ReadError(Doc("<node><instance_node url=\"#l40\"/></node>", lib), small).code,
            ErrorCode::kUnsupported);
}

// Found with the invariants of tests/fuzz/collada_reader_fuzz.cc: whatever
// reads must pass BuildSkeleton, and no input may take quadratic time.

TEST(ColladaReaderTest, OverflowingTransformsFailAtTheJoint) {
  // Finite numbers whose product is not: b's world scale is 1e600.
  const std::string doc =
      "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
      "<library_visual_scenes><visual_scene id=\"S\">\n"
      "<node type=\"JOINT\" id=\"a\"><scale>1e300 1e300 1e300</scale>\n"
      "<node type=\"JOINT\" id=\"b\"><scale>1e300 1e300 1e300</scale></node></node>\n"
      "</visual_scene></library_visual_scenes></COLLADA>\n";
  const Error e = ReadError(doc);
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_NE(e.message.find("joint \"b\": its world transform is not finite"), std::string::npos)
      << e.message;
  EXPECT_EQ(e.line, 4);
  EXPECT_EQ(e.column, 1);
  EXPECT_EQ(e.element_path, "/COLLADA/library_visual_scenes[1]/visual_scene[1]/node[1]/node[1]");
}

TEST(ColladaReaderTest, BindPoseBelowASingularParentFails) {
  // a is scaled to nothing. Its visual-scene pose reads; as a bind pose,
  // unbound b's place relative to a (inverse of a's world) is undefined.
  const std::string doc =
      Doc(Joint("a", "<scale>0 0 0</scale>", Joint("b", "<translate>1 0 0</translate>")));
  EXPECT_EQ(Read(doc).joints.size(), 2u);
  ColladaReadOptions bind;
  bind.rest_pose = ColladaRestPose::kBindPose;
  const Error e = ReadError(doc, bind);
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_NE(e.message.find("joint \"b\""), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("singular"), std::string::npos) << e.message;
  EXPECT_EQ(e.element_path, "/COLLADA/library_visual_scenes[1]/visual_scene[1]/node[1]/node[1]");
}

// 2^levels instances of library node l0 (`l0` inside <node id="l0" ...>).
std::string Doubling(int levels, const std::string& l0) {
  std::string lib = "<library_nodes>" + l0;
  for (int i = 1; i <= levels; ++i) {
    const std::string prev = "#l" + std::to_string(i - 1);
    lib += "<node id=\"l" + std::to_string(i) + "\"><instance_node url=\"" + prev +
           "\"/><instance_node url=\"" + prev + "\"/></node>";
  }
  return lib + "</library_nodes>";
}

TEST(ColladaReaderTest, ManyInstancesOfOneJointAreRenamedQuickly) {
  // 2^15 instances of joint "j": "j", its id "l0", then j_2 ... j_32767
  // (each renaming used to search from j_2 up: 5e8 lookups).
  const std::string lib = Doubling(15, "<node id=\"l0\" name=\"j\" type=\"JOINT\"/>");
  const ColladaSkeleton s = Read(Doc("<node><instance_node url=\"#l15\"/></node>", lib));
  ASSERT_EQ(s.joints.size(), 32768u);
  EXPECT_EQ(s.joints[0].name, "j");
  EXPECT_EQ(s.joints[1].name, "l0");
  EXPECT_EQ(s.joints[2].name, "j_2");
  EXPECT_EQ(s.joints.back().name, "j_32767");
}

TEST(ColladaReaderTest, ManyBrokenNodesNothingPlacesReadQuickly) {
  // 200,000 library nodes with a short <translate>, none placed: the
  // skeleton never reaches them, and the animation reader reports the
  // first. Each used to be located (line and element path, scanning the
  // document) when the node trees were read: some ten minutes.
  std::string lib = "<library_nodes>\n";
  for (int i = 0; i < 200000; ++i) lib += "<node><translate>1</translate></node>\n";
  lib += "</library_nodes>";
  const std::string doc = Doc(Joint("a", "<translate>1 0 0</translate>"), lib);
  const ColladaSkeleton s = Read(doc);
  ASSERT_EQ(s.joints.size(), 1u);
  auto animations = ReadColladaAnimations(doc, "test.dae");
  ASSERT_FALSE(animations.has_value());
  EXPECT_NE(animations.error().message.find("<translate> needs 3 numbers, has 1"),
            std::string::npos)
      << animations.error().message;
  EXPECT_EQ(animations.error().line, 5);  // Doc() puts the libraries on line 4
}

TEST(ColladaReaderTest, SkinsInstancedManyTimesResolveQuickly) {
  // One skin instanced 2^14 times; its joint is found by name attribute
  // (each instance used to scan every scene node), and every instance
  // binds it.
  const std::string controllers =
      "<library_controllers><controller id=\"c\"><skin source=\"#mesh\">"
      "<source id=\"names\"><Name_array>Hip</Name_array></source>"
      "<joints><input semantic=\"JOINT\" source=\"#names\"/></joints>"
      "</skin></controller></library_controllers>";
  const std::string lib = Doubling(14, "<node id=\"l0\"><instance_controller url=\"#c\"/></node>");
  const std::string doc = Doc(
      "<node id=\"hip\" name=\"Hip\" type=\"JOINT\"/><node><instance_node url=\"#l14\"/></node>",
      controllers + lib);
  const ColladaSkeleton s = Read(doc);
  ASSERT_EQ(s.joints.size(), 1u);
  ASSERT_EQ(s.skins.size(), 16384u);
  EXPECT_EQ(s.skins.back().joints, std::vector<int>{0});
  // More skin joint entries in all than the limit: an error, not an
  // allocation per entry and instance.
  ColladaReadOptions small;
  small.max_skin_joints = 1000;
  const Error e = ReadError(doc, small);
  EXPECT_EQ(e.code, ErrorCode::kUnsupported);
  EXPECT_NE(e.message.find("more than 1000 joint entries"), std::string::npos) << e.message;
  EXPECT_NE(e.element_path.find("instance_controller"), std::string::npos) << e.element_path;
}

// Round trip through posebridge's own writer --------------------------------

TEST(ColladaReaderTest, ReadsBackOurOwnExportOfTheDefaultHumanoid) {
  const Skeleton s = DefaultHumanoid();
  KeyPoseTrack track;
  KeyPose key;
  key.time_s = 0.0;
  key.frame = 0;
  key.pose = Pose::Rest(s);
  ASSERT_TRUE(track.Insert(s, key).has_value());
  auto text = WriteColladaAnimation(s, track, ColladaExportOptions{});
  ASSERT_TRUE(text.has_value()) << text.error().ToString();
  const ColladaSkeleton c = Read(*text);
  EXPECT_TRUE(c.notes.empty()) << c.notes.front();
  auto back = BuildSkeleton(c.skeleton);
  ASSERT_TRUE(back.has_value()) << back.error().ToString();
  ASSERT_EQ(back->num_joints(), s.num_joints());
  for (int j = 0; j < s.num_joints(); ++j) {
    EXPECT_EQ(back->name(j), s.name(j));
    EXPECT_EQ(back->parent(j), s.parent(j)) << s.name(j);
    const Transform& a = s.rest_locals()[static_cast<size_t>(j)];
    const Transform& b = back->rest_locals()[static_cast<size_t>(j)];
    EXPECT_VEC3_NEAR(a.translation_m, b.translation_m, 1e-12) << s.name(j);
    EXPECT_QUAT_NEAR(a.rotation, b.rotation, 1e-12) << s.name(j);
  }
}

// Conformance: every file in ../shared/data/collada -------------------------

struct Expectation {
  int joints = 0;     // > 0: loads with this many joints (SOURCES.md's J)
  int roots = 1;
  const char* error = nullptr;  // else: kUnsupported containing this
};

// Joint counts from SOURCES.md. The COLLADA 1.5 kinematics files have no
// JOINT node; their skeletons come from <library_kinematics_models>: the
// root link plus one joint per axis of each attachment (a compound joint of
// three axes makes three; see collada_kinematics_test.cc). The
// kUnsupported ones are out of scope: animation-only scenes have no joint
// to import, and core reads no zip (the CLI does, see
// ZaeGoesThroughTheCli).
const std::map<std::string, Expectation>& Expected() {
  static const std::map<std::string, Expectation> m = {
      {"assimp/library_animation_clips.dae", {5}},
      {"assimp/box_nested_animation.dae", {1}},
      {"assimp/anims_with_full_rotations_between_keys.DAE", {0, 0, "an animation- or geometry-only"}},
      {"collada-dom/1.4/Seymour.dae", {19}},
      {"collada-dom/1.5/Seymour.dae", {19}},
      {"cts/skin_joints_maya85_zup.dae", {5}},
      {"cts/skin_joints_maya85_zup_1.5.dae", {5}},
      {"cts/JointsInLN_maya80.dae", {19}},
      {"cts/skin_search_sid_first_maya80.dae", {12, 2}},
      {"cts/skin_4_influence_softimage75.dae", {4}},
      {"cts/morph_on_skin_softimage8.dae", {2}},
      {"cts/anim_channel_rotate_x.dae", {0, 0, "an animation- or geometry-only"}},
      {"cts/anim_channel_matrix_00.dae", {0, 0, "an animation- or geometry-only"}},
      {"cts/anim_channel_translate_xyz.dae", {0, 0, "an animation- or geometry-only"}},
      {"cts/anim_interpolation_bezier.dae", {0, 0, "an animation- or geometry-only"}},
      {"cts/anim_interpolation_step.dae", {0, 0, "an animation- or geometry-only"}},
      {"cts/anim_nested_multilvl.dae", {0, 0, "an animation- or geometry-only"}},
      {"cts/anim_clips_2_same_anim_diff_time.dae", {0, 0, "an animation- or geometry-only"}},
      {"cts/kin15_link_rotate_translate.dae", {4}},
      {"cts/kin15_instance_kinematics_scene.dae", {4}},
      {"cts/kin15_library_joints_revolute_limit.dae", {7}},
      {"cts/kin15_library_joints_compound.dae", {7}},
      {"cts/kin15_kmodel_prismatic_limit.dae", {4}},
      {"openrave/pumaarm.dae", {7}},
      {"openrave/pumaarm.zae", {0, 0, "zip archive (.zae)"}},
  };
  return m;
}

TEST(ColladaConformanceTest, EveryFileLoadsOrIsPreciselyOutOfScope) {
  PB_REQUIRE_SHARED_DATA("collada");
  const std::vector<std::string> files = testing::SharedColladaFiles();
  EXPECT_GE(files.size(), Expected().size());
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const auto it = Expected().find(f);
    ASSERT_NE(it, Expected().end()) << "a new file: add what it should give";
    const auto r = LoadColladaSkeleton(testing::SharedDataPath("collada/" + f));
    if (it->second.error != nullptr) {
      ASSERT_FALSE(r.has_value()) << "loaded " << r->joints.size() << " joints";
      EXPECT_EQ(r.error().code, ErrorCode::kUnsupported) << r.error().ToString();
      EXPECT_NE(r.error().message.find(it->second.error), std::string::npos)
          << r.error().ToString();
      EXPECT_FALSE(r.error().file.empty());
      continue;
    }
    ASSERT_TRUE(r.has_value()) << r.error().ToString();
    EXPECT_EQ(static_cast<int>(r->joints.size()), it->second.joints);
    EXPECT_EQ(static_cast<int>(r->roots.size()), it->second.roots);
    // The rest locals reproduce the file's world positions through FK.
    const auto fk = RestPositions(*r);
    for (const ColladaJoint& j : r->joints) {
      EXPECT_VEC3_NEAR(j.model_position_m, fk.at(j.name), 1e-9) << j.name;
    }
    // And so does the bind pose, for the joints that have one.
    ColladaReadOptions bind;
    bind.rest_pose = ColladaRestPose::kBindPose;
    const auto rb = LoadColladaSkeleton(testing::SharedDataPath("collada/" + f), bind);
    ASSERT_TRUE(rb.has_value());
    const auto fkb = RestPositions(*rb);
    for (const ColladaJoint& j : rb->joints) {
      if (j.bind_model) {
        EXPECT_VEC3_NEAR(j.bind_model->translation_m, fkb.at(j.name), 1e-9);
      }
    }
  }
}

TEST(ColladaConformanceTest, Versions141And15GiveTheSameSkeleton) {
  PB_REQUIRE_SHARED_DATA("collada");
  for (const auto& [a, b] :
       {std::pair{"collada-dom/1.4/Seymour.dae", "collada-dom/1.5/Seymour.dae"},
        std::pair{"cts/skin_joints_maya85_zup.dae", "cts/skin_joints_maya85_zup_1.5.dae"}}) {
    SCOPED_TRACE(a);
    const auto x = LoadColladaSkeleton(testing::SharedDataPath(std::string("collada/") + a));
    const auto y = LoadColladaSkeleton(testing::SharedDataPath(std::string("collada/") + b));
    ASSERT_TRUE(x && y);
    EXPECT_EQ(x->version, "1.4.1");
    EXPECT_EQ(y->version, "1.5.0");
    ASSERT_EQ(x->joints.size(), y->joints.size());
    for (size_t j = 0; j < x->joints.size(); ++j) {
      EXPECT_EQ(x->joints[j].name, y->joints[j].name);
      EXPECT_VEC3_NEAR(x->joints[j].model_position_m, y->joints[j].model_position_m, 1e-12);
    }
  }
}

TEST(ColladaConformanceTest, SkinSearchSidFirstBindsTheSecondSkeleton) {
  // The CTS case: <skeleton>#VisualSceneNode, Name_array joint1..joint6.
  // The first tree has those as ids, the second as sids; sids come first,
  // so the skin binds the second tree (root named joint7).
  PB_REQUIRE_SHARED_DATA("collada/cts/skin_search_sid_first_maya80.dae");
  const auto r =
      LoadColladaSkeleton(testing::SharedDataPath("collada/cts/skin_search_sid_first_maya80.dae"));
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  ASSERT_EQ(r->skins.size(), 1u);
  EXPECT_EQ(r->skins[0].skeleton_urls, std::vector<std::string>{"#VisualSceneNode"});
  ASSERT_EQ(r->skins[0].joints.size(), 6u);
  for (size_t k = 0; k < 6; ++k) {
    const ColladaJoint& j = r->joints[static_cast<size_t>(r->skins[0].joints[k])];
    EXPECT_EQ(j.sid, "joint" + std::to_string(k + 1));
    EXPECT_TRUE(j.id.empty());
    EXPECT_TRUE(j.bind_model.has_value());
  }
  EXPECT_EQ(r->joints[6].name, "joint7");
  // Pick the bound skeleton alone.
  ColladaReadOptions pick;
  pick.root = "joint7";
  const auto one = LoadColladaSkeleton(
      testing::SharedDataPath("collada/cts/skin_search_sid_first_maya80.dae"), pick);
  ASSERT_TRUE(one.has_value());
  EXPECT_EQ(one->joints.size(), 6u);
}

TEST(ColladaConformanceTest, JointsInLibraryNodesAreInstanced) {
  PB_REQUIRE_SHARED_DATA("collada/cts/JointsInLN_maya80.dae");
  const auto r = LoadColladaSkeleton(testing::SharedDataPath("collada/cts/JointsInLN_maya80.dae"));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->roots, std::vector<std::string>{"root"});
  EXPECT_EQ(r->up_axis, ColladaUpAxis::kZ);
  EXPECT_DOUBLE_EQ(r->unit_m, 0.01);
  // The root's <scale> (18.9133) is kept in positions and reported.
  EXPECT_NEAR(r->joints[0].stretch(0, 0), 18.9133, 1e-9);
  EXPECT_FALSE(r->notes.empty());
}

TEST(ColladaConformanceTest, ZaeGoesThroughTheCli) {
  // core reads no zip; the CLI extracts the manifest's document and hands
  // it to the reader, which reads the PUMA arm's kinematics model.
  PB_REQUIRE_SHARED_DATA("collada/openrave/pumaarm.zae");
  const std::string path = testing::SharedDataPath("collada/openrave/pumaarm.zae");
  const auto r = cli::LoadSkeleton(path);
  ASSERT_TRUE(r.has_value()) << r.error().ToString();
  EXPECT_EQ(r->num_joints(), 7);
  ASSERT_NE(r->FindChain("arm_nogripper"), nullptr);
  EXPECT_EQ(r->FindChain("arm_nogripper")->joints.size(), 6u);
}

TEST(ColladaConformanceTest, CliLoadsDaeSkeletons) {
  PB_REQUIRE_SHARED_DATA("collada/collada-dom/1.4/Seymour.dae");
  const auto s = cli::LoadSkeleton(testing::SharedDataPath("collada/collada-dom/1.4/Seymour.dae"));
  ASSERT_TRUE(s.has_value()) << s.error().ToString();
  EXPECT_EQ(s->num_joints(), 19);
  EXPECT_TRUE(cli::LoadSkeleton("default").has_value());
}

}  // namespace
}  // namespace pb
