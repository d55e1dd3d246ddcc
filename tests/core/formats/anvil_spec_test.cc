#include "core/formats/anvil_spec.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/file.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using ::pb::testing::SharedDataPath;
using ::pb::testing::SourcePath;
using ::pb::testing::TempDir;

std::vector<std::string> TrackNames(const AnvilSpec& spec) {
  std::vector<std::string> names;
  for (const AnvilTrackSpec& t : spec.tracks()) names.push_back(t.name);
  return names;
}

constexpr std::string_view kSpec = R"(<?xml version="1.0" encoding="UTF-8"?>
<annotation-spec>
  <head>
    <valuetype-def>
      <valueset name="phaseType">
        <value-el>preparation</value-el>
        <value-el><doc>the <b>main</b> part</doc> stroke </value-el>
      </valueset>
    </valuetype-def>
  </head>
  <body>
    <!-- a comment -->
    <track-spec name="words" type="primary">
      <attribute name="token" valuetype="String" />
    </track-spec>
    <group name="gesture" collapse="true">
      <track-spec name="phase" type="primary">
        <attribute name="type" valuetype="phaseType" />
        <attribute name="pose" valuetype="TimestampedPose" skeleton="puppet.dae" />
        <attribute name="pose2" valuetype="TimestampedPose" />
      </track-spec>
      <group name="inner">
        <track-spec name="phrase" type="span" ref="gesture.phase">
          <attribute name="hand">
            <value-el key="l" color="red">left</value-el>
            <value-el>right</value-el>
          </attribute>
        </track-spec>
      </group>
    </group>
    <set-spec name="objects">
      <attribute name="name" valuetype="String" display="true" />
    </set-spec>
  </body>
</annotation-spec>
)";

TEST(AnvilSpec, ReadsTracksGroupsAttributesAndValueSets) {
  auto spec = AnvilSpec::Parse(kSpec, "mem.xml");
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  EXPECT_TRUE(spec->warnings().empty());
  EXPECT_EQ(TrackNames(*spec),
            (std::vector<std::string>{"words", "gesture.phase",
                                      "gesture.inner.phrase", "objects"}));
  const AnvilTrackSpec* phase = spec->FindTrack("gesture.phase");
  ASSERT_NE(phase, nullptr);
  EXPECT_EQ(phase->type, "primary");
  ASSERT_EQ(phase->attributes.size(), 3u);
  EXPECT_EQ(phase->attributes[0].valuetype, "phaseType");
  EXPECT_EQ(phase->attributes[0].values,
            (std::vector<std::string>{"preparation", "stroke"}));
  EXPECT_EQ(phase->attributes[0].skeleton, "");
  const AnvilAttributeSpec* pose = phase->FindAttribute("pose");
  ASSERT_NE(pose, nullptr);
  EXPECT_EQ(pose->valuetype, "TimestampedPose");
  EXPECT_EQ(pose->skeleton, "puppet.dae");
  EXPECT_EQ(phase->FindAttribute("pose2")->skeleton, "default");

  const AnvilTrackSpec* phrase = spec->FindTrack("gesture.inner.phrase");
  ASSERT_NE(phrase, nullptr);
  EXPECT_EQ(phrase->type, "span");
  EXPECT_EQ(phrase->ref, "gesture.phase");
  ASSERT_EQ(phrase->attributes.size(), 1u);
  EXPECT_EQ(phrase->attributes[0].valuetype, "");
  EXPECT_EQ(phrase->attributes[0].values,
            (std::vector<std::string>{"left", "right"}));
  EXPECT_EQ(spec->FindTrack("objects")->type, "set");
  EXPECT_EQ(spec->FindTrack("phase"), nullptr) << "names are group-qualified";
  EXPECT_EQ(spec->Serialize(), kSpec);
}

