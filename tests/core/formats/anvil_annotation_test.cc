#include "core/formats/anvil_annotation.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <bit>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/formats/anvil_spec.h"
#include "core/io/file.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using ::pb::testing::SharedDataPath;
using ::pb::testing::SourcePath;
using ::pb::testing::TempDir;

constexpr double kDeg = std::numbers::pi / 180.0;

uint64_t Bits(double d) { return std::bit_cast<uint64_t>(d); }

int J(const Skeleton& s, std::string_view name) { return *s.FindJoint(name); }
size_t Ju(const Skeleton& s, std::string_view name) {
  return static_cast<size_t>(J(s, name));
}

// ASCII text as UTF-16 BE code units (for searching UTF-16 output).
std::string U16(std::string_view ascii) {
  std::string out;
  for (char c : ascii) {
    out.push_back('\0');
    out.push_back(c);
  }
  return out;
}

// `doc` without the lines from the one holding `open` through the line of the
// first `close` after it.
std::string WithoutLines(const std::string& doc, const std::string& open,
                         const std::string& close, const std::string& newline) {
  const size_t at = doc.find(open);
  if (at == std::string::npos) return "<open tag not found>";
  const size_t line_start = doc.rfind(newline, at) + newline.size();
  const size_t close_at = doc.find(close, at);
  if (close_at == std::string::npos) return "<close tag not found>";
  const size_t line_end = doc.find(newline, close_at) + newline.size();
  return doc.substr(0, line_start) + doc.substr(line_end);
}

std::vector<int64_t> Indices(const AnvilTrackInfo& t) {
  std::vector<int64_t> out;
  for (const AnvilElementInfo& e : t.elements) out.push_back(e.index);
  return out;
}

// ---------------------------------------------------------------------------
// Round trips

// A unit quaternion that KeyPoseTrack::Insert stores unchanged: canonical
// (w >= 0) and a fixed point of normalization (Insert renormalizes, and
// renormalizing a normalized double quaternion moves about a third of them by
// an ulp; see the report in docs/formats/anvil-pose.md).
Quat StableRandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  for (;;) {
    const Quat q =
        Canonicalize(QuatFromWxyz(n(rng), n(rng), n(rng), n(rng)).normalized());
    if (Canonicalize(q.normalized()).coeffs() == q.coeffs()) return q;
  }
}

// Any finite double, from random bits: subnormals, -0, 1e300, ...
double RandomFinite(std::mt19937_64& rng) {
  for (;;) {
    const double d = std::bit_cast<double>(rng());
    if (std::isfinite(d)) return d;
  }
}

TEST(AnvilAnnotation, KeyPosesRoundTripBitForBit) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937_64 rng(20240613);
  KeyPoseTrack keys;
  size_t keys_with_root = 0;
  for (int k = 0; k < 40; ++k) {
    KeyPose key;
    key.time_s = k % 2 == 0
                     ? RandomFinite(rng)
                     : std::uniform_real_distribution<double>(0, 7200)(rng);
    key.frame = static_cast<int64_t>(rng());
    key.pose = Pose::Rest(skel);
    for (Quat& q : key.pose.local_rotations) q = StableRandomRotation(rng);
    if (k % 3 != 0) {
      key.pose.root_translation_m = Vec3(
          RandomFinite(rng), std::uniform_real_distribution<double>(0, 2)(rng),
          k % 5 == 0 ? -0.0 : RandomFinite(rng));
      ++keys_with_root;
    }
    ASSERT_TRUE(keys.Insert(skel, key).has_value());
  }
  ASSERT_EQ(keys.size(), 40u);
  for (const KeyPose& k : keys.keys()) {
    for (const Quat& q : k.pose.local_rotations) {
      ASSERT_TRUE(Canonicalize(q.normalized()).coeffs() == q.coeffs())
          << "test setup: Insert must not have changed the rotation";
    }
  }

  AnvilAnnotation doc = AnvilAnnotation::Create("spec.xml", "video.mp4");
  ASSERT_TRUE(doc.AddElement("gesture", 0, 0.0, 7200.0).has_value());
  ASSERT_TRUE(doc.WriteKeyPoses(skel, "gesture", 0, keys).has_value());
  const std::string text = doc.Serialize();

  // Every joint of every key; <root> only where it is not the rest root.
  auto count = [&](std::string_view needle) {
    size_t n = 0;
    for (size_t at = text.find(needle); at != std::string::npos;
         at = text.find(needle, at + 1)) {
      ++n;
    }
    return n;
  };
  EXPECT_EQ(count("<joint "), 40u * 17u);
  EXPECT_EQ(count("<root "), keys_with_root);

  auto parsed = AnvilAnnotation::Parse(text, "roundtrip.anvil");
  ASSERT_TRUE(parsed.has_value()) << parsed.error().ToString();
  auto back = parsed->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(back.has_value()) << back.error().ToString();
  ASSERT_EQ(back->size(), keys.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    const KeyPose& a = keys.keys()[i];
    const KeyPose& b = back->keys()[i];
    EXPECT_EQ(Bits(a.time_s), Bits(b.time_s)) << a.time_s << " vs " << b.time_s;
    EXPECT_EQ(a.frame, b.frame);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(Bits(a.pose.root_translation_m[c]),
                Bits(b.pose.root_translation_m[c]))
          << "key " << i << " root component " << c;
    }
    for (size_t j = 0; j < a.pose.local_rotations.size(); ++j) {
      const Quat& qa = a.pose.local_rotations[j];
      const Quat& qb = b.pose.local_rotations[j];
      EXPECT_TRUE(Bits(qa.w()) == Bits(qb.w()) &&
                  Bits(qa.x()) == Bits(qb.x()) &&
                  Bits(qa.y()) == Bits(qb.y()) && Bits(qa.z()) == Bits(qb.z()))
          << "key " << i << " joint " << skel.name(static_cast<int>(j));
    }
  }
  // And the document itself is a fixed point.
  EXPECT_EQ(parsed->Serialize(), text);
}

