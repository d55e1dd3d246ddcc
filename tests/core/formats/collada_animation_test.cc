// tests/core/formats/collada_animation_test.cc: COLLADA animation import.
//
// Small documents written here for every target form, interpolation and
// error; a round trip through posebridge's own COLLADA writer; and the 12
// files of ../shared/data/collada that hold <library_animations>. Expected
// values are worked out by hand from the file text in the comments, never
// taken from the reader.
#include "core/formats/collada_animation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "core/animation/key_pose_track.h"
#include "core/formats/collada_reader.h"
#include "core/formats/collada_writer.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A COLLADA 1.4.1 document: `animations` inside <library_animations>,
// `scene_nodes` in the visual scene, `more` libraries after the animations.
std::string Doc(const std::string& animations, const std::string& scene_nodes,
                const std::string& more = "",
                const std::string& asset = "<unit meter=\"1\"/><up_axis>Y_UP</up_axis>") {
  return "<?xml version=\"1.0\"?>\n"
         "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
         "<asset>" + asset + "</asset>\n"
         "<library_animations>\n" + animations + "\n</library_animations>\n" + more +
         "\n<library_visual_scenes><visual_scene id=\"S\">\n" + scene_nodes +
         "\n</visual_scene></library_visual_scenes>\n"
         "<scene><instance_visual_scene url=\"#S\"/></scene>\n</COLLADA>\n";
}

std::string FloatSource(const std::string& id, const std::string& values, int count,
                        int stride = 1) {
  return "<source id=\"" + id + "\"><float_array id=\"" + id + "-a\" count=\"" +
         std::to_string(count * stride) + "\">" + values +
         "</float_array><technique_common><accessor source=\"#" + id + "-a\" count=\"" +
         std::to_string(count) + "\" stride=\"" + std::to_string(stride) +
         "\"><param type=\"float\"/></accessor></technique_common></source>\n";
}

std::string NameSource(const std::string& id, const std::string& names, int count) {
  return "<source id=\"" + id + "\"><Name_array id=\"" + id + "-a\" count=\"" +
         std::to_string(count) + "\">" + names +
         "</Name_array><technique_common><accessor source=\"#" + id + "-a\" count=\"" +
         std::to_string(count) +
         "\"><param name=\"INTERPOLATION\" type=\"Name\"/></accessor></technique_common>"
         "</source>\n";
}

// One <animation id> with a sampler over INPUT/OUTPUT/INTERPOLATION (and
// tangents when given) and one channel to `target`.
std::string Anim(const std::string& id, const std::string& target, const std::string& times,
                 const std::string& values, int keys, int stride, const std::string& interps,
                 const std::string& in_tangents = "", const std::string& out_tangents = "",
                 int tangent_stride = 0) {
  std::string s = "<animation id=\"" + id + "\">\n" + FloatSource(id + "-in", times, keys) +
                  FloatSource(id + "-out", values, keys, stride) +
                  NameSource(id + "-interp", interps, keys);
  std::string inputs = "<input semantic=\"INPUT\" source=\"#" + id +
                       "-in\"/><input semantic=\"OUTPUT\" source=\"#" + id +
                       "-out\"/><input semantic=\"INTERPOLATION\" source=\"#" + id +
                       "-interp\"/>";
  if (!in_tangents.empty()) {
    s += FloatSource(id + "-it", in_tangents, keys, tangent_stride);
    s += FloatSource(id + "-ot", out_tangents, keys, tangent_stride);
    inputs += "<input semantic=\"IN_TANGENT\" source=\"#" + id +
              "-it\"/><input semantic=\"OUT_TANGENT\" source=\"#" + id + "-ot\"/>";
  }
  s += "<sampler id=\"" + id + "-s\">" + inputs + "</sampler>\n";
  s += "<channel source=\"#" + id + "-s\" target=\"" + target + "\"/>\n</animation>";
  return s;
}

// A node "n" with translate, rotate and matrix elements.
const std::string kNode =
    "<node id=\"n\" name=\"n\"><translate sid=\"t\">1 2 3</translate>"
    "<rotate sid=\"r\">0 0 1 0</rotate>"
    "<matrix sid=\"m\">1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix></node>";

ColladaAnimations Read(const std::string& doc) {
  auto r = ReadColladaAnimations(doc, "test.dae");
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().ToString());
  return r ? std::move(*r) : ColladaAnimations{};
}

Error ReadError(const std::string& doc, const ColladaAnimationOptions& options = {}) {
  auto r = ReadColladaAnimations(doc, "test.dae", options);
  EXPECT_FALSE(r.has_value()) << "read " << (r ? r->channels.size() : 0) << " channels";
  return r ? Error{} : r.error();
}

// The 1-based line where `needle` first occurs in `doc`.
int64_t LineOf(const std::string& doc, const std::string& needle) {
  const size_t at = doc.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + std::count(doc.begin(), doc.begin() + static_cast<ptrdiff_t>(at), '\n');
}

Eigen::Matrix4d LocalAt(const ColladaAnimations& a, int node, double t) {
  auto m = NodeLocalMatrixAt(a, node, t);
  EXPECT_TRUE(m.has_value()) << (m ? "" : m.error().ToString());
  return m ? *m : Eigen::Matrix4d::Zero();
}

double Value(const ColladaAnimations& a, size_t channel, double t, size_t k = 0) {
  if (channel >= a.channels.size()) {
    ADD_FAILURE() << "no channel " << channel;
    return NAN;
  }
  return EvaluateChannel(a.channels[channel], t).at(k);
}

// Targets ---------------------------------------------------------------------