TEST(AnvilSpec, ReportsMissingNamesWithLineAndPath) {
  const std::string text =
      "<?xml version=\"1.0\"?>\n"                         // 1
      "<annotation-spec>\n"                               // 2
      "  <body>\n"                                        // 3
      "    <track-spec name=\"a\" type=\"primary\"/>\n"   // 4
      "    <group name=\"g\">\n"                          // 5
      "      <track-spec name=\"b\" type=\"primary\">\n"  // 6
      "        <attribute valuetype=\"String\"/>\n"       // 7
      "      </track-spec>\n"
      "    </group>\n"
      "  </body>\n"
      "</annotation-spec>\n";
  auto spec = AnvilSpec::Parse(text, "bad.xml");
  ASSERT_FALSE(spec.has_value());
  EXPECT_EQ(spec.error().code, ErrorCode::kParse);
  EXPECT_EQ(spec.error().file, "bad.xml");
  EXPECT_EQ(spec.error().line, 7);
  EXPECT_EQ(spec.error().column, 9);
  EXPECT_EQ(spec.error().element_path,
            "/annotation-spec/body/group[1]/track-spec[1]/attribute[1]");
  EXPECT_EQ(spec.error().ToString(),
            "bad.xml:7:9: <attribute> has no name (element "
            "/annotation-spec/body/group[1]/track-spec[1]/attribute[1])");
}

TEST(AnvilSpec, ReportsMalformedXmlAndWrongRoot) {
  auto broken = AnvilSpec::Parse(
      "<annotation-spec>\n<body>\n</annotation-spec>\n", "x.xml");
  ASSERT_FALSE(broken.has_value());
  EXPECT_EQ(broken.error().code, ErrorCode::kParse);
  EXPECT_EQ(broken.error().line, 3);

  auto annotation =
      AnvilSpec::Parse("<annotation><body/></annotation>", "y.anvil");
  ASSERT_FALSE(annotation.has_value());
  EXPECT_EQ(annotation.error().element_path, "/annotation");
  EXPECT_NE(annotation.error().message.find("not an ANVIL specification"),
            std::string::npos);

  auto encoding = AnvilSpec::Parse(
      "<?xml version=\"1.0\" encoding=\"KOI8-R\"?><annotation-spec/>", "z.xml");
  ASSERT_FALSE(encoding.has_value());
  EXPECT_EQ(encoding.error().code, ErrorCode::kUnsupported);

  auto missing = AnvilSpec::Load("/nonexistent/spec.xml");
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(missing.error().file, "/nonexistent/spec.xml");
}

TEST(AnvilSpec, AcceptsTheMisspelledRootWithAWarning) {
  auto spec = AnvilSpec::Parse(
      "<annotaion-spec><body><track-spec name=\"w\" type=\"primary\"/></body>"
      "</annotaion-spec>",
      "m.xml");
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  ASSERT_EQ(spec->warnings().size(), 1u);
  EXPECT_NE(spec->warnings()[0].find("annotaion-spec"), std::string::npos);
  EXPECT_EQ(TrackNames(*spec), std::vector<std::string>{"w"});
}

TEST(AnvilSpec, ReadsIsoLatin1) {
  std::string text =
      "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<annotation-spec><body>"
      "<track-spec name=\"M\xFC"
      "ller\" type=\"primary\"/></body></annotation-spec>\n";
  auto spec = AnvilSpec::Parse(text, "latin1.xml");
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  EXPECT_EQ(TrackNames(*spec), std::vector<std::string>{"M\xC3\xBCller"});
  EXPECT_EQ(spec->Serialize(), text)
      << "a parsed spec is written back as it was read";
}

TEST(AnvilSpec, MakePoseSpecRoundTrips) {
  const AnvilSpec made = AnvilSpec::MakePoseSpec("hands.left", "default");
  ASSERT_EQ(made.tracks().size(), 1u);
  auto parsed = AnvilSpec::Parse(made.Serialize(), "made.xml");
  ASSERT_TRUE(parsed.has_value()) << parsed.error().ToString() << "\n"
                                  << made.Serialize();
  EXPECT_TRUE(parsed->warnings().empty());
  for (const AnvilSpec* spec :
       {&made, static_cast<const AnvilSpec*>(&*parsed)}) {
    const AnvilTrackSpec* t = spec->FindTrack("hands.left");
    ASSERT_NE(t, nullptr) << spec->Serialize();
    EXPECT_EQ(t->type, "primary");
    ASSERT_EQ(t->attributes.size(), 1u);
    EXPECT_EQ(t->attributes[0].name, "pose");
    EXPECT_EQ(t->attributes[0].valuetype, "TimestampedPose");
    EXPECT_EQ(t->attributes[0].skeleton, "default");
  }
  EXPECT_NE(made.Serialize().find("<group name=\"hands\">"), std::string::npos);
  EXPECT_NE(made.Serialize().find(
                "<attribute name=\"pose\" valuetype=\"TimestampedPose\" "
                "skeleton=\"default\" />"),
            std::string::npos);
}