TEST(AnvilAnnotation, CreatesTheDocumentAnvilWould) {
  AnvilAnnotation doc = AnvilAnnotation::Create("spec.xml", "clip \"1\".mp4");
  EXPECT_EQ(doc.specification_src(), "spec.xml");
  EXPECT_TRUE(doc.Tracks().empty());
  EXPECT_EQ(doc.Serialize(),
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<annotation>\n"
            "  <head>\n"
            "    <specification src=\"spec.xml\" />\n"
            "    <video src=\"clip &quot;1&quot;.mp4\" master=\"true\" />\n"
            "    <info key=\"encoding\" type=\"String\">UTF8</info>\n"
            "  </head>\n"
            "  <body />\n"
            "</annotation>\n");
}

TEST(AnvilAnnotation,
     AbsentJointsTakeTheRestRotationAndRootTheRestTranslation) {
  RawSkeleton raw;
  RawJoint root;
  root.name = "root";
  root.rest_local.translation_m = Vec3(0, 1, 0);
  RawJoint arm;
  arm.name = "arm";
  arm.rest_local.translation_m = Vec3(0.2, 0, 0);
  arm.rest_local.rotation = AxisAngle(Vec3::UnitZ(), 30 * kDeg);
  root.children.push_back(arm);
  raw.roots.push_back(root);
  auto skel = BuildSkeleton(raw);
  ASSERT_TRUE(skel.has_value()) << skel.error().ToString();

  auto doc = AnvilAnnotation::Parse(R"(<annotation><body>
<track name="t" type="primary"><el index="5" start="0" end="1">
<attribute name="pose"><pose time="0.5"><joint name="root" w="0" x="1" y="0" z="0"/></pose></attribute>
</el></track></body></annotation>)",
                                    "mem.anvil");
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  auto keys = doc->ReadKeyPoses(*skel, "t", 5);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 1u);
  const KeyPose& k = keys->keys()[0];
  EXPECT_EQ(k.time_s, 0.5);
  EXPECT_EQ(k.frame, 0);
  EXPECT_QUAT_NEAR(QuatFromWxyz(0, 1, 0, 0), k.pose.local_rotations[0], 0.0);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), 30 * kDeg),
                   k.pose.local_rotations[1], 1e-15);
  EXPECT_EQ(k.pose.root_translation_m, Vec3(0, 1, 0));

  // Written back: both joints, no <root> (it is the rest root).
  ASSERT_TRUE(doc->WriteKeyPoses(*skel, "t", 5, *keys).has_value());
  const std::string text = doc->Serialize();
  EXPECT_NE(text.find("<joint name=\"arm\" w=\"0.9659258262890683\""),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("<root"), std::string::npos) << text;
}

// ---------------------------------------------------------------------------
// Errors, with exact positions

// Line 17 of this document is `pose_line` (the second <pose> start tag) and
// line 18 is `joint_line` (its content).
std::string PoseDoc(std::string_view pose_line, std::string_view joint_line) {
  std::string doc = R"(<?xml version="1.0" encoding="UTF-8"?>
<annotation>
  <head>
    <specification src="gesture-spec.xml" />
  </head>
  <body>
    <track name="words" type="primary">
      <el index="0" start="0" end="1" />
    </track>
    <track name="gesture" type="primary">
      <el index="7" start="1" end="2">
        <attribute name="phase">stroke</attribute>
        <attribute name="pose">
          <pose time="1.5" frame="37">
            <joint name="l_elbow" w="1" x="0" y="0" z="0" />
          </pose>
@POSE@
@JOINT@
          </pose>
        </attribute>
      </el>
    </track>
  </body>
</annotation>
)";
  doc.replace(doc.find("@POSE@"), 6, pose_line);
  doc.replace(doc.find("@JOINT@"), 7, joint_line);
  return doc;
}

constexpr std::string_view kPose2 =
    "          <pose time=\"1.75\" frame=\"44\">";
constexpr std::string_view kPose2Path =
    "/annotation/body/track[2]/el[1]/attribute[2]/pose[2]";

struct BadPose {
  std::string pose_line;
  std::string joint_line;
  int64_t line;
  int64_t column;
  std::string path;
  std::string message_part;
};