TEST(ColladaAnimationTest, MemberSelectorsPickTheElementValues) {
  const std::string anims =
      Anim("a", "n/t.Y", "0 1", "5 7", 2, 1, "LINEAR LINEAR") +
      Anim("b", "n/r.ANGLE", "0 1", "0 90", 2, 1, "LINEAR LINEAR") +
      Anim("c", "n/m(0)(3)", "0 1", "0 10", 2, 1, "LINEAR LINEAR") +
      Anim("d", "n/t(2)", "0 1", "3 -3", 2, 1, "LINEAR LINEAR");
  const ColladaAnimations a = Read(Doc(anims, kNode));
  ASSERT_EQ(a.channels.size(), 4u);
  ASSERT_EQ(a.nodes.size(), 1u);
  EXPECT_EQ(a.nodes[0].channels, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(a.channels[0].element, 0);
  EXPECT_EQ(a.channels[0].first_value, 1);
  EXPECT_EQ(a.channels[1].element, 1);
  EXPECT_EQ(a.channels[1].first_value, 3);
  EXPECT_EQ(a.channels[2].element, 2);
  EXPECT_EQ(a.channels[2].first_value, 3);  // row 0, column 3
  EXPECT_EQ(a.channels[3].first_value, 2);
  EXPECT_EQ(a.channels[0].animation_id, "a");
  // At t = 0.5: translate (1, 6, 0), rotate 45 deg about Z, matrix
  // translation x 5. Local = T(1,6,0) * Rz(45) * T(5,0,0): the origin goes
  // to (1,6,0) + Rz(45) (5,0,0) = (1 + 5 cos45, 6 + 5 sin45, 0).
  const Eigen::Matrix4d m = LocalAt(a, 0, 0.5);
  const double c = std::cos(45 * kDeg);
  EXPECT_NEAR(m(0, 3), 1 + 5 * c, 1e-12);
  EXPECT_NEAR(m(1, 3), 6 + 5 * c, 1e-12);
  EXPECT_NEAR(m(2, 3), 0.0, 1e-12);
  EXPECT_NEAR(m(0, 0), c, 1e-12);
  EXPECT_NEAR(m(1, 0), c, 1e-12);
  // Only some channels: translate.Y alone at t = 1 leaves the rest as written.
  const std::vector<int> only_y{0};
  auto partial = NodeLocalMatrixAt(a, 0, 1.0, &only_y);
  ASSERT_TRUE(partial.has_value());
  EXPECT_NEAR((*partial)(0, 3), 1.0, 1e-12);
  EXPECT_NEAR((*partial)(1, 3), 7.0, 1e-12);
  EXPECT_NEAR((*partial)(2, 3), 3.0, 1e-12);
}

// A sid may itself hold a '.' (an NCName may): a last part that names an
// element whole is that element, before it is read as sid + selector, also
// when the element sits deeper than another with the shorter sid, and
// whichever of the nested nodes the channels target first.
TEST(ColladaAnimationTest, ASidWithADotIsTriedWholeFirst) {
  const std::string nodes =
      "<node id=\"n\" name=\"n\"><translate sid=\"t\">1 2 3</translate>"
      "<node id=\"c\" name=\"c\"><translate sid=\"t.X\">4 5 6</translate></node></node>";
  const std::string whole = Anim("whole", "n/t.X", "0 1", "0 0 0 1 1 1", 2, 3, "LINEAR LINEAR");
  const std::string y = Anim("y", "n/t.Y", "0 1", "5 7", 2, 1, "LINEAR LINEAR");
  const std::string z = Anim("z", "c/t.X.Z", "0 1", "8 9", 2, 1, "LINEAR LINEAR");
  for (const bool parent_first : {true, false}) {
    const ColladaAnimations a = Read(Doc(parent_first ? whole + y + z : z + y + whole, nodes));
    EXPECT_TRUE(a.notes.empty()) << a.notes.front();
    ASSERT_EQ(a.channels.size(), 3u);
    ASSERT_EQ(a.nodes.size(), 2u);
    const auto channel = [&](const std::string& target) -> const ColladaChannel& {
      for (const ColladaChannel& c : a.channels) {
        if (c.target == target) return c;
      }
      ADD_FAILURE() << "no channel " << target;
      return a.channels.front();
    };
    // n/t.X: the child's <translate sid="t.X">, all three values.
    EXPECT_EQ(channel("n/t.X").node, 1) << parent_first;
    EXPECT_EQ(channel("n/t.X").element, 0);
    EXPECT_EQ(channel("n/t.X").first_value, 0);
    EXPECT_EQ(channel("n/t.X").value_count, 3);
    // n/t.Y: no sid "t.Y", so <translate sid="t">'s Y.
    EXPECT_EQ(channel("n/t.Y").node, 0) << parent_first;
    EXPECT_EQ(channel("n/t.Y").first_value, 1);
    EXPECT_EQ(channel("n/t.Y").value_count, 1);
    // c/t.X.Z: "t.X" with the selector ".Z".
    EXPECT_EQ(channel("c/t.X.Z").node, 1) << parent_first;
    EXPECT_EQ(channel("c/t.X.Z").first_value, 2);
    EXPECT_EQ(channel("c/t.X.Z").value_count, 1);
  }
}

// Every part of a target path may hold a '.': "n/k.1/t.X" is the sid "k.1"
// below n, then "t" with ".X" below that.
TEST(ColladaAnimationTest, EveryPathPartMayHoldADot) {
  const std::string nodes =
      "<node id=\"n\" name=\"n\"><node sid=\"k.1\" name=\"k\">"
      "<translate sid=\"t\">1 2 3</translate></node></node>";
  const ColladaAnimations a =
      Read(Doc(Anim("x", "n/k.1/t.X", "0 1", "5 7", 2, 1, "LINEAR LINEAR"), nodes));
  EXPECT_TRUE(a.notes.empty()) << a.notes.front();
  ASSERT_EQ(a.channels.size(), 1u);
  ASSERT_EQ(a.nodes.size(), 2u);
  EXPECT_EQ(a.channels[0].node, 1);
  EXPECT_EQ(a.channels[0].element, 0);
  EXPECT_EQ(a.channels[0].first_value, 0);
  EXPECT_EQ(a.channels[0].value_count, 1);
}

// Sources shared between inputs: each input still reads all of its numbers
// (the reader moves an OUTPUT's numbers into its first channel and copies
// them back for a later reader of the same source).
TEST(ColladaAnimationTest, SharedSourcesReadTheSameNumbersForEveryInput) {
  const std::string shared =
      "<animation id=\"s\">" + FloatSource("times", "0 1 2", 3) +
      FloatSource("values", "0.5 1.5 2.5", 3) + NameSource("interp", "LINEAR LINEAR BEZIER", 3) +
      // Two channels share INPUT, OUTPUT and INTERPOLATION.
      "<sampler id=\"s1\"><input semantic=\"INPUT\" source=\"#times\"/>"
      "<input semantic=\"OUTPUT\" source=\"#values\"/>"
      "<input semantic=\"INTERPOLATION\" source=\"#interp\"/></sampler>"
      "<channel source=\"#s1\" target=\"n/t.X\"/><channel source=\"#s1\" target=\"n/t.Y\"/>"
      // A third uses the same OUTPUT as its INPUT, its OUTPUT and both 1-D
      // tangents.
      "<sampler id=\"s2\"><input semantic=\"INPUT\" source=\"#values\"/>"
      "<input semantic=\"OUTPUT\" source=\"#values\"/>"
      "<input semantic=\"INTERPOLATION\" source=\"#interp\"/>"
      "<input semantic=\"IN_TANGENT\" source=\"#values\"/>"
      "<input semantic=\"OUT_TANGENT\" source=\"#values\"/></sampler>"
      "<channel source=\"#s2\" target=\"n/t.Z\"/></animation>";
  const ColladaAnimations a = Read(Doc(shared, kNode));
  ASSERT_EQ(a.channels.size(), 3u);
  for (const ColladaChannel& c : a.channels) {
    SCOPED_TRACE(c.target);
    EXPECT_EQ(c.values, (std::vector<double>{0.5, 1.5, 2.5}));
  }
  EXPECT_EQ(a.channels[0].times_s, (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(a.channels[1].times_s, (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(a.channels[2].times_s, (std::vector<double>{0.5, 1.5, 2.5}));
  // 1-D tangents of channel 2 at key 1 (t 1.5, v 1.5, tangent 1.5): in
  // ((0.5 + 2 * 1.5) / 3, 1.5 - 1.5), out ((2.5 + 2 * 1.5) / 3, 1.5 + 1.5).
  const ColladaChannel& z = a.channels[2];
  ASSERT_EQ(z.in_tangents.size(), 6u);
  EXPECT_DOUBLE_EQ(z.in_tangents[2], 3.5 / 3.0);
  EXPECT_DOUBLE_EQ(z.in_tangents[3], 0.0);
  EXPECT_DOUBLE_EQ(z.out_tangents[2], 5.5 / 3.0);
  EXPECT_DOUBLE_EQ(z.out_tangents[3], 3.0);
}

// Nodes live in the node trees of visual scenes and <library_nodes>; the
// reader walks nothing else (a broken node elsewhere is no error either),
// and a channel of a node misplaced elsewhere says so: in another library,
// in a node's <extra>, in a <library_visual_scenes> outside any
// <visual_scene>.
TEST(ColladaAnimationTest, NodesOutsideTheNodeTreesAreNotRead) {
  const std::string misplaced[] = {
      "<library_geometries><geometry id=\"g\"><node id=\"odd\">"
      "<translate sid=\"t\">0 0 0</translate><rotate>x</rotate></node></geometry>"
      "</library_geometries>",
      "<library_nodes><node id=\"holder\"><extra><technique profile=\"x\">"
      "<node id=\"odd\"><translate sid=\"t\">0 0 0</translate><rotate>x</rotate></node>"
      "</technique></extra></node></library_nodes>",
      "<library_visual_scenes><node id=\"odd\"><translate sid=\"t\">0 0 0</translate>"
      "<rotate>x</rotate></node></library_visual_scenes>",
  };
  for (const std::string& odd : misplaced) {
    const std::string doc =
        Doc(Anim("a", "odd/t.X", "0 1", "0 1", 2, 1, "LINEAR LINEAR"), kNode, odd);
    const ColladaAnimations a = Read(doc);
    EXPECT_TRUE(a.channels.empty()) << odd;
    for (const ColladaNode& n : a.nodes) EXPECT_NE(n.id, "odd") << odd;
    ASSERT_FALSE(a.notes.empty()) << odd;
    EXPECT_NE(a.notes.back().find("outside the node trees of <library_visual_scenes> and "
                                  "<library_nodes>"),
              std::string::npos)
        << a.notes.back();
  }
}

TEST(ColladaAnimationTest, WholeValueTargetsNeedTheElementStride) {
  // A whole matrix (16 values per key, row-major) and a whole translate.
  const std::string anims =
      Anim("m", "n/m", "0 1",
           "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1  1 0 0 4 0 1 0 0 0 0 1 0 0 0 0 1", 2, 16,
           "LINEAR LINEAR") +
      Anim("t", "n/t", "0 2", "0 0 0 2 4 6", 2, 3, "LINEAR LINEAR");
  const ColladaAnimations a = Read(Doc(anims, kNode));
  ASSERT_EQ(a.channels.size(), 2u);
  EXPECT_EQ(a.channels[0].value_count, 16);
  EXPECT_EQ(a.channels[1].value_count, 3);
  // t = 1: translate half way, (1, 2, 3); the matrix at its last key,
  // translation x 4: origin at (5, 2, 3). At t = 0.5: (0.5, 1, 1.5) + (2, 0, 0).
  const Eigen::Matrix4d m = LocalAt(a, 0, 1.0);
  EXPECT_NEAR(m(0, 3), 5.0, 1e-12);
  EXPECT_NEAR(m(1, 3), 2.0, 1e-12);
  EXPECT_NEAR(m(2, 3), 3.0, 1e-12);
  const Eigen::Matrix4d h = LocalAt(a, 0, 0.5);
  EXPECT_NEAR(h(0, 3), 2.5, 1e-12);
  EXPECT_NEAR(h(1, 3), 1.0, 1e-12);
  EXPECT_NEAR(h(2, 3), 1.5, 1e-12);
  EXPECT_DOUBLE_EQ(a.start_s, 0.0);
  EXPECT_DOUBLE_EQ(a.end_s, 2.0);
}

// Interpolation ---------------------------------------------------------------

// Interpolation names are read through their accessor: only the names it
// selects (offset, stride) count, and an unknown one among them is the
// error, by name and key.
TEST(ColladaAnimationTest, InterpolationNamesComeThroughTheAccessor) {
  const auto through_accessor = [](const std::string& names) {
    std::string a = Anim("s", "n/t.X", "1 2", "10 20", 2, 1, "LINEAR LINEAR");
    const std::string from =
        "<Name_array id=\"s-interp-a\" count=\"2\">LINEAR LINEAR</Name_array>"
        "<technique_common><accessor source=\"#s-interp-a\" count=\"2\">";
    const std::string to = "<Name_array id=\"s-interp-a\" count=\"5\">" + names +
                           "</Name_array><technique_common><accessor source=\"#s-interp-a\" "
                           "count=\"2\" offset=\"1\" stride=\"2\">";
    const size_t at = a.find(from);
    EXPECT_NE(at, std::string::npos);
    if (at != std::string::npos) a.replace(at, from.size(), to);
    return Doc(a, kNode);
  };
  const ColladaAnimations a = Read(through_accessor(" CARDINAL STEP X\nLINEAR Y "));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_EQ(a.channels[0].interpolations,
            (std::vector<ColladaInterpolation>{ColladaInterpolation::kStep,
                                               ColladaInterpolation::kLinear}));
  const Error e = ReadError(through_accessor("CARDINAL STEP X BSPLINE Y"));
  EXPECT_EQ(e.code, ErrorCode::kUnsupported);
  EXPECT_NE(e.message.find("interpolation \"BSPLINE\" (key 1) is not supported"),
            std::string::npos)
      << e.message;
}

TEST(ColladaAnimationTest, LinearAndStepHoldTheEndsAndInterpolate) {
  const std::string anims =
      Anim("l", "n/t.X", "1 2 4", "10 20 0", 3, 1, "LINEAR LINEAR LINEAR") +
      Anim("s", "n/t.Y", "1 2 4", "10 20 0", 3, 1, "STEP STEP STEP");
  const ColladaAnimations a = Read(Doc(anims, kNode));
  ASSERT_EQ(a.channels.size(), 2u);
  EXPECT_EQ(a.channels[0].times_s, (std::vector<double>{1, 2, 4}));
  EXPECT_DOUBLE_EQ(Value(a, 0, 0.0), 10.0);   // before the first key
  EXPECT_DOUBLE_EQ(Value(a, 0, 1.5), 15.0);
  EXPECT_DOUBLE_EQ(Value(a, 0, 3.0), 10.0);   // half way from 20 to 0
  EXPECT_DOUBLE_EQ(Value(a, 0, 9.0), 0.0);    // after the last key
  EXPECT_DOUBLE_EQ(Value(a, 1, 1.999), 10.0);
  EXPECT_DOUBLE_EQ(Value(a, 1, 2.0), 20.0);
  EXPECT_DOUBLE_EQ(Value(a, 1, 3.9), 20.0);
  EXPECT_DOUBLE_EQ(Value(a, 1, 4.0), 0.0);
}

TEST(ColladaAnimationTest, AnglesBeyond180AreKeptAsWritten) {
  // rotate.ANGLE 0 -> 720 over one second spins twice: 90 deg at 1/8 s,
  // 180 at 1/4, a full turn (identity) at 1/2; never the short way round.
  const ColladaAnimations a =
      Read(Doc(Anim("r", "n/r.ANGLE", "0 1", "0 720", 2, 1, "LINEAR LINEAR"), kNode));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_DOUBLE_EQ(Value(a, 0, 0.75), 540.0);
  const Eigen::Matrix4d q = LocalAt(a, 0, 0.125);
  EXPECT_NEAR(q(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(q(1, 0), 1.0, 1e-12);
  EXPECT_NEAR(LocalAt(a, 0, 0.25)(0, 0), -1.0, 1e-12);
  EXPECT_NEAR(LocalAt(a, 0, 0.5)(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(LocalAt(a, 0, 0.625)(1, 0), 1.0, 1e-12);  // 450 deg
}

TEST(ColladaAnimationTest, BezierWith2DTangentsIsSolvedForTime) {
  // One segment (0 s, 0) -> (1 s, 1) with control points C0 = (0.5, 0) and
  // C1 = (0.5, 1): X(s) = 1.5 s (1-s)^2 + 1.5 s^2 (1-s) + s^3
  // = 1.5 s - 1.5 s^2 + s^3 and Y(s) = 3 s^2 (1-s) + s^3. At s = 0.5 both
  // are 0.5. At t = 0.25 taking s = t would give Y(0.25) = 0.15625; the
  // curve's value is Y at the root of s^3 - 1.5 s^2 + 1.5 s - 0.25 = 0.
  const ColladaAnimations a = Read(Doc(
      Anim("b", "n/t.X", "0 1", "0 1", 2, 1, "BEZIER BEZIER", "-1 0 0.5 1", "0.5 0 2 1", 2),
      kNode));
  ASSERT_EQ(a.channels.size(), 1u);
  ASSERT_EQ(a.channels[0].out_tangents.size(), 4u);
  EXPECT_DOUBLE_EQ(Value(a, 0, 0.0), 0.0);
  EXPECT_NEAR(Value(a, 0, 0.5), 0.5, 1e-15);
  // Solve s^3 - 1.5 s^2 + 1.5 s - 0.25 = 0 by Newton here, independently.
  double s = 0.25;
  for (int i = 0; i < 50; ++i) {
    s -= (s * s * s - 1.5 * s * s + 1.5 * s - 0.25) / (3 * s * s - 3 * s + 1.5);
  }
  const double expected = 3 * s * s * (1 - s) + s * s * s;
  EXPECT_NEAR(Value(a, 0, 0.25), expected, 1e-14);
  EXPECT_GT(std::abs(expected - 0.15625), 1e-3);  // the solve matters
  EXPECT_DOUBLE_EQ(Value(a, 0, 1.0), 1.0);
}

TEST(ColladaAnimationTest, BezierWith1DTangentsAreOffsetsAtTheThirds) {
  // 1-D tangents (stride = OUTPUT stride), FCollada's reading: C0 = (2/3,
  // 0 + 3), C1 = (4/3, 6 - 3) for keys (0, 0), (2, 6). The control times are
  // at the thirds, so s = t/2. At t = 1 (s = 1/2):
  // Y = (0 + 3*3 + 3*3 + 6)/8 = 3; at t = 0.5 (s = 0.25):
  // 3 (0.75)^2 (0.25) 3 + 3 (0.75)(0.25)^2 3 + (0.25)^3 6 = 1.265625 +
  // 0.421875 + 0.09375 = 1.78125.
  const ColladaAnimations a = Read(Doc(
      Anim("b", "n/t.X", "0 2", "0 6", 2, 1, "BEZIER BEZIER", "9 3", "3 9", 1), kNode));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_NEAR(Value(a, 0, 1.0), 3.0, 1e-14);
  EXPECT_NEAR(Value(a, 0, 0.5), 1.78125, 1e-14);
}

TEST(ColladaAnimationTest, HermiteMatchesTheEquivalentBezier) {
  // HERMITE with the same control points as a thirds-spaced BEZIER gives the
  // same cubic: value 1.78125 at t = 0.5 as above.
  const ColladaAnimations a = Read(Doc(
      Anim("h", "n/t.X", "0 2", "0 6", 2, 1, "HERMITE HERMITE", "9 3", "3 9", 1), kNode));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_EQ(a.channels[0].interpolations[0], ColladaInterpolation::kHermite);
  EXPECT_NEAR(Value(a, 0, 0.5), 1.78125, 1e-13);
  EXPECT_NEAR(Value(a, 0, 2.0), 6.0, 1e-13);
}

TEST(ColladaAnimationTest, TwoDTangentsComeInTimeValuePairsPerValue) {
  // A whole translate (3 values) with 2-D tangents (stride 6: t, v per
  // value). Control points on the straight line from (0, v0) to (1, v1)
  // make the curve linear: (1.5, 3, 4.5) at t = 0.5 for keys (0, 0, 0) and
  // (3, 6, 9).
  const std::string in = "0 0 0 0 0 0  0.6666666666666666 2 0.6666666666666666 4 "
                         "0.6666666666666666 6";
  const std::string out = "0.3333333333333333 1 0.3333333333333333 2 0.3333333333333333 3"
                          "  2 0 2 0 2 0";
  const ColladaAnimations a = Read(Doc(
      Anim("b", "n/t", "0 1", "0 0 0 3 6 9", 2, 3, "BEZIER BEZIER", in, out, 6), kNode));
  ASSERT_EQ(a.channels.size(), 1u);
  const std::vector<double> v = EvaluateChannel(a.channels[0], 0.5);
  EXPECT_NEAR(v[0], 1.5, 1e-12);
  EXPECT_NEAR(v[1], 3.0, 1e-12);
  EXPECT_NEAR(v[2], 4.5, 1e-12);
  // A tangent stride that is neither 1-D (3) nor 2-D (6) is an error.
  const Error e = ReadError(Doc(
      Anim("b", "n/t", "0 1", "0 0 0 3 6 9", 2, 3, "BEZIER BEZIER", "0 0 0 0 0 0 0 0",
           "0 0 0 0 0 0 0 0", 4),
      kNode));
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_NE(e.message.find("the IN_TANGENT source has stride 4; a channel of 3 value(s) needs 3 "
                           "(1-D tangents) or 6"),
            std::string::npos)
      << e.ToString();
}

TEST(ColladaAnimationTest, JointsPlacedByInstanceNodeAnimateOnTheirRestPlacement) {
  // The joint lives in <library_nodes>; the scene places it under a node
  // translated by (1, 0, 0). Its rotate animates 0 -> 90 deg about Z.
  const std::string library =
      "<library_nodes><node id=\"arm\" name=\"arm\" type=\"JOINT\">"
      "<rotate sid=\"r\">0 0 1 0</rotate></node></library_nodes>";
  const std::string nodes =
      "<node id=\"holder\"><translate>1 0 0</translate><instance_node url=\"#arm\"/></node>";
  const std::string doc =
      Doc(Anim("r", "arm/r.ANGLE", "0 1", "0 90", 2, 1, "LINEAR LINEAR"), nodes, library);
  auto collada = ReadColladaSkeleton(doc, "test.dae");
  ASSERT_TRUE(collada.has_value()) << collada.error().ToString();
  auto skeleton = BuildSkeleton(collada->skeleton);
  ASSERT_TRUE(skeleton.has_value());
  const ColladaAnimations a = Read(doc);
  EXPECT_FALSE(a.nodes[static_cast<size_t>(a.channels[0].node)].in_visual_scene);
  auto pose = ColladaPoseAt(*collada, *skeleton, a, 1.0);
  ASSERT_TRUE(pose.has_value()) << pose.error().ToString();
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), 90 * kDeg), pose->local_rotations[0], 1e-12);
  EXPECT_VEC3_NEAR(Vec3(1, 0, 0), pose->root_translation_m, 1e-12);
}

TEST(ColladaAnimationTest, WhitespaceAroundNumberListsIsAccepted) {
  const ColladaAnimations a = Read(Doc(
      Anim("w", "n/t.X", "  0\n 1  ", "\t 2 4 \n", 2, 1, " LINEAR  LINEAR "), kNode));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_DOUBLE_EQ(Value(a, 0, 0.5), 3.0);
}

// Nesting and clips -------------------------------------------------------------

TEST(ColladaAnimationTest, NestedAnimationsAndClips) {
  const std::string anims =
      "<animation id=\"outer\"><animation id=\"mid\">" +
      Anim("x", "n/t.X", "0 1", "0 1", 2, 1, "LINEAR LINEAR") +
      "<animation>" + Anim("y", "n/t.Y", "0 1", "0 1", 2, 1, "LINEAR LINEAR") +
      "</animation></animation></animation>" +
      Anim("z", "n/t.Z", "0 3", "0 1", 2, 1, "LINEAR LINEAR");
  const std::string clips =
      "<library_animation_clips>"
      "<animation_clip id=\"c1\" name=\"wave\" start=\"0.5\" end=\"1\">"
      "<instance_animation url=\"#outer\"/></animation_clip>"
      "<animation_clip id=\"c2\" start=\"0\" end=\"3\">"
      "<instance_animation url=\"#z\"/><instance_animation url=\"#y\"/></animation_clip>"
      "</library_animation_clips>";
  const ColladaAnimations a = Read(Doc(anims, kNode, clips));
  ASSERT_EQ(a.channels.size(), 3u);
  ASSERT_EQ(a.clips.size(), 2u);
  EXPECT_EQ(a.clips[0].name, "wave");
  EXPECT_EQ(a.clips[0].id, "c1");
  EXPECT_DOUBLE_EQ(a.clips[0].start_s, 0.5);
  EXPECT_DOUBLE_EQ(a.clips[0].end_s, 1.0);
  EXPECT_EQ(a.clips[0].channels, (std::vector<int>{0, 1}));
  EXPECT_EQ(a.clips[1].channels, (std::vector<int>{1, 2}));
  EXPECT_EQ(a.clips[1].animation_urls, (std::vector<std::string>{"#z", "#y"}));
}

TEST(ColladaAnimationTest, NestingBeyondTheLimitIsUnsupported) {
  std::string anims = Anim("leaf", "n/t.X", "0 1", "0 1", 2, 1, "LINEAR LINEAR");
  for (int i = 0; i < 20; ++i) anims = "<animation>" + anims + "</animation>";
  EXPECT_EQ(Read(Doc(anims, kNode)).channels.size(), 1u);
  ColladaAnimationOptions options;
  options.max_depth = 10;
  const Error e = ReadError(Doc(anims, kNode), options);
  EXPECT_EQ(e.code, ErrorCode::kUnsupported);
  EXPECT_NE(e.message.find("deeper than 10"), std::string::npos) << e.message;
}

// Errors ------------------------------------------------------------------------

struct ErrorCase {
  const char* name;
  std::string doc;
  ErrorCode code;
  const char* message;
  const char* path;    // a piece of the element path
  const char* line_of; // text whose line the error has
};

TEST(ColladaAnimationTest, ErrorsArePreciseAndLocated) {
  const std::string ok = Anim("a", "n/t.X", "0 1", "0 1", 2, 1, "LINEAR LINEAR");
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
    return s;
  };
  const std::vector<ErrorCase> cases = {
      {"broken #sampler", Doc(replace(ok, "source=\"#a-s\"", "source=\"#nope\""), kNode),
       ErrorCode::kParse, "<channel source=\"#nope\"> names no <sampler>", "/channel",
       "<channel"},
      {"broken #source",
       Doc(replace(ok, "source=\"#a-out\"", "source=\"#gone\""), kNode), ErrorCode::kParse,
       "<input semantic=\"OUTPUT\" source=\"#gone\"> names no <source>", "sampler[1]/input[2]",
       "source=\"#gone\""},
      {"broken #array",
       Doc(replace(ok, "source=\"#a-out-a\"", "source=\"#a-in\""), kNode), ErrorCode::kParse,
       "names no <float_array>", "accessor", "source=\"#a-in\" count"},
      {"accessor count beyond its array",
       Doc(replace(ok, "id=\"a-out-a\" count=\"2\">0 1<", "id=\"a-out-a\" count=\"2\">0<"),
           kNode),
       ErrorCode::kParse, "needs more values than its <float_array> holds (1)", "accessor",
       "source=\"#a-out-a\""},
      {"OUTPUT stride does not fit the target",
       Doc(Anim("a", "n/t", "0 1", "0 1", 2, 1, "LINEAR LINEAR"), kNode), ErrorCode::kParse,
       "sets 3 value(s); its OUTPUT source has stride 1", "/channel", "<channel"},
      {"INPUT times decrease",
       Doc(Anim("a", "n/t.X", "0 2 1", "0 1 2", 3, 1, "LINEAR LINEAR LINEAR"), kNode),
       ErrorCode::kParse, "INPUT times decrease: key 2 at 1 s comes after 2 s",
       "source[1]/float_array", "<float_array id=\"a-in-a\""},
      {"target id names nothing", Doc(replace(ok, "n/t.X", "ghost/t.X"), kNode),
       ErrorCode::kParse, "no element has the id \"ghost\"", "/channel", "<channel"},
      {"target sid names nothing", Doc(replace(ok, "n/t.X", "n/q.X"), kNode),
       ErrorCode::kParse, "no element with sid \"q\" below the element with id \"n\"",
       "/channel", "<channel"},
      {"unknown interpolation",
       Doc(replace(ok, "LINEAR LINEAR", "LINEAR CARDINAL"), kNode), ErrorCode::kUnsupported,
       "interpolation \"CARDINAL\" (key 1) is not supported", "Name_array", "<Name_array"},
      {"unknown member", Doc(replace(ok, "n/t.X", "n/t.Q"), kNode), ErrorCode::kUnsupported,
       "the member selector \".Q\" is not one posebridge reads", "/channel", "<channel"},
      {"ANGLE of a translate", Doc(replace(ok, "n/t.X", "n/t.ANGLE"), kNode),
       ErrorCode::kUnsupported, ".ANGLE belongs to <rotate>, not <translate>", "/channel",
       "<channel"},
      {"matrix element out of 4x4", Doc(replace(ok, "n/t.X", "n/m(4)(0)"), kNode),
       ErrorCode::kUnsupported, "lies outside the 4x4 matrix", "/channel", "<channel"},
      {"non-finite key", Doc(replace(ok, ">0 1</float_array>", ">0 inf</float_array>"), kNode),
       ErrorCode::kParse, "\"inf\" is not a finite number", "float_array", "<float_array"},
      {"short element in a node nothing places",
       Doc(ok, kNode,
           "<library_nodes><node id=\"spare\"><rotate>0 0 1</rotate></node></library_nodes>"),
       ErrorCode::kParse, "<rotate> needs 4 numbers, has 3", "library_nodes[1]/node[1]/rotate[1]",
       "<rotate>0 0 1</rotate>"},
      {"bad number in a later node",
       Doc(ok, kNode + "<node id=\"b\"><translate>0 0 0</translate><scale>1 x 1</scale></node>"),
       ErrorCode::kParse, "<scale>: \"x\" is not a finite number", "node[2]/scale[1]",
       "<scale>"},
      {"clip names no animation",
       Doc(ok, kNode,
           "<library_animation_clips><animation_clip start=\"0\" end=\"1\">"
           "<instance_animation url=\"#nothing\"/></animation_clip></library_animation_clips>"),
       ErrorCode::kParse, "<instance_animation url=\"#nothing\"> names no <animation>",
       "instance_animation", "<instance_animation"},
  };
  for (const ErrorCase& c : cases) {
    SCOPED_TRACE(c.name);
    const Error e = ReadError(c.doc);
    EXPECT_EQ(e.code, c.code) << e.ToString();
    EXPECT_EQ(e.file, "test.dae");
    EXPECT_NE(e.message.find(c.message), std::string::npos) << e.ToString();
    EXPECT_NE(e.element_path.find(c.path), std::string::npos) << e.element_path;
    EXPECT_GT(e.line, 0) << e.ToString();
    EXPECT_GT(e.column, 0) << e.ToString();
    if (c.line_of != nullptr) {
      EXPECT_EQ(e.line, LineOf(c.doc, c.line_of)) << e.ToString();
    }
  }
}

TEST(ColladaAnimationTest, KeyCountsThatDifferNameBothCounts) {
  // OUTPUT with 3 keys under an INPUT of 2.
  std::string a = Anim("a", "n/t.X", "0 1", "0 1", 2, 1, "LINEAR LINEAR");
  const std::string from = FloatSource("a-out", "0 1", 2);
  a.replace(a.find(from), from.size(), FloatSource("a-out", "0 1 2", 3));
  const Error e = ReadError(Doc(a, kNode));
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_NE(e.message.find("the OUTPUT source has 3 keys; INPUT has 2"), std::string::npos)
      << e.ToString();
  EXPECT_NE(e.element_path.find("sampler[1]/input[2]"), std::string::npos) << e.element_path;
}

TEST(ColladaAnimationTest, NonNodeTargetsAreNotedNotFatal) {
  const std::string light =
      "<library_lights><light id=\"sun\"><technique_common><point>"
      "<color sid=\"color\">1 1 1</color></point></technique_common></light></library_lights>";
  const ColladaAnimations a = Read(Doc(
      Anim("a", "sun/color", "0 1", "0 0 0 1 1 1", 2, 3, "LINEAR LINEAR"), kNode, light));
  EXPECT_TRUE(a.channels.empty());
  ASSERT_EQ(a.notes.size(), 1u);
  EXPECT_NE(a.notes[0].find("animates a <light>"), std::string::npos) << a.notes[0];
}

TEST(ColladaAnimationTest, MissingInterpolationIsLinearWithANote) {
  std::string anim = Anim("a", "n/t.X", "0 1", "0 4", 2, 1, "LINEAR LINEAR");
  const std::string input = "<input semantic=\"INTERPOLATION\" source=\"#a-interp\"/>";
  anim.erase(anim.find(input), input.size());
  const ColladaAnimations a = Read(Doc(anim, kNode));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_DOUBLE_EQ(Value(a, 0, 0.25), 1.0);
  ASSERT_EQ(a.notes.size(), 1u);
  EXPECT_NE(a.notes[0].find("no INTERPOLATION input"), std::string::npos) << a.notes[0];
  // Without OUTPUT the sampler is an error at the sampler.
  std::string no_output = Anim("a", "n/t.X", "0 1", "0 4", 2, 1, "LINEAR LINEAR");
  const std::string output = "<input semantic=\"OUTPUT\" source=\"#a-out\"/>";
  no_output.erase(no_output.find(output), output.size());
  const Error e = ReadError(Doc(no_output, kNode));
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_NE(e.message.find("<sampler id=\"a-s\"> has no <input semantic=\"OUTPUT\">"),
            std::string::npos)
      << e.ToString();
  EXPECT_NE(e.element_path.find("/sampler[1]"), std::string::npos) << e.element_path;
}

TEST(ColladaAnimationTest, DegenerateAnimatedValueFailsWhenEvaluated) {
  // rotate.X animated from 1 to 0 with Y = Z = 0: a zero axis at t = 1 with
  // a non-zero angle.
  const std::string node =
      "<node id=\"n\"><rotate sid=\"r\">1 0 0 30</rotate></node>";
  const ColladaAnimations a =
      Read(Doc(Anim("a", "n/r.X", "0 1", "1 0", 2, 1, "LINEAR LINEAR"), node));
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_TRUE(NodeLocalMatrixAt(a, 0, 0.5).has_value());
  auto m = NodeLocalMatrixAt(a, 0, 1.0);
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().code, ErrorCode::kParse);
  EXPECT_EQ(m.error().file, "test.dae");
  EXPECT_EQ(m.error().line, LineOf(Doc(Anim("a", "n/r.X", "0 1", "1 0", 2, 1, "LINEAR LINEAR"), node), "<rotate"));
  EXPECT_NE(m.error().message.find("<rotate> has a zero axis"), std::string::npos);
}

TEST(ColladaAnimationTest, HostileLimits) {
  ColladaAnimationOptions options;
  options.max_keys = 5;
  const Error e = ReadError(
      Doc(Anim("a", "n/t.X", "0 1 2", "0 1 2", 3, 1, "LINEAR LINEAR LINEAR"), kNode), options);
  EXPECT_EQ(e.code, ErrorCode::kUnsupported);
  EXPECT_NE(e.message.find("more than 5 keys"), std::string::npos) << e.message;
  // Exactly at the limit: INPUT, OUTPUT and INTERPOLATION hold 3 values each.
  const std::string doc =
      Doc(Anim("a", "n/t.X", "0 1 2", "0 1 2", 3, 1, "LINEAR LINEAR LINEAR"), kNode);
  options.max_keys = 9;
  EXPECT_TRUE(ReadColladaAnimations(doc, "test.dae", options).has_value());
  options.max_keys = 8;
  EXPECT_FALSE(ReadColladaAnimations(doc, "test.dae", options).has_value());
}

// Poses -----------------------------------------------------------------------

TEST(ColladaAnimationTest, PosesOfASkeletonInModelSpace) {
  // Z_UP, centimetres. Root joint "hip" at (0, 0, 100) cm with rotateZ
  // animated 0 -> 90 deg over 1 s; child "knee" 50 cm along X with its own
  // rotateY animated 0 -> 30 deg.
  const std::string nodes =
      "<node id=\"hip\" name=\"hip\" sid=\"hip\" type=\"JOINT\">"
      "<translate sid=\"translate\">0 0 100</translate>"
      "<rotate sid=\"rotateZ\">0 0 1 0</rotate>"
      "<node id=\"knee\" name=\"knee\" sid=\"knee\" type=\"JOINT\">"
      "<translate sid=\"translate\">50 0 0</translate>"
      "<rotate sid=\"rotateY\">0 1 0 0</rotate></node></node>";
  const std::string anims =
      Anim("h", "hip/rotateZ.ANGLE", "0 1", "0 90", 2, 1, "LINEAR LINEAR") +
      Anim("k", "knee/rotateY.ANGLE", "0 1", "0 30", 2, 1, "LINEAR LINEAR") +
      Anim("t", "hip/translate", "0 1", "0 0 100 10 0 100", 2, 3, "LINEAR LINEAR");
  const std::string doc =
      Doc(anims, nodes, "", "<unit meter=\"0.01\"/><up_axis>Z_UP</up_axis>");
  auto collada = ReadColladaSkeleton(doc, "test.dae");
  ASSERT_TRUE(collada.has_value()) << collada.error().ToString();
  auto skeleton = BuildSkeleton(collada->skeleton);
  ASSERT_TRUE(skeleton.has_value());
  const ColladaAnimations a = Read(doc);
  ColladaSampleOptions options;
  options.fps = 2.0;
  auto sampled = SampleColladaAnimation(*collada, *skeleton, a, options);
  ASSERT_TRUE(sampled.has_value()) << sampled.error().ToString();
  EXPECT_EQ(sampled->times_s, (std::vector<double>{0.0, 0.5, 1.0}));
  ASSERT_EQ(sampled->poses.size(), 3u);
  EXPECT_EQ(sampled->animated_joints, (std::vector<std::string>{"hip", "knee"}));
  // Document Z up is model Y up: the root's model rotation is the axis
  // change A (-90 deg about X, taking document Z to model Y) times its
  // document rotation, A Rz(45) = Ry(45) A at t = 0.5. The knee's rotation
  // relative to the hip is its own rotateY, 15 deg about +Y of the hip's
  // frame. The hip translation (5, 0, 100) cm is model (0.05, 1, 0) m.
  const Pose& half = sampled->poses[1];
  const Quat axes = AxisAngle(Vec3::UnitX(), -90 * kDeg);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitY(), 45 * kDeg) * axes, half.local_rotations[0], 1e-12);
  EXPECT_QUAT_NEAR(axes * AxisAngle(Vec3::UnitZ(), 45 * kDeg), half.local_rotations[0], 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitY(), 15 * kDeg), half.local_rotations[1], 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0.05, 1.0, 0.0), half.root_translation_m, 1e-12);
  // At t = 0 the pose is the rest pose.
  const Pose rest = Pose::Rest(*skeleton);
  for (int j = 0; j < 2; ++j) {
    EXPECT_QUAT_NEAR(rest.local_rotations[static_cast<size_t>(j)],
                     sampled->poses[0].local_rotations[static_cast<size_t>(j)], 1e-12);
  }
  // A skeleton that is not the document's is refused.
  const Skeleton other = DefaultHumanoid();
  auto refused = ColladaPoseAt(*collada, other, a, 0.0);
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  // An unknown clip is kNotFound.
  options.clip = "nope";
  auto missing = SampleColladaAnimation(*collada, *skeleton, a, options);
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

TEST(ColladaAnimationTest, AnimatedNonJointParentMovesTheJoint) {
  // A NODE "rig" above the root joint, rotated 90 deg about Y at t = 1: the
  // joint's model rotation includes it.
  const std::string nodes =
      "<node id=\"rig\"><rotate sid=\"r\">0 1 0 0</rotate>"
      "<node id=\"root\" name=\"root\" type=\"JOINT\"><translate>1 0 0</translate></node>"
      "</node>";
  const std::string doc =
      Doc(Anim("r", "rig/r.ANGLE", "0 1", "0 90", 2, 1, "LINEAR LINEAR"), nodes);
  auto collada = ReadColladaSkeleton(doc, "test.dae");
  ASSERT_TRUE(collada.has_value()) << collada.error().ToString();
  auto skeleton = BuildSkeleton(collada->skeleton);
  ASSERT_TRUE(skeleton.has_value());
  const ColladaAnimations a = Read(doc);
  auto pose = ColladaPoseAt(*collada, *skeleton, a, 1.0);
  ASSERT_TRUE(pose.has_value()) << pose.error().ToString();
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitY(), 90 * kDeg), pose->local_rotations[0], 1e-12);
  // Ry(90) takes (1, 0, 0) to (0, 0, -1).
  EXPECT_VEC3_NEAR(Vec3(0, 0, -1), pose->root_translation_m, 1e-12);
}