TEST(AnvilSpec, SaveIsAtomic) {
  const std::string dir = TempDir("anvil-spec-save");
  const std::string path = dir + "/spec.xml";
  ASSERT_TRUE(WriteFileAtomic(path, "old contents").has_value());
  const AnvilSpec spec = AnvilSpec::MakePoseSpec("gesture", "default");

  // A write that fails half way (file size limit: the same EFBIG a full disk
  // gives) must leave the old file as it was and no temporary file behind.
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  rlimit small = old_limit;
  small.rlim_cur = 16;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  auto failed = spec.Save(path);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &old_limit), 0);
  ASSERT_FALSE(failed.has_value());
  EXPECT_EQ(failed.error().code, ErrorCode::kIo);
  EXPECT_EQ(*ReadFile(path), "old contents");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            1);

  ASSERT_TRUE(spec.Save(path).has_value());
  auto loaded = AnvilSpec::Load(path);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().ToString();
  EXPECT_EQ(loaded->Serialize(), spec.Serialize());
}

TEST(AnvilSpec, ReadsTheExampleSpec) {
  auto spec = AnvilSpec::Load(SourcePath("examples/gesture-spec.xml"));
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  EXPECT_TRUE(spec->warnings().empty());
  const AnvilTrackSpec* gesture = spec->FindTrack("gesture");
  ASSERT_NE(gesture, nullptr);
  EXPECT_EQ(gesture->type, "primary");
  const AnvilAttributeSpec* phase = gesture->FindAttribute("phase");
  ASSERT_NE(phase, nullptr);
  EXPECT_EQ(phase->values, (std::vector<std::string>{"preparation", "stroke",
                                                     "hold", "retraction"}));
  const AnvilAttributeSpec* pose = gesture->FindAttribute("pose");
  ASSERT_NE(pose, nullptr);
  EXPECT_EQ(pose->valuetype, "TimestampedPose");
  EXPECT_EQ(pose->skeleton, "default");
}

// Conformance: ANVIL's own example specs and two real coding schemes.

TEST(AnvilSpecShared, MisspelledRootOfMySpec) {
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/mySpec.xml");
  auto spec =
      AnvilSpec::Load(SharedDataPath("anvil/anvil-examples/mySpec.xml"));
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  ASSERT_EQ(spec->warnings().size(), 1u);
  EXPECT_NE(spec->warnings()[0].find("annotaion-spec"), std::string::npos);
  EXPECT_EQ(
      TrackNames(*spec),
      (std::vector<std::string>{
          "words", "gesture phase", "movement", "hands.left", "hands.right",
          "wave", "gesture phrase", "objects", "beats", "subdiv"}));
  EXPECT_EQ(spec->FindTrack("hands.right")->ref, "hands.left");
  EXPECT_EQ(spec->FindTrack("subdiv")->type, "subdivision");
  EXPECT_EQ(spec->FindTrack("subdiv")->ref, "gesture phrase");
  EXPECT_EQ(spec->FindTrack("movement")->attributes[0].values,
            (std::vector<std::string>{"up", "down"}));
  EXPECT_EQ(spec->FindTrack("gesture phase")->attributes[0].values,
            (std::vector<std::string>{"preparation", "stroke", "hold",
                                      "retraction"}));
  const AnvilTrackSpec* phrase = spec->FindTrack("gesture phrase");
  ASSERT_EQ(phrase->attributes.size(), 4u);
  EXPECT_EQ(phrase->attributes[1].valuetype, "MultiLink(words)");
  EXPECT_EQ(phrase->attributes[3].valuetype, "ReciprocalLink(gesture)");
  EXPECT_EQ(spec->FindTrack("objects")->type, "set");
}