TEST(AnvilAnnotation, PoseErrorsCarryFileLineAndElementPath) {
  const Skeleton skel = DefaultHumanoid();
  const std::string joint1 = std::string(kPose2Path) + "/joint[1]";
  const std::vector<BadPose> cases = {
      {std::string(kPose2),
       "            <joint name=\"l_pinky\" w=\"1\" x=\"0\" y=\"0\" z=\"0\" />",
       18, 13, joint1, "unknown joint \"l_pinky\""},
      {std::string(kPose2),
       "            <joint name=\"head\" w=\"0\" x=\"0\" y=\"0\" z=\"0\" />",
       18, 13, joint1, "all-zero quaternion"},
      {std::string(kPose2),
       "            <joint name=\"head\" w=\"1\" x=\"0.1\" y=\"0\" z=\"0\" />",
       18, 13, joint1, "not a unit quaternion"},
      {std::string(kPose2),
       "            <joint name=\"head\" x=\"0\" y=\"0\" z=\"0\" />", 18, 13,
       joint1, "<joint> has no w"},
      {std::string(kPose2),
       "            <joint name=\"head\" w=\"one\" x=\"0\" y=\"0\" z=\"0\" />",
       18, 13, joint1, "w \"one\" is not a finite number"},
      {std::string(kPose2),
       "            <joint name=\"head\" w=\"1\" x=\"0\" y=\"0\" z=\"0\" "
       "/><joint name=\"head\" "
       "w=\"1\" x=\"0\" y=\"0\" z=\"0\" />",
       18, 58, std::string(kPose2Path) + "/joint[2]",
       "joint \"head\" appears twice"},
      {std::string(kPose2), "            <root x=\"0\" y=\"nan\" z=\"0\" />",
       18, 13, std::string(kPose2Path) + "/root[1]",
       "y \"nan\" is not a finite number"},
      {std::string(kPose2), "            <hand />", 18, 13,
       std::string(kPose2Path) + "/hand[1]", "unexpected <hand>"},
      {"          <pose frame=\"44\">", "", 17, 11, std::string(kPose2Path),
       "<pose> has no time"},
      {"          <pose time=\"1.75s\" frame=\"44\">", "", 17, 11,
       std::string(kPose2Path), "time \"1.75s\" is not a finite number"},
      {"          <pose time=\"inf\" frame=\"44\">", "", 17, 11,
       std::string(kPose2Path), "is not a finite number"},
      {"          <pose time=\"1.75\" frame=\"4.5\">", "", 17, 11,
       std::string(kPose2Path), "frame \"4.5\" is not an integer"},
      {"          <pose time=\"1.5\" frame=\"44\">", "", 17, 11,
       std::string(kPose2Path), "two poses at time 1.5"},
  };
  for (const BadPose& c : cases) {
    const std::string text = PoseDoc(c.pose_line, c.joint_line);
    auto doc = AnvilAnnotation::Parse(text, "bad.anvil");
    ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
    auto keys = doc->ReadKeyPoses(skel, "gesture", 7);
    ASSERT_FALSE(keys.has_value()) << c.message_part;
    const Error& e = keys.error();
    EXPECT_EQ(e.code, ErrorCode::kParse) << c.message_part;
    EXPECT_EQ(e.file, "bad.anvil");
    EXPECT_EQ(e.line, c.line) << c.message_part;
    EXPECT_EQ(e.column, c.column) << c.message_part;
    EXPECT_EQ(e.element_path, c.path) << c.message_part;
    EXPECT_NE(e.message.find(c.message_part), std::string::npos)
        << e.ToString();
  }
  // The good document reads, and a missing joint is the rest rotation.
  auto good =
      AnvilAnnotation::Parse(PoseDoc(kPose2,
                                     "            <joint name=\"head\" w=\"1\" "
                                     "x=\"0\" y=\"0\" z=\"0\" />"),
                             "good.anvil");
  ASSERT_TRUE(good.has_value());
  auto keys = good->ReadKeyPoses(skel, "gesture", 7);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  EXPECT_EQ(keys->size(), 2u);
  EXPECT_EQ(keys->keys()[1].frame, 44);

  // The full rendering, as the CLI prints it.
  auto bad =
      AnvilAnnotation::Parse(PoseDoc(kPose2,
                                     "            <joint name=\"l_pinky\" "
                                     "w=\"1\" x=\"0\" y=\"0\" z=\"0\" />"),
                             "bad.anvil");
  EXPECT_EQ(bad->ReadKeyPoses(skel, "gesture", 7).error().ToString(),
            "bad.anvil:18:13: unknown joint \"l_pinky\" (element "
            "/annotation/body/track[2]/el[1]/attribute[2]/pose[2]/joint[1])");
}