// Round trip through posebridge's writer ------------------------------------------

TEST(ColladaAnimationTest, OurOwnExportReadsBackAtEveryKeyTime) {
  const Skeleton s = DefaultHumanoid();
  KeyPoseTrack track;
  const double times[] = {0.0, 0.4, 1.0};
  const double amounts[] = {0.0, 1.1, -0.9};
  for (int k = 0; k < 3; ++k) {
    KeyPose key;
    key.time_s = times[k];
    key.frame = static_cast<int64_t>(std::lround(times[k] * 25.0));
    key.pose = Pose::Rest(s);
    for (int j = 0; j < s.num_joints(); ++j) {
      // Every joint turns, about an axis of its own.
      const Vec3 axis = Vec3(1.0 + j % 3, 0.5 * (j % 5) - 1.0, 0.3 * j + 0.1).normalized();
      key.pose.local_rotations[static_cast<size_t>(j)] =
          s.rest_locals()[static_cast<size_t>(j)].rotation *
          AxisAngle(axis, amounts[k] * (0.3 + 0.05 * (j % 7)));
    }
    key.pose.root_translation_m += Vec3(0.1, -0.05, 0.2) * amounts[k];
    ASSERT_TRUE(track.Insert(s, key).has_value());
  }
  ColladaExportOptions export_options;
  export_options.fps = 25.0;
  auto text = WriteColladaAnimation(s, track, export_options);
  ASSERT_TRUE(text.has_value()) << text.error().ToString();
  auto collada = ReadColladaSkeleton(*text, "ours.dae");
  ASSERT_TRUE(collada.has_value()) << collada.error().ToString();
  auto back = BuildSkeleton(collada->skeleton);
  ASSERT_TRUE(back.has_value());
  auto a = ReadColladaAnimations(*text, "ours.dae");
  ASSERT_TRUE(a.has_value()) << a.error().ToString();
  EXPECT_EQ(a->channels.size(), static_cast<size_t>(s.num_joints()));
  EXPECT_TRUE(a->notes.empty());
  ColladaSampleOptions options;
  options.fps = 25.0;
  auto sampled = SampleColladaAnimation(*collada, *back, *a, options);
  ASSERT_TRUE(sampled.has_value()) << sampled.error().ToString();
  ASSERT_EQ(sampled->times_s.size(), 26u);  // frames 0..25
  for (size_t i = 0; i < sampled->times_s.size(); ++i) {
    const double t = sampled->times_s[i];
    auto expected = track.Sample(s, t, export_options.interpolation);
    ASSERT_TRUE(expected.has_value());
    for (int j = 0; j < s.num_joints(); ++j) {
      EXPECT_QUAT_NEAR(expected->local_rotations[static_cast<size_t>(j)],
                       sampled->poses[i].local_rotations[static_cast<size_t>(j)], 1e-9)
          << s.name(j) << " t=" << t;
    }
    EXPECT_VEC3_NEAR(expected->root_translation_m, sampled->poses[i].root_translation_m,
                     1e-12)
        << "t=" << t;
  }
  // And exactly at the key times.
  for (size_t k = 0; k < 3; ++k) {
    const double t = times[k];
    auto pose = ColladaPoseAt(*collada, *back, *a, t);
    ASSERT_TRUE(pose.has_value());
    const Pose& key = track.keys()[k].pose;
    for (int j = 0; j < s.num_joints(); ++j) {
      EXPECT_QUAT_NEAR(key.local_rotations[static_cast<size_t>(j)],
                       pose->local_rotations[static_cast<size_t>(j)], 1e-9)
          << s.name(j) << " t=" << t;
    }
  }
}