TEST(AnvilSpecShared, TrackTypesShowcase) {
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/track-types.xml");
  auto spec =
      AnvilSpec::Load(SharedDataPath("anvil/anvil-examples/track-types.xml"));
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  EXPECT_TRUE(spec->warnings().empty());
  EXPECT_EQ(
      TrackNames(*spec),
      (std::vector<std::string>{
          "base types.primary", "base types.point", "secondary types.singleton",
          "secondary types.span", "secondary types.subdivision"}));
  EXPECT_EQ(spec->FindTrack("base types.point")->type, "primarypoint");
  EXPECT_EQ(spec->FindTrack("secondary types.singleton")->ref,
            "base types.primary");
  EXPECT_EQ(spec->FindTrack("secondary types.singleton")->attributes[0].name,
            "check this");
  EXPECT_EQ(
      spec->FindTrack("secondary types.subdivision")->attributes[1].valuetype,
      "MultiLink");
  EXPECT_EQ(spec->FindTrack("base types.primary")->attributes[0].values,
            (std::vector<std::string>{"just", "a", "little", "test"}));
}

TEST(AnvilSpecShared, LargeLatin1SchemeWithTimestampedPoints) {
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/gesture-spec-spatial.xml");
  const std::string path =
      SharedDataPath("anvil/anvil-examples/gesture-spec-spatial.xml");
  auto spec = AnvilSpec::Load(path);
  ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
  EXPECT_EQ(TrackNames(*spec),
            (std::vector<std::string>{"take", "trl", "ling.i-phrase",
                                      "ling.rst", "gesture.phase",
                                      "gesture.phrase", "gesture.group"}));
  const AnvilAttributeSpec* trajectory =
      spec->FindTrack("gesture.phase")->FindAttribute("trajectory");
  ASSERT_NE(trajectory, nullptr);
  EXPECT_EQ(trajectory->valuetype, "TimestampedPoints");
  EXPECT_EQ(trajectory->skeleton, "");
  // ISO-8859-1 "L\xF6ffler" arrives as UTF-8.
  bool found = false;
  for (const AnvilTrackSpec& t : spec->tracks()) {
    for (const AnvilAttributeSpec& a : t.attributes) {
      for (const std::string& v : a.values)
        found |= v ==
                 "L\xC3\xB6"
                 "ffler";
    }
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(spec->Serialize(), *ReadFile(path));
}

TEST(AnvilSpecShared, EveryExampleSpecParses) {
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples");
  const std::vector<std::pair<std::string, size_t>> files = {
      {"anvil/anvil-examples/example-step1.xml", 1},
      {"anvil/anvil-examples/example-step7.xml", 4},
      {"anvil/anvil-examples/example-step9.xml", 0},
      {"anvil/anvil-examples/example-step10-point.xml", 0},
      {"anvil/anvil-examples/example-step11-subdivision.xml", 0},
      {"anvil/anvil-examples/sample.xml", 4},
      {"anvil/keraal/keraalSpec.xml", 3},
  };
  for (const auto& [file, expected_tracks] : files) {
    auto spec = AnvilSpec::Load(SharedDataPath(file));
    ASSERT_TRUE(spec.has_value()) << spec.error().ToString();
    EXPECT_TRUE(spec->warnings().empty())
        << file << ": " << spec->warnings()[0];
    if (expected_tracks > 0) {
      EXPECT_EQ(spec->tracks().size(), expected_tracks) << file;
    }
    for (const AnvilTrackSpec& t : spec->tracks()) {
      EXPECT_FALSE(t.type.empty()) << file << ": " << t.name;
    }
  }
  auto keraal = AnvilSpec::Load(SharedDataPath("anvil/keraal/keraalSpec.xml"));
  ASSERT_TRUE(keraal.has_value());
  const AnvilTrackSpec* global = keraal->FindTrack("Global evaluation");
  ASSERT_NE(global, nullptr);
  EXPECT_EQ(global->attributes[0].name, "evaluation");
  EXPECT_EQ(global->attributes[0].values,
            (std::vector<std::string>{"Correct", "Incorrect", "Incomplete",
                                      "Motionless"}));
  auto step7 =
      AnvilSpec::Load(SharedDataPath("anvil/anvil-examples/example-step7.xml"));
  ASSERT_TRUE(step7.has_value());
  EXPECT_EQ(step7->FindTrack("gesture.phrase")->attributes[0].values,
            (std::vector<std::string>{"deictic", "iconic", "emblem", "beat"}));
}

}  // namespace
}  // namespace pb