TEST(AnvilAnnotation, LookupErrors) {
  const Skeleton skel = DefaultHumanoid();
  auto doc =
      AnvilAnnotation::Parse(PoseDoc(kPose2,
                                     "            <joint name=\"head\" w=\"1\" "
                                     "x=\"0\" y=\"0\" z=\"0\" />"),
                             "a.anvil");
  ASSERT_TRUE(doc.has_value());
  auto no_track = doc->ReadKeyPoses(skel, "gestures", 7);
  ASSERT_FALSE(no_track.has_value());
  EXPECT_EQ(no_track.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(no_track.error().file, "a.anvil");
  auto no_el = doc->ReadKeyPoses(skel, "gesture", 3);
  ASSERT_FALSE(no_el.has_value());
  EXPECT_EQ(no_el.error().code, ErrorCode::kNotFound);
  auto no_attr = doc->ReadKeyPoses(skel, "words", 0);
  ASSERT_FALSE(no_attr.has_value());
  EXPECT_EQ(no_attr.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(no_attr.error().line, 8);
  auto text_attr = doc->ReadKeyPoses(skel, "gesture", 7, "phase");
  ASSERT_FALSE(text_attr.has_value());
  EXPECT_EQ(text_attr.error().code, ErrorCode::kParse);
  EXPECT_EQ(text_attr.error().line, 12);
  EXPECT_EQ(text_attr.error().element_path,
            "/annotation/body/track[2]/el[1]/attribute[1]");

  KeyPoseTrack wrong_size;
  const Skeleton other = DefaultHumanoid();
  ASSERT_TRUE(
      wrong_size.Insert(other, KeyPose{0.0, 0, Pose::Rest(other)}).has_value());
  RawSkeleton tiny;
  tiny.roots.push_back(RawJoint{"only", {}, {}});
  auto tiny_skel = BuildSkeleton(tiny);
  ASSERT_TRUE(tiny_skel.has_value());
  auto write = doc->WriteKeyPoses(*tiny_skel, "gesture", 7, wrong_size);
  ASSERT_FALSE(write.has_value());
  EXPECT_EQ(write.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(doc->WriteKeyPoses(skel, "nope", 7, wrong_size).error().code,
            ErrorCode::kNotFound);
}

TEST(AnvilAnnotation, ParseErrorsCarryLines) {
  auto broken = AnvilAnnotation::Parse(
      "<annotation>\n  <body>\n  </bdy>\n</annotation>\n", "broken.anvil");
  ASSERT_FALSE(broken.has_value());
  EXPECT_EQ(broken.error().code, ErrorCode::kParse);
  EXPECT_EQ(broken.error().file, "broken.anvil");
  EXPECT_EQ(broken.error().line, 3);

  auto index = AnvilAnnotation::Parse(
      "<annotation>\n<body>\n<track name=\"a\" type=\"primary\">\n"
      "<el index=\"0\" start=\"1\" end=\"2\"/>\n<el index=\"x1\" start=\"1\" "
      "end=\"2\"/>\n"
      "</track>\n</body>\n</annotation>\n",
      "index.anvil");
  ASSERT_FALSE(index.has_value());
  EXPECT_EQ(index.error().line, 5);
  EXPECT_EQ(index.error().column, 1);
  EXPECT_EQ(index.error().element_path, "/annotation/body/track[1]/el[2]");

  auto start = AnvilAnnotation::Parse(
      "<annotation><body>\n<track name=\"a\" type=\"subdivision\"><el-group "
      "ref=\"0\">\n"
      "  <el index=\"0\" "
      "start=\"1,5\"/></el-group></track></body></annotation>",
      "start.anvil");
  ASSERT_FALSE(start.has_value());
  EXPECT_EQ(start.error().line, 3);
  EXPECT_EQ(start.error().column, 3);
  EXPECT_EQ(start.error().element_path,
            "/annotation/body/track[1]/el-group[1]/el[1]");

  auto root = AnvilAnnotation::Parse("<annotation-spec/>", "spec.xml");
  ASSERT_FALSE(root.has_value());
  EXPECT_NE(root.error().message.find("not an ANVIL annotation"),
            std::string::npos);

  auto utf16 =
      AnvilAnnotation::Parse(std::string("\xFE\xFF\x00<\x00", 5), "odd.anvil");
  ASSERT_FALSE(utf16.has_value());
  EXPECT_EQ(utf16.error().code, ErrorCode::kParse);

  auto missing = AnvilAnnotation::Load("/nonexistent/a.anvil");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

// pugixml skips text outside the root element and accepts an XML declaration
// anywhere; a save would then drop the text, or move the declaration to the
// front where it names the encoding. The fuzzer found both: a stray byte
// before `<?xml ... encoding="UTF-7"?>` read as UTF-8 once, and the saved
// copy then failed to read.
TEST(AnvilAnnotation, OnlyMarkupMayStandOutsideTheRoot) {
  const std::string body = "<annotation><body/></annotation>\n";
  const std::string decl = "<?xml version=\"1.0\" encoding=\"UTF-7\"?>\n";
  struct Case {
    std::string bytes;
    int64_t line, column;
    const char* says;
  };
  const Case cases[] = {
      {"\xFE" + decl + body, 1, 1, "text before the first element"},
      {"\n  " + decl + body, 2, 3, "not at the start of the file"},
      {"<!-- c -->\n" + decl + body, 2, 1, "not at the start of the file"},
      {body + decl, 2, 1, "not at the start of the file"},
      {body + "  junk\n", 2, 3, "text after the root element"},
      {body + "<!-- c -->\nx > y\n", 3, 1, "text after the root element"},
      {"\xEF\xBB\xBF" + body + "x", 2, 1, "text after the root element"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.bytes);
    auto doc = AnvilAnnotation::Parse(c.bytes, "stray.anvil");
    ASSERT_FALSE(doc.has_value());
    EXPECT_EQ(doc.error().code, ErrorCode::kParse);
    EXPECT_EQ(doc.error().file, "stray.anvil");
    EXPECT_EQ(doc.error().line, c.line);
    EXPECT_EQ(doc.error().column, c.column);
    EXPECT_EQ(doc.error().byte_offset, -1);  // lines of the decoded text only
    EXPECT_NE(doc.error().message.find(c.says), std::string::npos)
        << doc.error().message;
  }
  // White space around the markup, a comment, and a declaration at the very
  // start stay fine, and what reads saves to something that reads again.
  for (const std::string& ok :
       {body, "\n\n" + body + "\n\n",
        "<?xml version=\"1.0\"?>\n<!-- c -->\n" + body + "<!-- d -->\n"}) {
    auto doc = AnvilAnnotation::Parse(ok, "fine.anvil");
    ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
    EXPECT_TRUE(AnvilAnnotation::Parse(doc->Serialize(), "again.anvil"));
  }
}

// ---------------------------------------------------------------------------
// Editing

TEST(AnvilAnnotation, AddElementKeepsIdsUniqueAndTimesOrdered) {
  AnvilAnnotation doc = AnvilAnnotation::Create("s.xml", "v.mp4");
  ASSERT_TRUE(doc.AddElement("gesture", 4, 2.0, 3.0).has_value());
  ASSERT_TRUE(doc.AddElement("gesture", 10, 5.0, 6.0).has_value());
  ASSERT_TRUE(doc.AddElement("gesture", 0, 0.1, 0.7).has_value());
  ASSERT_TRUE(doc.AddElement("gesture", 2, 3.5, 4.0).has_value());
  auto dup = doc.AddElement("gesture", 4, 8.0, 9.0);
  ASSERT_FALSE(dup.has_value());
  EXPECT_EQ(dup.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(doc.AddElement("gesture", 11, 2.0, 1.0).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(doc.AddElement("gesture", -1, 1.0, 2.0).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(doc.AddElement("gesture", 12, 1.0,
                           std::numeric_limits<double>::infinity())
                .error()
                .code,
            ErrorCode::kInvalidArgument);
  const auto tracks = doc.Tracks();
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].name, "gesture");
  EXPECT_EQ(tracks[0].type, "primary");
  EXPECT_EQ(Indices(tracks[0]), (std::vector<int64_t>{0, 4, 2, 10}));
  EXPECT_EQ(tracks[0].elements[0].start_s, 0.1);
  EXPECT_EQ(tracks[0].elements[0].end_s, 0.7);
  EXPECT_FALSE(tracks[0].elements[0].time_s.has_value());
  EXPECT_NE(
      doc.Serialize().find("<el index=\"0\" start=\"0.1\" end=\"0.7\" />"),
      std::string::npos);
}

TEST(AnvilAnnotation, WriteKeyPosesTouchesOnlyItsAttribute) {
  const Skeleton skel = DefaultHumanoid();
  const std::string text = PoseDoc(
      kPose2,
      "            <joint name=\"head\" w=\"1\" x=\"0\" y=\"0\" z=\"0\" />");
  auto doc = AnvilAnnotation::Parse(text, "a.anvil");
  ASSERT_TRUE(doc.has_value());
  ASSERT_EQ(doc->Serialize(), text);

  KeyPoseTrack keys;
  KeyPose k{3.25, 81, Pose::Rest(skel)};
  k.pose.local_rotations[Ju(skel, "l_elbow")] = AxisAngle(Vec3::UnitX(), -0.5);
  ASSERT_TRUE(keys.Insert(skel, k).has_value());

  // Replacing an existing attribute.
  ASSERT_TRUE(doc->WriteKeyPoses(skel, "gesture", 7, keys).has_value());
  const std::string replaced = doc->Serialize();
  const std::string open = "<attribute name=\"pose\">";
  EXPECT_EQ(WithoutLines(replaced, open, "</attribute>", "\n"),
            WithoutLines(text, open, "</attribute>", "\n"));
  EXPECT_NE(replaced, text);
  EXPECT_EQ(replaced.find("time=\"1.5\""), std::string::npos);
  EXPECT_NE(replaced.find("<pose time=\"3.25\" frame=\"81\">"),
            std::string::npos);

  // Creating one in an element that has other attributes.
  ASSERT_TRUE(doc->AddElement("words", 1, 2.0, 3.0).has_value());
  const std::string before = doc->Serialize();
  ASSERT_TRUE(doc->WriteKeyPoses(skel, "words", 1, keys, "pose").has_value());
  const std::string created = doc->Serialize();
  // The new <el> had no children, so its start tag changes form; compare the
  // rest of the document around it.
  const size_t el_at = before.find("<el index=\"1\"");
  ASSERT_NE(el_at, std::string::npos);
  EXPECT_EQ(created.substr(0, el_at), before.substr(0, el_at));
  const std::string tail_before = before.substr(before.find("\n", el_at));
  const size_t closing = created.find("      </el>\n", el_at);
  EXPECT_EQ(created.substr(created.find("\n", closing)), tail_before);

  auto reread = AnvilAnnotation::Parse(created, "b.anvil");
  ASSERT_TRUE(reread.has_value()) << reread.error().ToString();
  for (std::string_view track : {"words", "gesture"}) {
    auto back = reread->ReadKeyPoses(skel, track, track == "words" ? 1 : 7);
    ASSERT_TRUE(back.has_value()) << back.error().ToString();
    ASSERT_EQ(back->size(), 1u);
    EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -0.5),
                     back->keys()[0].pose.local_rotations[Ju(skel, "l_elbow")],
                     0.0);
  }
}

TEST(AnvilAnnotation, KeepsOtherEncodings) {
  // UTF-16 LE with BOM and CRLF, and ISO-8859-1 with a non-ASCII name.
  std::string utf16le = "\xFF\xFE";
  const std::string ascii =
      "<?xml version=\"1.0\" encoding=\"UTF-16\"?>\r\n<annotation>\r\n  "
      "<body>\r\n"
      "    <track name=\"x\" type=\"primary\">\r\n"
      "      <el index=\"0\" start=\"1\" end=\"2\" />\r\n    </track>\r\n  "
      "</body>\r\n"
      "</annotation>\r\n";
  for (char c : ascii) {
    utf16le.push_back(c);
    utf16le.push_back('\0');
  }
  auto le = AnvilAnnotation::Parse(utf16le, "le.anvil");
  ASSERT_TRUE(le.has_value()) << le.error().ToString();
  EXPECT_EQ(le->Tracks()[0].name, "x");
  EXPECT_EQ(le->Serialize(), utf16le);

  const std::string latin1 =
      "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<annotation>\n  "
      "<body>\n"
      "    <track name=\"M\xFC"
      "ller\" type=\"primary\" />\n  </body>\n</annotation>\n";
  auto l1 = AnvilAnnotation::Parse(latin1, "l1.anvil");
  ASSERT_TRUE(l1.has_value()) << l1.error().ToString();
  EXPECT_EQ(l1->Tracks()[0].name, "M\xC3\xBCller");
  EXPECT_EQ(l1->Serialize(), latin1);
  // A name ISO-8859-1 cannot hold becomes a character reference.
  ASSERT_TRUE(l1->AddElement("\xE2\x86\x92", 0, 0.0, 1.0).has_value());
  EXPECT_NE(l1->Serialize().find("<track name=\"&#x2192;\" type=\"primary\">"),
            std::string::npos);
  auto again = AnvilAnnotation::Parse(l1->Serialize(), "l1.anvil");
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->Tracks()[1].name, "\xE2\x86\x92");
}

TEST(AnvilAnnotation, SaveIsAtomic) {
  const std::string dir = TempDir("anvil-annotation-save");
  const std::string path = dir + "/a.anvil";
  AnvilAnnotation doc = AnvilAnnotation::Create("s.xml", "v.mp4");
  ASSERT_TRUE(doc.AddElement("gesture", 0, 1.0, 2.0).has_value());
  ASSERT_TRUE(doc.Save(path).has_value());
  const std::string first = *ReadFile(path);
  ASSERT_TRUE(doc.AddElement("gesture", 1, 3.0, 4.0).has_value());

  // The write fails half way (file size limit, the EFBIG of a full disk):
  // the old file must survive whole, with no temporary file left behind.
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  rlimit small = old_limit;
  small.rlim_cur = 64;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  auto failed = doc.Save(path);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &old_limit), 0);
  ASSERT_FALSE(failed.has_value());
  EXPECT_EQ(failed.error().code, ErrorCode::kIo);
  EXPECT_EQ(*ReadFile(path), first);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            1);

  ASSERT_TRUE(doc.Save(path).has_value());
  auto loaded = AnvilAnnotation::Load(path);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().ToString();
  EXPECT_EQ(loaded->Tracks()[0].elements.size(), 2u);
  EXPECT_EQ(loaded->Serialize(), doc.Serialize());
}