// Conformance: the files of ../shared/data/collada with animations --------------------

ColladaAnimations Load(const std::string& relative) {
  auto r = LoadColladaAnimations(testing::SharedDataPath("collada/" + relative));
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().ToString());
  return r ? std::move(*r) : ColladaAnimations{};
}

int NodeIndex(const ColladaAnimations& a, const std::string& id) {
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    if (a.nodes[i].id == id) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no node " << id;
  return -1;
}

TEST(ColladaAnimationConformanceTest, CtsRotateXBezier1D) {
  PB_REQUIRE_SHARED_DATA("collada/cts/anim_channel_rotate_x.dae");
  const ColladaAnimations a = Load("cts/anim_channel_rotate_x.dae");
  ASSERT_EQ(a.channels.size(), 1u);
  const ColladaChannel& c = a.channels[0];
  EXPECT_EQ(c.target, "prop/rotateX.ANGLE");
  EXPECT_EQ(c.times_s, (std::vector<double>{0, 5}));
  EXPECT_EQ(c.interpolations[0], ColladaInterpolation::kBezier);
  EXPECT_DOUBLE_EQ(a.unit_m, 0.01);
  // Keys 0 -> 360; out tangent 500 at key 0, in tangent 500 at key 1 (1-D):
  // C0 = (5/3, 500), C1 = (10/3, 360 - 500). Thirds: s = t/5. At t = 2.5:
  // (0 + 3*500 + 3*(-140) + 360)/8 = 180; at t = 1.25 (s = 1/4):
  // 3 (9/16)(1/4) 500 + 3 (3/4)(1/16)(-140) + (1/64) 360 = 196.875.
  EXPECT_DOUBLE_EQ(Value(a, 0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(Value(a, 0, 5.0), 360.0);
  EXPECT_NEAR(Value(a, 0, 2.5), 180.0, 1e-12);
  EXPECT_NEAR(Value(a, 0, 1.25), 196.875, 1e-12);
  // prop: rotateZ 0, rotateY 0, rotateX (animated), scale 50. At t = 2.5,
  // Rx(180) * S(50): element (1,1) = -50, (0,0) = 50.
  const int prop = c.node;
  EXPECT_EQ(a.nodes[static_cast<size_t>(prop)].id, "prop");
  const Eigen::Matrix4d m = LocalAt(a, prop, 2.5);
  EXPECT_NEAR(m(0, 0), 50.0, 1e-9);
  EXPECT_NEAR(m(1, 1), -50.0, 1e-9);
  EXPECT_NEAR(m(2, 2), -50.0, 1e-9);
}

TEST(ColladaAnimationConformanceTest, CtsMatrixElement) {
  PB_REQUIRE_SHARED_DATA("collada/cts/anim_channel_matrix_00.dae");
  const ColladaAnimations a = Load("cts/anim_channel_matrix_00.dae");
  ASSERT_EQ(a.channels.size(), 1u);
  const ColladaChannel& c = a.channels[0];
  EXPECT_EQ(c.target, "prop/matrix(0)(0)");
  EXPECT_EQ(c.first_value, 0);
  EXPECT_EQ(c.value_count, 1);
  // Keys 50, 50 at 0 s and 5 s; 1-D out tangent 500 at key 0, in tangent 0
  // at key 1: C0 = (5/3, 550), C1 = (10/3, 50); at t = 2.5:
  // (50 + 3*550 + 3*50 + 50)/8 = 237.5.
  EXPECT_DOUBLE_EQ(LocalAt(a, c.node, 0.0)(0, 0), 50.0);
  EXPECT_DOUBLE_EQ(LocalAt(a, c.node, 5.0)(0, 0), 50.0);
  EXPECT_NEAR(LocalAt(a, c.node, 2.5)(0, 0), 237.5, 1e-12);
  EXPECT_DOUBLE_EQ(LocalAt(a, c.node, 2.5)(1, 1), 50.0);  // not animated
}

TEST(ColladaAnimationConformanceTest, CtsTranslateXyzWholeVector) {
  PB_REQUIRE_SHARED_DATA("collada/cts/anim_channel_translate_xyz.dae");
  const ColladaAnimations a = Load("cts/anim_channel_translate_xyz.dae");
  ASSERT_EQ(a.channels.size(), 1u);
  const ColladaChannel& c = a.channels[0];
  EXPECT_EQ(c.target, "prop/translate");
  EXPECT_EQ(c.value_count, 3);
  EXPECT_EQ(c.values.size(), 6u);
  // Keys (0,0,0) twice; out tangents 500 each at key 0, in tangents 0 at key
  // 1: every component is 3*500/8 = 187.5 at t = 2.5.
  const std::vector<double> mid = EvaluateChannel(c, 2.5);
  ASSERT_EQ(mid.size(), 3u);
  for (double v : mid) EXPECT_NEAR(v, 187.5, 1e-12);
  for (double v : EvaluateChannel(c, 5.0)) EXPECT_DOUBLE_EQ(v, 0.0);
}

TEST(ColladaAnimationConformanceTest, CtsBezierInterpolation) {
  PB_REQUIRE_SHARED_DATA("collada/cts/anim_interpolation_bezier.dae");
  const ColladaAnimations a = Load("cts/anim_interpolation_bezier.dae");
  ASSERT_EQ(a.channels.size(), 1u);
  const ColladaChannel& c = a.channels[0];
  EXPECT_EQ(c.times_s, (std::vector<double>{0, 0.8, 2.5}));
  // At the middle key: (0, 50, 0).
  EXPECT_EQ(EvaluateChannel(c, 0.8), (std::vector<double>{0, 50, 0}));
  // Segment 0 at t = 0.4 (s = 1/2, control times at the thirds). X: P0 =
  // -50, C0 = -50 + 1, C1 = 0 - 0, P1 = 0: (-50 - 147)/8 = -24.625. Y:
  // -50, -49, 50, 50: (-50 - 147 + 150 + 50)/8 = 0.375.
  const std::vector<double> v = EvaluateChannel(c, 0.4);
  EXPECT_NEAR(v[0], -24.625, 1e-12);
  EXPECT_NEAR(v[1], 0.375, 1e-12);
  EXPECT_NEAR(v[2], 0.0, 1e-12);
}

TEST(ColladaAnimationConformanceTest, CtsStepInterpolation) {
  PB_REQUIRE_SHARED_DATA("collada/cts/anim_interpolation_step.dae");
  const ColladaAnimations a = Load("cts/anim_interpolation_step.dae");
  ASSERT_EQ(a.channels.size(), 1u);
  const ColladaChannel& c = a.channels[0];
  EXPECT_EQ(c.times_s, (std::vector<double>{0, 0.7, 1.6, 2.5}));
  EXPECT_EQ(c.interpolations[1], ColladaInterpolation::kStep);
  // Keys (-50,-50,0) (-25,25,0) (0,50,0) (50,-50,0), each held to the next.
  EXPECT_EQ(EvaluateChannel(c, 0.69), (std::vector<double>{-50, -50, 0}));
  EXPECT_EQ(EvaluateChannel(c, 1.0), (std::vector<double>{-25, 25, 0}));
  EXPECT_EQ(EvaluateChannel(c, 2.4), (std::vector<double>{0, 50, 0}));
  EXPECT_EQ(EvaluateChannel(c, 2.5), (std::vector<double>{50, -50, 0}));
  // prop's translate is the first element: its local origin at t = 1.
  const Eigen::Matrix4d m = LocalAt(a, c.node, 1.0);
  EXPECT_DOUBLE_EQ(m(0, 3), -25.0);
  EXPECT_DOUBLE_EQ(m(1, 3), 25.0);
}

TEST(ColladaAnimationConformanceTest, CtsNestedThreeLevels) {
  PB_REQUIRE_SHARED_DATA("collada/cts/anim_nested_multilvl.dae");
  const ColladaAnimations a = Load("cts/anim_nested_multilvl.dae");
  ASSERT_EQ(a.channels.size(), 3u);
  const char* targets[] = {"prop/translate.X", "prop/translate.Y", "prop/translate.Z"};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.channels[static_cast<size_t>(i)].target, targets[i]);
    EXPECT_EQ(a.channels[static_cast<size_t>(i)].first_value, i);
    EXPECT_EQ(a.channels[static_cast<size_t>(i)].times_s, (std::vector<double>{0, 5}));
  }
  EXPECT_EQ(a.channels[0].animation_id, "prop_translate_X");
  // X: keys 0, 0 with out tangent 500 at key 0 and in tangent 0 at key 1:
  // 3*500/8 = 187.5 at t = 2.5.
  EXPECT_NEAR(Value(a, 0, 2.5), 187.5, 1e-12);
}