// ---------------------------------------------------------------------------
// The example in examples/: a left-arm wave of the default humanoid.

// What examples/gestures.anvil holds; the DISABLED_ test below rewrites the
// file from it.
AnvilAnnotation MakeExample(const Skeleton& skel) {
  auto doc = AnvilAnnotation::Parse(R"(<?xml version="1.0" encoding="UTF-8"?>
<annotation>
  <head>
    <specification src="gesture-spec.xml" />
    <video src="gestures.mp4" master="true" />
    <info key="coder" type="String">posebridge</info>
    <info key="encoding" type="String">UTF8</info>
  </head>
  <body>
    <track name="gesture" type="primary">
      <el index="0" start="1" end="2.4">
        <attribute name="phase">preparation</attribute>
      </el>
      <el index="1" start="2.4" end="3.6">
        <attribute name="phase">stroke</attribute>
      </el>
    </track>
  </body>
</annotation>
)",
                                    "example");
  EXPECT_TRUE(doc.has_value());
  const size_t shoulder = Ju(skel, "l_shoulder");
  const size_t elbow = Ju(skel, "l_elbow");
  // Raised: the arm swings out sideways about Z, 10 degrees above horizontal.
  const Quat raised = AxisAngle(Vec3::UnitZ(), 100 * kDeg);
  // Ready to wave: the upper arm also turns out about its own axis, so that
  // the elbow (a hinge about its local X) bends the forearm up.
  const Quat turned = raised * AxisAngle(Vec3::UnitY(), 90 * kDeg);
  // Elbow flexion turns about -X (Vec3(-1, 0, 0), not -UnitX(), whose -0
  // components would be written as "-0").
  auto key = [&](double t, const Quat& s, double flexion_deg) {
    KeyPose k{t, static_cast<int64_t>(std::lround(t * 25)), Pose::Rest(skel)};
    k.pose.local_rotations[shoulder] = s;
    if (flexion_deg != 0) {
      k.pose.local_rotations[elbow] =
          AxisAngle(Vec3(-1, 0, 0), flexion_deg * kDeg);
    }
    return k;
  };
  KeyPoseTrack raise, wave;
  EXPECT_TRUE(raise.Insert(skel, key(1.0, Quat::Identity(), 0)).has_value());
  EXPECT_TRUE(raise.Insert(skel, key(1.6, raised, 0)).has_value());
  EXPECT_TRUE(raise.Insert(skel, key(2.2, turned, 90)).has_value());
  // The stroke: the forearm sways 30 degrees out and in about the vertical.
  EXPECT_TRUE(wave.Insert(skel, key(2.8, turned, 60)).has_value());
  EXPECT_TRUE(wave.Insert(skel, key(3.2, turned, 120)).has_value());
  EXPECT_TRUE(doc->WriteKeyPoses(skel, "gesture", 0, raise).has_value());
  EXPECT_TRUE(doc->WriteKeyPoses(skel, "gesture", 1, wave).has_value());
  return std::move(*doc);
}