TEST(ColladaAnimationConformanceTest, CtsTwoClipsOnOneAnimation) {
  PB_REQUIRE_SHARED_DATA("collada/cts/anim_clips_2_same_anim_diff_time.dae");
  const ColladaAnimations a = Load("cts/anim_clips_2_same_anim_diff_time.dae");
  ASSERT_EQ(a.channels.size(), 1u);
  ASSERT_EQ(a.clips.size(), 2u);
  EXPECT_DOUBLE_EQ(a.clips[0].start_s, 1.0);
  EXPECT_DOUBLE_EQ(a.clips[0].end_s, 2.0);
  EXPECT_DOUBLE_EQ(a.clips[1].start_s, 3.0);
  EXPECT_DOUBLE_EQ(a.clips[1].end_s, 4.0);
  EXPECT_EQ(a.clips[0].channels, std::vector<int>{0});
  EXPECT_EQ(a.clips[1].channels, std::vector<int>{0});
  // rotateZ 0 -> 360 over 5 s, 1-D tangents 6875.42: C0 = 6875.42, C1 =
  // 360 - 6875.42, so at t = 2.5: (3*6875.42 + 3*(360 - 6875.42) + 360)/8
  // = 180.
  EXPECT_NEAR(Value(a, 0, 2.5), 180.0, 1e-9);
}

TEST(ColladaAnimationConformanceTest, BlenderNestedMatrixAnimationOfAJoint) {
  PB_REQUIRE_SHARED_DATA("collada/assimp/box_nested_animation.dae");
  const std::string path = testing::SharedDataPath("collada/assimp/box_nested_animation.dae");
  const ColladaAnimations a = Load("assimp/box_nested_animation.dae");
  ASSERT_EQ(a.channels.size(), 1u);
  const ColladaChannel& c = a.channels[0];
  EXPECT_EQ(c.target, "Armature_Bone/transform");
  EXPECT_EQ(c.animation_id, "Armature_ArmatureAction_transform");
  EXPECT_EQ(c.times_s.size(), 40u);
  EXPECT_EQ(c.value_count, 16);
  EXPECT_DOUBLE_EQ(c.times_s[0], 0.04166662);
  // Key 0 is "1 0 0 1 0 1 0 -1 0 0 1 0 0 0 0 1": translation (1, -1, 0).
  // Key 1's row 0 is "0.9999878 3.10816e-5 0.004935208 1": half way, element
  // (0, 2) is 0.004935208 / 2.
  const Eigen::Matrix4d k0 = LocalAt(a, c.node, c.times_s[0]);
  EXPECT_DOUBLE_EQ(k0(0, 3), 1.0);
  EXPECT_DOUBLE_EQ(k0(1, 3), -1.0);
  const double mid = 0.5 * (c.times_s[0] + c.times_s[1]);
  EXPECT_NEAR(LocalAt(a, c.node, mid)(0, 2), 0.004935208 / 2, 1e-15);
  // As a pose: Armature (NODE, translate (1, -1, 0)) * key 0 puts the bone
  // at document (2, -2, 0), model (Z up -> Y up) (2, 0, 2), with the
  // document-to-model rotation -90 deg about X as its rotation.
  auto collada = LoadColladaSkeleton(path);
  ASSERT_TRUE(collada.has_value()) << collada.error().ToString();
  auto skeleton = BuildSkeleton(collada->skeleton);
  ASSERT_TRUE(skeleton.has_value());
  auto pose = ColladaPoseAt(*collada, *skeleton, a, c.times_s[0]);
  ASSERT_TRUE(pose.has_value()) << pose.error().ToString();
  EXPECT_VEC3_NEAR(Vec3(2, 0, 2), pose->root_translation_m, 1e-12);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -90 * kDeg), pose->local_rotations[0], 1e-12);
}