TEST(AnvilAnnotation, DISABLED_RegenerateExample) {
  const Skeleton skel = DefaultHumanoid();
  ASSERT_TRUE(MakeExample(skel)
                  .Save(SourcePath("examples/gestures.anvil"))
                  .has_value());
}

TEST(AnvilAnnotation, ExampleHoldsAPlausibleWave) {
  const Skeleton skel = DefaultHumanoid();
  const std::string path = SourcePath("examples/gestures.anvil");
  auto doc = AnvilAnnotation::Load(path);
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  EXPECT_EQ(doc->Serialize(), MakeExample(skel).Serialize())
      << "examples/gestures.anvil is stale: run anvil_annotation_test "
         "--gtest_also_run_disabled_tests --gtest_filter=*RegenerateExample";
  EXPECT_EQ(doc->specification_src(), "gesture-spec.xml");
  auto spec = AnvilSpec::Load(
      (std::filesystem::path(path).parent_path() / doc->specification_src())
          .string());
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  ASSERT_NE(spec->FindTrack("gesture"), nullptr);
  EXPECT_EQ(spec->FindTrack("gesture")->FindAttribute("pose")->skeleton,
            "default");

  const auto tracks = doc->Tracks();
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(Indices(tracks[0]), (std::vector<int64_t>{0, 1}));
  auto raise = doc->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(raise.has_value()) << raise.error().ToString();
  auto wave = doc->ReadKeyPoses(skel, "gesture", 1);
  ASSERT_TRUE(wave.has_value()) << wave.error().ToString();
  ASSERT_EQ(raise->size(), 3u);
  ASSERT_EQ(wave->size(), 2u);
  EXPECT_EQ(raise->keys()[0].time_s, 1.0);
  EXPECT_EQ(raise->keys()[1].time_s, 1.6);
  EXPECT_EQ(raise->keys()[2].time_s, 2.2);
  EXPECT_EQ(raise->keys()[2].frame, 55);
  EXPECT_EQ(wave->keys()[1].time_s, 3.2);
  EXPECT_QUAT_NEAR(
      Quat::Identity(),
      raise->keys()[0].pose.local_rotations[Ju(skel, "l_shoulder")], 0.0);
  EXPECT_QUAT_NEAR(
      AxisAngle(Vec3::UnitZ(), 100 * kDeg),
      raise->keys()[1].pose.local_rotations[Ju(skel, "l_shoulder")], 1e-15);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -90 * kDeg),
                   raise->keys()[2].pose.local_rotations[Ju(skel, "l_elbow")],
                   1e-15);

  // Where the hand goes (FK, metres): hanging, out to the side, up.
  auto model = [&](const Pose& p, std::string_view joint) {
    std::vector<Transform> m(static_cast<size_t>(skel.num_joints()));
    EXPECT_TRUE(LocalToModel(skel, p, m));
    return m[Ju(skel, joint)].translation_m;
  };
  const Pose& rest = raise->keys()[0].pose;
  const Pose& out = raise->keys()[1].pose;
  const Pose& up = raise->keys()[2].pose;
  EXPECT_LT(model(rest, "l_wrist").y(), model(rest, "l_shoulder").y() - 0.5);
  EXPECT_GT(model(out, "l_wrist").x(), model(out, "l_shoulder").x() + 0.5);
  EXPECT_GT(model(out, "l_wrist").y(), model(out, "l_shoulder").y());
  EXPECT_GT(model(up, "l_wrist").y(), model(up, "l_elbow").y() + 0.25);
  EXPECT_NEAR(model(up, "l_wrist").z(), 0.0, 1e-9);
  // The wave swings the forearm out and in, in the frontal plane.
  const Vec3 elbow_at = model(wave->keys()[0].pose, "l_elbow");
  EXPECT_GT(model(wave->keys()[0].pose, "l_wrist").x(), elbow_at.x() + 0.05);
  EXPECT_LT(model(wave->keys()[1].pose, "l_wrist").x(), elbow_at.x() - 0.05);
  // Only the left arm moves.
  for (const KeyPose& k : wave->keys()) {
    for (int j = 0; j < skel.num_joints(); ++j) {
      const std::string& name = skel.name(j);
      if (name == "l_shoulder" || name == "l_elbow") continue;
      EXPECT_QUAT_NEAR(Quat::Identity(),
                       k.pose.local_rotations[static_cast<size_t>(j)], 0.0)
          << name;
    }
  }
}