TEST(ColladaAnimationConformanceTest, FullRotationsBetweenKeysAreNotWrapped) {
  PB_REQUIRE_SHARED_DATA("collada/assimp/anims_with_full_rotations_between_keys.DAE");
  const ColladaAnimations a = Load("assimp/anims_with_full_rotations_between_keys.DAE");
  // 192 channels (64 nodes x rotateX/Y/Z.ANGLE); accessor params unnamed.
  EXPECT_EQ(a.channels.size(), 192u);
  const int box = NodeIndex(a, "Box001");
  ASSERT_GE(box, 0);
  ASSERT_EQ(a.nodes[static_cast<size_t>(box)].channels.size(), 3u);
  const ColladaChannel& z =
      a.channels[static_cast<size_t>(a.nodes[static_cast<size_t>(box)].channels[2])];
  EXPECT_EQ(z.target, "Box001/rotateZ.ANGLE");
  // rotateZ 1080 -> 1440 between 0.033333 s and 11.966667 s: a whole turn
  // between two keys. At a quarter of the span the angle is 1170 (90 deg),
  // at half 1260 (180 deg); a reader that wrapped 1080 and 1440 to 0 would
  // stay at the identity.
  const double t0 = 0.033333, t1 = 11.966667;
  EXPECT_DOUBLE_EQ(EvaluateChannel(z, t1)[0], 1440.0);
  EXPECT_NEAR(EvaluateChannel(z, t0 + 0.5 * (t1 - t0))[0], 1260.0, 1e-9);
  const Eigen::Matrix4d quarter = LocalAt(a, box, t0 + 0.25 * (t1 - t0));
  EXPECT_NEAR(quarter(1, 0), 1.0, 1e-9);
  EXPECT_NEAR(quarter(0, 1), -1.0, 1e-9);
  EXPECT_NEAR(LocalAt(a, box, t0 + 0.5 * (t1 - t0))(0, 0), -1.0, 1e-9);
}

TEST(ColladaAnimationConformanceTest, LibraryAnimationClipsNamesTwoClips) {
  PB_REQUIRE_SHARED_DATA("collada/assimp/library_animation_clips.dae");
  const std::string path = testing::SharedDataPath("collada/assimp/library_animation_clips.dae");
  const ColladaAnimations a = Load("assimp/library_animation_clips.dae");
  EXPECT_EQ(a.channels.size(), 12u);
  ASSERT_EQ(a.clips.size(), 2u);
  EXPECT_EQ(a.clips[0].name, "bend");
  EXPECT_EQ(a.clips[1].name, "turn");
  EXPECT_DOUBLE_EQ(a.clips[0].start_s, 0.041666666666666664);
  EXPECT_DOUBLE_EQ(a.clips[0].end_s, 0.625);
  EXPECT_DOUBLE_EQ(a.clips[1].end_s, 0.8333333333333333);
  EXPECT_EQ(a.clips[0].channels.size(), 6u);
  EXPECT_EQ(a.clips[1].channels.size(), 6u);
  // The first channel (id-anim-13) targets "Armature/transform", 15 keys
  // of whole matrices with whitespace around the lists.
  EXPECT_EQ(a.channels[0].target, "Armature/transform");
  EXPECT_EQ(a.channels[0].times_s.size(), 15u);
  auto collada = LoadColladaSkeleton(path);
  ASSERT_TRUE(collada.has_value()) << collada.error().ToString();
  auto skeleton = BuildSkeleton(collada->skeleton);
  ASSERT_TRUE(skeleton.has_value());
  ColladaSampleOptions options;
  options.fps = 24.0;
  options.clip = "bend";
  auto bend = SampleColladaAnimation(*collada, *skeleton, a, options);
  ASSERT_TRUE(bend.has_value()) << bend.error().ToString();
  // Frames 1..15 at 24 fps cover [1/24, 0.625].
  ASSERT_EQ(bend->times_s.size(), 15u);
  EXPECT_DOUBLE_EQ(bend->times_s.front(), 1.0 / 24.0);
  EXPECT_DOUBLE_EQ(bend->times_s.back(), 15.0 / 24.0);
  EXPECT_FALSE(bend->animated_joints.empty());
  options.clip = "turn";
  auto turn = SampleColladaAnimation(*collada, *skeleton, a, options);
  ASSERT_TRUE(turn.has_value()) << turn.error().ToString();
  EXPECT_EQ(turn->times_s.size(), 21u);  // frames 0..20
}

void ExpectSeymour(const std::string& relative) {
  const std::string path = testing::SharedDataPath("collada/" + relative);
  const ColladaAnimations a = Load(relative);
  // 24 channels: 18 joint rotations, 6 translates of meshes.
  EXPECT_EQ(a.channels.size(), 24u);
  EXPECT_DOUBLE_EQ(a.unit_m, 0.01);
  const int hip = NodeIndex(a, "l_hip");
  ASSERT_GE(hip, 0);
  ASSERT_EQ(a.nodes[static_cast<size_t>(hip)].channels.size(), 2u);
  const ColladaChannel& rz =
      a.channels[static_cast<size_t>(a.nodes[static_cast<size_t>(hip)].channels[1])];
  EXPECT_EQ(rz.target, "l_hip/rotateZ.ANGLE");
  EXPECT_EQ(rz.times_s.size(), 3u);
  // Keys 0, 43, 0 at 0, 0.416667, 0.833333 s; 1-D out tangent 17.9167 at
  // key 0, in tangent 0 at key 1. Mid segment (s = 1/2):
  // (0 + 3*17.9167 + 3*43 + 43)/8 = 28.2187625.
  EXPECT_DOUBLE_EQ(EvaluateChannel(rz, 0.416667)[0], 43.0);
  EXPECT_NEAR(EvaluateChannel(rz, 0.2083335)[0], 28.2187625, 1e-9);

  // The pose at key 1: l_hip's local rotation is its Maya stack with
  // rotateZ = 43 and rotateY = -5.89913 (translate and uniform unit scale
  // do not rotate): jointOrientZ -81.9269, jointOrientY -3.10948,
  // jointOrientX 0, rotateZ, rotateY, rotateAxisX -150.
  auto collada = LoadColladaSkeleton(path);
  ASSERT_TRUE(collada.has_value()) << collada.error().ToString();
  auto skeleton = BuildSkeleton(collada->skeleton);
  ASSERT_TRUE(skeleton.has_value());
  auto pose = ColladaPoseAt(*collada, *skeleton, a, 0.416667);
  ASSERT_TRUE(pose.has_value()) << pose.error().ToString();
  const auto j = skeleton->FindJoint("l_hip");
  ASSERT_TRUE(j.has_value());
  const Quat expected = AxisAngle(Vec3::UnitZ(), -81.9269 * kDeg) *
                        AxisAngle(Vec3::UnitY(), -3.10948 * kDeg) *
                        AxisAngle(Vec3::UnitZ(), 43 * kDeg) *
                        AxisAngle(Vec3::UnitY(), -5.89913 * kDeg) *
                        AxisAngle(Vec3::UnitX(), -150 * kDeg);
  EXPECT_QUAT_NEAR(expected, pose->local_rotations[static_cast<size_t>(*j)], 1e-12);
  ColladaSampleOptions options;
  options.fps = 24.0;
  auto all = SampleColladaAnimation(*collada, *skeleton, a, options);
  ASSERT_TRUE(all.has_value()) << all.error().ToString();
  EXPECT_EQ(all->times_s.size(), 21u);  // frames 0..20 cover [0, 0.833333]
  EXPECT_EQ(all->animated_joints.size(), 12u) << ::testing::PrintToString(all->animated_joints);
}

TEST(ColladaAnimationConformanceTest, Seymour14) {
  PB_REQUIRE_SHARED_DATA("collada/collada-dom/1.4/Seymour.dae");
  ExpectSeymour("collada-dom/1.4/Seymour.dae");
}

TEST(ColladaAnimationConformanceTest, Seymour15GivesTheSamePoses) {
  PB_REQUIRE_SHARED_DATA("collada/collada-dom/1.5/Seymour.dae");
  ExpectSeymour("collada-dom/1.5/Seymour.dae");
  const ColladaAnimations a = Load("collada-dom/1.4/Seymour.dae");
  const ColladaAnimations b = Load("collada-dom/1.5/Seymour.dae");
  ASSERT_EQ(a.channels.size(), b.channels.size());
  for (size_t i = 0; i < a.channels.size(); ++i) {
    EXPECT_EQ(a.channels[i].target, b.channels[i].target);
    EXPECT_EQ(a.channels[i].values, b.channels[i].values);
  }
}

TEST(ColladaAnimationConformanceTest, EveryFileWithAnimationsReads) {
  PB_REQUIRE_SHARED_DATA("collada");
  const char* files[] = {
      "cts/anim_channel_rotate_x.dae",          "cts/anim_channel_matrix_00.dae",
      "cts/anim_channel_translate_xyz.dae",     "cts/anim_interpolation_bezier.dae",
      "cts/anim_interpolation_step.dae",        "cts/anim_nested_multilvl.dae",
      "cts/anim_clips_2_same_anim_diff_time.dae", "assimp/box_nested_animation.dae",
      "assimp/anims_with_full_rotations_between_keys.DAE",
      "assimp/library_animation_clips.dae",     "collada-dom/1.4/Seymour.dae",
      "collada-dom/1.5/Seymour.dae"};
  for (const char* f : files) {
    SCOPED_TRACE(f);
    const ColladaAnimations a = Load(f);
    EXPECT_FALSE(a.channels.empty());
    for (const ColladaChannel& c : a.channels) {
      EXPECT_GE(c.node, 0);
      EXPECT_EQ(c.values.size(), c.times_s.size() * static_cast<size_t>(c.value_count));
      EXPECT_EQ(c.interpolations.size(), c.times_s.size());
    }
  }
}

}  // namespace
}  // namespace pb