// ---------------------------------------------------------------------------
// Conformance: files saved by ANVIL itself.

const char* const kSharedAnnotations[] = {
    "anvil/anvil-examples/twoPeople.anvil",
    "anvil/anvil-examples/twoPeople.anvil.backup",
    "anvil/poemnet/89693fdb36a54922b003d019918f2182_01.anvil",
    "anvil/poemnet/89693fdb36a54922b003d019918f2182_02.anvil",
    "anvil/poemnet/89693fdb36a54922b003d019918f2182_03.anvil",
    "anvil/poemnet/691f7df69d7043f5921c7f3698fc0aea_01.anvil",
};

TEST(AnvilAnnotationShared, UnmodifiedFilesComeBackByteForByte) {
  PB_REQUIRE_SHARED_DATA("anvil");
  for (const char* file : kSharedAnnotations) {
    const std::string path = SharedDataPath(file);
    auto bytes = ReadFile(path);
    ASSERT_TRUE(bytes.has_value()) << bytes.error().ToString();
    auto doc = AnvilAnnotation::Parse(*bytes, path);
    ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
    const std::string out = doc->Serialize();
    EXPECT_EQ(out.size(), bytes->size()) << file;
    EXPECT_TRUE(out == *bytes) << file << " differs from Parse+Serialize";
  }
}

TEST(AnvilAnnotationShared, TwoPeopleUtf16) {
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/twoPeople.anvil");
  auto doc = AnvilAnnotation::Load(
      SharedDataPath("anvil/anvil-examples/twoPeople.anvil"));
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  EXPECT_EQ(doc->specification_src(), "mySpec.xml");
  const auto tracks = doc->Tracks();
  std::vector<std::string> names, types;
  std::vector<size_t> counts;
  for (const AnvilTrackInfo& t : tracks) {
    names.push_back(t.name);
    types.push_back(t.type);
    counts.push_back(t.elements.size());
  }
  EXPECT_EQ(names, (std::vector<std::string>{
                       "words", "gesture phase", "movement", "hands.left",
                       "gesture phrase", "objects", "beats", "subdiv"}));
  EXPECT_EQ(types, (std::vector<std::string>{"primary", "primary", "primary",
                                             "primary", "primary", "set",
                                             "primarypoint", "subdivision"}));
  EXPECT_EQ(counts, (std::vector<size_t>{2, 2, 4, 2, 2, 2, 5, 4}));

  const AnvilElementInfo& word = tracks[0].elements[0];
  EXPECT_EQ(word.start_s, 11.0);
  EXPECT_EQ(word.end_s, 15.434);
  EXPECT_EQ(tracks[0].elements[1].end_s, 45.0);
  for (const AnvilElementInfo& e : tracks[5].elements) {
    EXPECT_FALSE(e.start_s || e.end_s || e.time_s) << "set element " << e.index;
  }
  const AnvilElementInfo& beat = tracks[6].elements[2];
  EXPECT_EQ(beat.index, 2);
  EXPECT_EQ(beat.time_s, 9.739);
  EXPECT_FALSE(beat.start_s.has_value());
  EXPECT_FALSE(beat.end_s.has_value());
  const auto& subdiv = tracks[7].elements;
  EXPECT_EQ(Indices(tracks[7]), (std::vector<int64_t>{0, 1, 2, 3}));
  EXPECT_FALSE(subdiv[0].start_s.has_value());
  EXPECT_EQ(subdiv[1].start_s, 3.521);
  EXPECT_FALSE(subdiv[1].end_s.has_value());
  EXPECT_EQ(subdiv[3].start_s, 10.043);

  // Edit it: UTF-16 BE with BOM and CRLF survive, and only the new
  // attribute is new.
  const Skeleton skel = DefaultHumanoid();
  const std::string before = doc->Serialize();
  KeyPoseTrack keys;
  KeyPose k{12.5, 312, Pose::Rest(skel)};
  k.pose.local_rotations[Ju(skel, "r_shoulder")] =
      AxisAngle(Vec3::UnitZ(), -1.0);
  k.pose.root_translation_m = Vec3(0.25, 0.98, -0.5);
  ASSERT_TRUE(keys.Insert(skel, k).has_value());
  ASSERT_TRUE(doc->WriteKeyPoses(skel, "gesture phase", 1, keys).has_value());
  const std::string after = doc->Serialize();
  ASSERT_GE(after.size(), 2u);
  EXPECT_EQ(after.substr(0, 2), "\xFE\xFF");
  EXPECT_NE(after.find(U16("<root x=\"0.25\" y=\"0.98\" z=\"-0.5\" />\r\n")),
            std::string::npos);
  EXPECT_EQ(WithoutLines(after, U16("<attribute name=\"pose\">"),
                         U16("</attribute>"), U16("\r\n")),
            before);
  auto reread = AnvilAnnotation::Parse(after, "edited.anvil");
  ASSERT_TRUE(reread.has_value()) << reread.error().ToString();
  auto back = reread->ReadKeyPoses(skel, "gesture phase", 1);
  ASSERT_TRUE(back.has_value()) << back.error().ToString();
  ASSERT_EQ(back->size(), 1u);
  EXPECT_EQ(back->keys()[0].pose.root_translation_m, Vec3(0.25, 0.98, -0.5));
  EXPECT_EQ(back->keys()[0].frame, 312);
}

TEST(AnvilAnnotationShared, PoemnetIdsAndFloat32Times) {
  PB_REQUIRE_SHARED_DATA("anvil/poemnet");
  auto doc = AnvilAnnotation::Load(SharedDataPath(
      "anvil/poemnet/89693fdb36a54922b003d019918f2182_02.anvil"));
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  EXPECT_EQ(doc->specification_src(), "poem.xml");
  auto tracks = doc->Tracks();
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].name, "operative steps");
  EXPECT_EQ(Indices(tracks[0]), (std::vector<int64_t>{0, 1, 2, 4, 10}));
  EXPECT_EQ(tracks[0].elements[0].start_s, 849.76001);
  EXPECT_EQ(tracks[0].elements[1].end_s, 1031.80005);
  EXPECT_EQ(tracks[0].elements[4].start_s, 6730.72);

  // Indices are ids: element 10 is the fifth, and 3 is free.
  const Skeleton skel = DefaultHumanoid();
  KeyPoseTrack keys;
  ASSERT_TRUE(keys.Insert(skel, KeyPose{6800.04, 170001, Pose::Rest(skel)})
                  .has_value());
  ASSERT_TRUE(
      doc->WriteKeyPoses(skel, "operative steps", 10, keys).has_value());
  EXPECT_EQ(doc->ReadKeyPoses(skel, "operative steps", 10)->keys()[0].time_s,
            6800.04);
  EXPECT_EQ(doc->ReadKeyPoses(skel, "operative steps", 3).error().code,
            ErrorCode::kNotFound);
  EXPECT_EQ(doc->AddElement("operative steps", 4, 1.0, 2.0).error().code,
            ErrorCode::kInvalidArgument);
  ASSERT_TRUE(
      doc->AddElement("operative steps", 3, 2300.0, 2350.0).has_value());
  EXPECT_EQ(Indices(doc->Tracks()[0]),
            (std::vector<int64_t>{0, 1, 2, 3, 4, 10}));
  const std::string text = doc->Serialize();
  EXPECT_NE(
      text.find("<el index=\"2\" start=\"1046.31995\" end=\"2250.47998\">"),
      std::string::npos);
  EXPECT_NE(text.find("<el index=\"3\" start=\"2300\" end=\"2350\" />"),
            std::string::npos);
}

}  // namespace
}  // namespace pb
