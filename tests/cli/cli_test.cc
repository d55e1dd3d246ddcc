// The posebridge command, end to end: in-process through Run() for output
// and files, and through the built binary for exit codes and stderr.
#include "cli/cli.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/formats/anvil_annotation.h"
#include "core/formats/anvil_spec.h"
#include "core/io/file.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "simulators/virtual_puppet.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"
#include "tests/helpers/run_cli.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using testing::RunCli;
using testing::RunResult;

std::vector<nlohmann::json> JsonLines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

Quat JsonQuat(const nlohmann::json& j) {
  return QuatFromWxyz(j[0].get<double>(), j[1].get<double>(), j[2].get<double>(),
                      j[3].get<double>());
}

const std::string kExample = testing::SourcePath("examples/virtual-puppet-wave.hid");

TEST(CliReplay, PrintsOnePoseLinePerFrameWithTheScriptedAngles) {
  const RunResult r = RunCli({"replay", kExample, "--fast", "--jsonl"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 201u);
  const Skeleton skel = DefaultHumanoid();
  for (size_t i = 0; i < lines.size(); ++i) {
    const auto& l = lines[i];
    ASSERT_EQ(l["frame"].get<int64_t>(), static_cast<int64_t>(i));
    ASSERT_EQ(l["joints"].size(), 17u);
    ASSERT_EQ(l["positions"].size(), 17u);
  }
  // At t = 1.8 s the script holds the elbow at -80 degrees about X and the
  // shoulder at Z 120, X -20 (WaveScript's third key).
  const auto& key = lines[90];
  EXPECT_DOUBLE_EQ(key["t"].get<double>(), 1.8);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -80 * kDeg), JsonQuat(key["joints"]["l_elbow"]), 1e-6);
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitZ(), 120 * kDeg) * AxisAngle(Vec3::UnitX(), -20 * kDeg),
                   JsonQuat(key["joints"]["l_shoulder"]), 1e-6);
  // Positions are FK of the printed rotations.
  Pose pose = Pose::Rest(skel);
  for (int j = 0; j < skel.num_joints(); ++j) {
    pose.local_rotations[static_cast<size_t>(j)] = JsonQuat(key["joints"][skel.name(j)]);
  }
  std::vector<Transform> m(static_cast<size_t>(skel.num_joints()));
  ASSERT_TRUE(LocalToModel(skel, pose, m));
  const auto& wrist = key["positions"]["l_wrist"];
  EXPECT_VEC3_NEAR(m[7].translation_m,
                   Vec3(wrist[0].get<double>(), wrist[1].get<double>(), wrist[2].get<double>()),
                   1e-12);
}

TEST(CliReplay, SummarizesWithoutJsonl) {
  const RunResult r = RunCli({"replay", kExample, "--fast"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("201 poses"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("4 capture presses"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no faults"), std::string::npos) << r.out;
}

TEST(CliRecord, RecordingTheSimulatorWritesTheBundledExample) {
  const std::string dir = testing::TempDir("cli-record");
  const RunResult r = RunCli({"record", "--device", "sim:virtual-puppet", "-o", dir + "/wave.hid"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(*ReadFile(dir + "/wave.hid"), *ReadFile(kExample));
}

TEST(CliCapture, StoresOneKeyPerButtonPressAndExportsCollada) {
  const std::string dir = testing::TempDir("cli-capture");
  const RunResult r = RunCli({"capture", "--replay", kExample, "-o", dir + "/out/wave.anvil",
                           "--collada", dir + "/out/wave.dae", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_EQ(report["keys"].size(), 4u);
  EXPECT_EQ(report["keys"][1]["frame"].get<int64_t>(), 45) << "1.8 s at 25 fps";
  ASSERT_TRUE(std::filesystem::exists(dir + "/out/wave.dae"));
  ASSERT_TRUE(std::filesystem::exists(dir + "/out/wave.spec.xml"));

  const Skeleton skel = DefaultHumanoid();
  auto doc = AnvilAnnotation::Load(dir + "/out/wave.anvil");
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  EXPECT_EQ(doc->specification_src(), "wave.spec.xml");
  auto keys = doc->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 4u);
  const double times[] = {1.0, 1.8, 2.6, 3.4};
  const double elbow_deg[] = {-30, -80, -40, -95};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(keys->keys()[i].time_s, times[i], 1e-9);
    EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), elbow_deg[i] * kDeg),
                     keys->keys()[i].pose.local_rotations[6], 1e-6);
  }
}

TEST(CliCapture, AKeyCapturedWhileASegmentIsPulledOutHasThatArmAtRest) {
  // The forearm (l_elbow and the l_wrist below it) is out from 1.5 to 2.0 s:
  // the key at 1.8 s has it at rest, the others as the puppet was bent.
  const std::string dir = testing::TempDir("cli-capture-segment");
  const RunResult r = RunCli({"capture", "--replay", kExample, "-o", dir + "/wave.anvil",
                              "--faults", "detach=1.5:l_elbow,attach=2.0:l_elbow"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("captured 4 key poses"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("segments: 2 joints detached, 2 attached"), std::string::npos) << r.out;
  auto doc = AnvilAnnotation::Load(dir + "/wave.anvil");
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  auto keys = doc->ReadKeyPoses(DefaultHumanoid(), "gesture", 0);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 4u);
  const double elbow_deg[] = {-30, 0, -40, -95};
  for (size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), elbow_deg[i] * kDeg),
                     keys->keys()[i].pose.local_rotations[6], 1e-6);
  }
}

TEST(CliCapture, TheUndoButtonTakesBackTheLastKeyOfTheSession) {
  // The wave session with undo pressed at 2.2 s (after the 1.8 s key) and
  // at 3.8 s (after the 3.4 s key): 1.0 and 2.6 s are left.
  const std::string dir = testing::TempDir("cli-capture-undo");
  PuppetScript script = WaveScript();
  script.undo_presses_s = {2.2, 3.8};
  auto rec = RecordVirtualPuppet(DefaultPuppetSpec(), script);
  ASSERT_TRUE(rec.has_value()) << rec.error().ToString();
  const std::string hid = dir + "/undo.hid";
  ASSERT_TRUE(WriteFileAtomic(hid, SerializeHidRecording(*rec)).has_value());
  const RunResult r = RunCli({"capture", "--replay", hid, "-o", dir + "/undo.anvil"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("captured 2 key poses from replay:" + hid + " at 1.00 2.60 s (no faults); 2 undone"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("undo at t=2.20 s: took back the key at 1.80 s"), std::string::npos)
      << r.err;
  auto doc = AnvilAnnotation::Load(dir + "/undo.anvil");
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  auto keys = doc->ReadKeyPoses(DefaultHumanoid(), "gesture", 0);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 2u);
  EXPECT_NEAR(keys->keys()[0].time_s, 1.0, 1e-9);
  EXPECT_NEAR(keys->keys()[1].time_s, 2.6, 1e-9);

  // Undo before any key, and undoing every key: the file is as it was.
  script.capture_presses_s = {1.0};
  script.undo_presses_s = {0.5, 1.5};
  rec = RecordVirtualPuppet(DefaultPuppetSpec(), script);
  ASSERT_TRUE(rec.has_value());
  ASSERT_TRUE(WriteFileAtomic(hid, SerializeHidRecording(*rec)).has_value());
  const std::string before = *ReadFile(dir + "/undo.anvil");
  const RunResult all = RunCli({"capture", "--replay", hid, "--annotation", dir + "/undo.anvil",
                                "--element", "0", "-o", dir + "/undo.anvil"});
  EXPECT_EQ(all.code, 1);
  EXPECT_NE(all.err.find("undo at t=0.50 s: no key of this session to undo"), std::string::npos)
      << all.err;
  EXPECT_NE(all.err.find("every key captured was undone (1)"), std::string::npos) << all.err;
  EXPECT_EQ(*ReadFile(dir + "/undo.anvil"), before) << "the keys that were there stay";
}

TEST(CliCapture, KeepsCapturingAfterTheDeviceIsPluggedBackIn) {
  // Unplugged from 2.0 to 3.0 s: the press at 2.6 s is missed, the ones
  // before and after are all in the file.
  const std::string dir = testing::TempDir("cli-capture-replug");
  const RunResult r = RunCli({"capture", "--replay", kExample, "-o", dir + "/wave.anvil",
                              "--faults", "disconnect=2,reconnect=3"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("captured 3 key poses from replay:" + kExample +
                       " at 1.00 1.80 3.40 s (no faults; unplugged 1x, back 1x)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("disconnected at t=2.000 s (simulated); waiting for it to come back"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("back after"), std::string::npos) << r.err;
  auto doc = AnvilAnnotation::Load(dir + "/wave.anvil");
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  auto keys = doc->ReadKeyPoses(DefaultHumanoid(), "gesture", 0);
  ASSERT_TRUE(keys.has_value());
  EXPECT_EQ(keys->size(), 3u);
}

TEST(CliCapture, AtTimesTakesTheNearestFrameAndAddsTheVideoOffset) {
  const std::string dir = testing::TempDir("cli-capture-at");
  const RunResult r = RunCli({"capture", "--replay", kExample, "--at", "11.0,11.805", "--video-offset",
                           "10", "--track", "hands.left", "-o", dir + "/a.anvil"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto doc = AnvilAnnotation::Load(dir + "/a.anvil");
  ASSERT_TRUE(doc.has_value());
  auto keys = doc->ReadKeyPoses(DefaultHumanoid(), "hands.left", 0);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 2u);
  EXPECT_EQ(keys->keys()[0].time_s, 11.0);
  EXPECT_EQ(keys->keys()[1].time_s, 11.805);
  EXPECT_EQ(keys->keys()[1].frame, 295);
  // 11.805 is nearest the frame at device time 1.80 s.
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -80 * kDeg), keys->keys()[1].pose.local_rotations[6],
                   1e-6);
}

TEST(CliCapture, MergesIntoAnExistingElementAndKeepsTheRestOfTheFile) {
  const std::string dir = testing::TempDir("cli-capture-merge");
  const std::string in = dir + "/in.anvil";
  std::filesystem::copy_file(testing::SourcePath("examples/gestures.anvil"), in);
  const Skeleton skel = DefaultHumanoid();
  auto before = AnvilAnnotation::Load(in);
  ASSERT_TRUE(before.has_value());
  const auto old_keys = before->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(old_keys.has_value());
  const RunResult r = RunCli({"capture", "--replay", kExample, "--annotation", in, "--element", "0",
                           "--at", "3.9", "-o", dir + "/out.anvil"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto after = AnvilAnnotation::Load(dir + "/out.anvil");
  ASSERT_TRUE(after.has_value());
  auto merged = after->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(merged.has_value());
  EXPECT_EQ(merged->size(), old_keys->size() + 1);
  // Element 1 is untouched.
  EXPECT_EQ(after->ReadKeyPoses(skel, "gesture", 1)->size(),
            before->ReadKeyPoses(skel, "gesture", 1)->size());
  EXPECT_EQ(*ReadFile(in), *ReadFile(testing::SourcePath("examples/gestures.anvil")))
      << "the input annotation is not modified";
}

TEST(CliCapture, WritesNothingWhenNoKeyWasCaptured) {
  const std::string dir = testing::TempDir("cli-capture-none");
  const RunResult r = RunCli({"capture", "--replay", kExample, "--duration", "0.5", "-o",
                           dir + "/none.anvil"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("capture button was never pressed"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/none.anvil"));
}

TEST(CliCapture, ReportsAtTimesAfterTheSession) {
  const std::string dir = testing::TempDir("cli-capture-late");
  const RunResult r =
      RunCli({"capture", "--replay", kExample, "--at", "2,50", "-o", dir + "/late.anvil"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.err.find("after the end of the session, from 50 s"), std::string::npos) << r.err;
}

TEST(CliSample, InterpolatesTheExampleAnnotationPerVideoFrame) {
  const RunResult r = RunCli({"sample", testing::SourcePath("examples/gestures.anvil"), "--track",
                           "gesture", "--element", "0", "--fps", "25", "--jsonl"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = JsonLines(r.out);
  const Skeleton skel = DefaultHumanoid();
  auto doc = AnvilAnnotation::Load(testing::SourcePath("examples/gestures.anvil"));
  auto keys = doc->ReadKeyPoses(skel, "gesture", 0);
  ASSERT_TRUE(keys.has_value());
  const double first = keys->keys().front().time_s, last = keys->keys().back().time_s;
  ASSERT_EQ(static_cast<int64_t>(lines.size()),
            static_cast<int64_t>(std::ceil(last * 25)) - static_cast<int64_t>(std::floor(first * 25)) + 1);
  std::vector<Transform> m(static_cast<size_t>(skel.num_joints()));
  for (const auto& l : lines) {
    const double t = l["t"].get<double>();
    EXPECT_DOUBLE_EQ(t, l["frame"].get<double>() / 25.0);
    auto pose = keys->Sample(skel, t);
    ASSERT_TRUE(LocalToModel(skel, *pose, m));
    const auto& p = l["positions"]["l_wrist"];
    EXPECT_VEC3_NEAR(m[7].translation_m,
                     Vec3(p[0].get<double>(), p[1].get<double>(), p[2].get<double>()), 1e-12);
  }
}

TEST(CliExport, WritesColladaBvhAndEaf) {
  const std::string dir = testing::TempDir("cli-export");
  const std::string anvil = testing::SourcePath("examples/gestures.anvil");
  RunResult r = RunCli({"export", anvil, "--track", "gesture", "--element", "1", "--collada",
                     dir + "/g.dae"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir + "/g.dae")->rfind("<?xml", 0), 0u);
  // BVH of the element; EAF of the whole annotation, with the spec the
  // annotation names (tests/core/formats/{bvh,eaf}_writer_test.cc check the
  // contents).
  r = RunCli({"export", anvil, "--track", "gesture", "--element", "1", "--bvh", dir + "/g.bvh",
              "--eaf", dir + "/g.eaf"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadFile(dir + "/g.bvh")->rfind("HIERARCHY\nROOT pelvis_root\n", 0), 0u);
  EXPECT_NE(ReadFile(dir + "/g.eaf")->find("<ANNOTATION_DOCUMENT"), std::string::npos);
  EXPECT_NE(r.out.find("ELAN EAF 3.0: 2 tiers"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
  // --bvh needs the element; --eaf does not.
  r = RunCli({"export", anvil, "--bvh", dir + "/x.bvh"});
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.bvh"));
  r = RunCli({"export", anvil, "--eaf", dir + "/all.eaf", "--spec", dir + "/missing.xml"});
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir + "/all.eaf"));
}

TEST(CliImport, AnExportedEafComesBackAsAnAnnotationThatSamples) {
  const std::string dir = testing::TempDir("cli-import");
  const std::string anvil = testing::SourcePath("examples/gestures.anvil");
  const std::string spec = testing::SourcePath("examples/gesture-spec.xml");
  RunResult r = RunCli({"export", anvil, "--eaf", dir + "/g.eaf"});
  ASSERT_EQ(r.code, 0) << r.err;

  // With the spec: the annotation names it by a relative path, and samples
  // exactly as the original does.
  r = RunCli({"import", dir + "/g.eaf", "--anvil", dir + "/with/back.anvil", "--spec", spec});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("1 tracks and sets, 2 elements, 0 links, 5 key poses"), std::string::npos)
      << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
  Result<AnvilAnnotation> back = AnvilAnnotation::Load(dir + "/with/back.anvil");
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(std::filesystem::weakly_canonical(std::filesystem::path(dir) / "with" /
                                              back->specification_src()),
            std::filesystem::weakly_canonical(spec));
  EXPECT_FALSE(std::filesystem::exists(dir + "/with/back-spec.xml"));
  // The video is where the original's is, though the EAF, the original and
  // the import sit in three directories.
  EXPECT_EQ(std::filesystem::weakly_canonical(std::filesystem::path(dir) / "with" /
                                              back->master_video_src()),
            std::filesystem::weakly_canonical(testing::SourcePath("examples/gestures.mp4")));
  const std::vector<std::string> sample = {"sample", "", "--track", "gesture", "--element", "1",
                                           "--jsonl"};
  std::vector<std::string> a = sample, b = sample;
  a[1] = anvil;
  b[1] = dir + "/with/back.anvil";
  const RunResult want = RunCli(a), got = RunCli(b);
  ASSERT_EQ(want.code, 0) << want.err;
  ASSERT_EQ(got.code, 0) << got.err;
  EXPECT_EQ(got.out, want.out);

  // Without: the inferred spec goes next to the annotation, which names it.
  r = RunCli({"import", dir + "/g.eaf", "--anvil", dir + "/inferred.anvil"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir + "/inferred-spec.xml"), std::string::npos) << r.out;
  back = AnvilAnnotation::Load(dir + "/inferred.anvil");
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->specification_src(), "inferred-spec.xml");
  Result<AnvilSpec> inferred = AnvilSpec::Load(dir + "/inferred-spec.xml");
  ASSERT_TRUE(inferred) << inferred.error().ToString();
  ASSERT_NE(inferred->FindTrack("gesture"), nullptr);
  // --write-spec puts it elsewhere; the exported EAF round-trips again.
  r = RunCli({"import", dir + "/g.eaf", "--anvil", dir + "/w.anvil", "--write-spec",
              dir + "/specs/s.xml"});
  ASSERT_EQ(r.code, 0) << r.err;
  back = AnvilAnnotation::Load(dir + "/w.anvil");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->specification_src(), "specs/s.xml");

  // Usage and input errors; nothing is written.
  EXPECT_EQ(RunCli({"import", dir + "/g.eaf"}).code, 2);
  EXPECT_EQ(RunCli({"import", "--anvil", dir + "/x.anvil"}).code, 2);
  EXPECT_EQ(RunCli({"import", dir + "/g.eaf", "--anvil", dir + "/x.anvil", "--spec", spec,
                    "--write-spec", dir + "/x.xml"})
                .code,
            2);
  r = RunCli({"import", dir + "/missing.eaf", "--anvil", dir + "/x.anvil"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("missing.eaf"), std::string::npos) << r.err;
  ASSERT_TRUE(WriteFileAtomic(dir + "/bad.eaf", "<ANNOTATION_DOCUMENT>\n  <TIER"));
  r = RunCli({"import", dir + "/bad.eaf", "--anvil", dir + "/x.anvil"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("bad.eaf:2:"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.anvil"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/x-spec.xml"));
}

TEST(CliExport, ColladaFormMayaWritesRotateChannelsAndBadFormsAreUsageErrors) {
  const std::string dir = testing::TempDir("cli-export-maya");
  const std::string anvil = testing::SourcePath("examples/gestures.anvil");
  const std::vector<std::string> base = {"export", anvil, "--track", "gesture", "--element", "1"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> argv = base;
    argv.insert(argv.end(), extra.begin(), extra.end());
    return RunCli(argv);
  };
  RunResult r = with({"--collada", dir + "/maya.dae", "--collada-form", "maya"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("maya form"), std::string::npos) << r.out;
  const std::string maya = ReadFile(dir + "/maya.dae").value_or("");
  EXPECT_NE(maya.find("<rotate sid=\"jointOrientZ\">0 0 1 "), std::string::npos);
  EXPECT_NE(maya.find("target=\"l_shoulder/rotateZ.ANGLE\""), std::string::npos);
  EXPECT_NE(maya.find("target=\"l_elbow/rotateX.ANGLE\""), std::string::npos);
  EXPECT_EQ(maya.find("sid=\"transform\""), std::string::npos);
  // matrix is the default, and can be named.
  r = with({"--collada", dir + "/matrix.dae", "--collada-form", "matrix"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string matrix = ReadFile(dir + "/matrix.dae").value_or("");
  EXPECT_NE(matrix.find("target=\"l_shoulder/transform\""), std::string::npos);
  EXPECT_EQ(matrix.find("rotateZ"), std::string::npos);
  // Bad values and a form without --collada: usage errors, nothing written.
  for (const auto& extra : std::vector<std::vector<std::string>>{
           {"--collada", dir + "/bad.dae", "--collada-form", "euler"},
           {"--collada", dir + "/bad.dae", "--collada-form", ""},
           {"--collada", dir + "/bad.dae", "--collada-form", "MAYA"},
           {"--bvh", dir + "/bad.bvh", "--collada-form", "maya"}}) {
    r = with(extra);
    EXPECT_EQ(r.code, 2) << extra[3] << ": " << r.err;
    EXPECT_NE(r.err.find("--collada-form"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("see: posebridge export --help"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  r = with({"--collada", dir + "/bad.dae", "--collada-form", "euler"});
  EXPECT_NE(r.err.find("unknown COLLADA transform form 'euler' (available: matrix, maya)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.dae"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.bvh"));
  // The help names the flag.
  r = RunCli({"export", "--help"});
  EXPECT_NE(r.out.find("--collada-form"), std::string::npos);
  r = RunCli({"capture", "--help"});
  EXPECT_NE(r.out.find("--collada-form matrix|maya"), std::string::npos);
}

TEST(CliExport, ColladaVersion15CarriesTheChainsAndLimits) {
  const std::string dir = testing::TempDir("cli-export-15");
  const std::string anvil = testing::SourcePath("examples/gestures.anvil");
  RunResult r = RunCli({"export", anvil, "--track", "gesture", "--element", "1", "--collada",
                        dir + "/g15.dae", "--collada-version", "1.5"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("COLLADA 1.5 with 4 chains as a kinematics model"), std::string::npos)
      << r.out;
  // Read back through the CLI: the humanoid's chains and limits are there.
  r = RunCli({"skeleton", dir + "/g15.dae", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["chains"].size(), 4u);
  EXPECT_EQ(j["chains"][0]["name"], "l_arm");
  EXPECT_EQ(j["joints"][6]["limit"]["type"], "hinge");
  // The 1.4.1 default carries none.
  r = RunCli({"export", anvil, "--track", "gesture", "--element", "1", "--collada",
              dir + "/g14.dae"});
  ASSERT_EQ(r.code, 0) << r.err;
  r = RunCli({"skeleton", dir + "/g14.dae", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["chains"].empty());
  // Bad values, and the flag without --collada: usage errors.
  r = RunCli({"export", anvil, "--track", "gesture", "--element", "1", "--collada",
              dir + "/bad.dae", "--collada-version", "1.4"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown COLLADA version '1.4' (available: 1.4.1, 1.5)"), std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.dae"));
  r = RunCli({"export", anvil, "--eaf", dir + "/x.eaf", "--collada-version", "1.5"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--collada-version goes with --collada"), std::string::npos) << r.err;
  // capture writes it too.
  r = RunCli({"capture", "--replay", kExample, "-o", dir + "/wave.anvil", "--collada",
              dir + "/wave.dae", "--collada-version", "1.5"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(COLLADA 1.5 animation at 25 fps)"), std::string::npos) << r.out;
  EXPECT_NE(ReadFile(dir + "/wave.dae").value_or("").find("<library_kinematics_models>"),
            std::string::npos);
}

TEST(CliCapture, ColladaFormMayaGoesToTheCaptureExport) {
  const std::string dir = testing::TempDir("cli-capture-maya");
  RunResult r = RunCli({"capture", "--replay", kExample, "-o", dir + "/wave.anvil", "--collada",
                        dir + "/wave.dae", "--collada-form", "maya"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string dae = ReadFile(dir + "/wave.dae").value_or("");
  EXPECT_NE(dae.find("target=\"l_shoulder/rotateZ.ANGLE\""), std::string::npos);
  r = RunCli({"capture", "-o", dir + "/x.anvil", "--collada", dir + "/x.dae", "--collada-form",
              "quaternion"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("unknown COLLADA transform form 'quaternion'"), std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.anvil"));
  r = RunCli({"capture", "-o", dir + "/y.anvil", "--collada-form", "maya"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--collada-form goes with --collada"), std::string::npos) << r.err;
}

TEST(CliSkeleton, PrintsTheDefaultHumanoidAsJson) {
  const RunResult r = RunCli({"skeleton", "default", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["joints"].size(), 17u);
  EXPECT_EQ(j["joints"][6]["name"], "l_elbow");
  EXPECT_EQ(j["joints"][6]["parent"], "l_shoulder");
  EXPECT_TRUE(j["joints"][0]["parent"].is_null());
  EXPECT_NEAR(j["joints"][7]["rest_model_position"][1].get<double>(), 0.91, 1e-12);
  EXPECT_EQ(j["chains"][0]["name"], "l_arm");
  EXPECT_EQ(j["chains"][0]["joints"].size(), 3u);
}

TEST(CliSkeleton, ShowsLimitsAndChainsOfAKinematicsModel) {
  // The default humanoid's elbow is a hinge; its root is free.
  RunResult r = RunCli({"skeleton", "default", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["joints"][0]["limit"]["type"], "free");
  EXPECT_EQ(j["joints"][6]["limit"]["type"], "hinge");
  // OpenRAVE's PUMA arm, read from its COLLADA 1.5 kinematics model.
  PB_REQUIRE_SHARED_DATA("collada/openrave/pumaarm.zae");
  r = RunCli({"skeleton", testing::SharedDataPath("collada/openrave/pumaarm.zae"), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["joints"].size(), 7u);
  EXPECT_EQ(j["joints"][1]["name"], "J0");
  EXPECT_EQ(j["joints"][1]["limit"]["type"], "hinge");
  EXPECT_NEAR(j["joints"][1]["limit"]["min_deg"].get<double>(), -160.0, 1e-9);
  EXPECT_EQ(j["chains"][0]["name"], "arm_nogripper");
  r = RunCli({"skeleton", testing::SharedDataPath("collada/openrave/pumaarm.zae")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("J0           parent Base"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("hinge (0 0 1) -160..160 deg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("chain arm_nogripper: J0 J1 J2 J3 J4 J5"), std::string::npos) << r.out;
  // The reader's notes go to stderr, e.g. J1's range cut at -180 degrees.
  EXPECT_NE(r.err.find("note: joint \"J1\": its range -223..43 degrees is kept as -180..43"),
            std::string::npos)
      << r.err;
}

TEST(CliSkeleton, CountsTheMeshesOfADaeFile) {
  PB_REQUIRE_SHARED_DATA("collada/collada-dom/1.4/Seymour.dae");
  const std::string seymour = testing::SharedDataPath("collada/collada-dom/1.4/Seymour.dae");
  RunResult r = RunCli({"skeleton", seymour});
  ASSERT_EQ(r.code, 0) << r.err;
  // One skinned mesh, 4881 triangles (collada_geometry_test, and assimp).
  EXPECT_NE(r.out.find("meshes: 1 (0 rigid, 1 skinned), 3159 vertices, 4881 triangles"),
            std::string::npos)
      << r.out;
  r = RunCli({"skeleton", seymour, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["meshes"]["skinned"], 1);
  EXPECT_EQ(j["meshes"]["triangles"], 4881);
  // The default humanoid has no file, so no meshes entry.
  EXPECT_FALSE(nlohmann::json::parse(RunCli({"skeleton", "default", "--json"}).out)
                   .contains("meshes"));
}

TEST(CliDevices, ListsTheSimulators) {
  const RunResult r = RunCli({"devices", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["devices"][0]["uri"], "sim:virtual-puppet");
  EXPECT_EQ(j["devices"][1]["uri"], "sim:calibration-puppet");
}

TEST(CliErrors, BadInputGetsOneClearLineAndANonZeroExit) {
  struct Case {
    std::vector<std::string> argv;
    int code;
    const char* words;
  } cases[] = {
      {{"frobnicate"}, 2, "unknown command 'frobnicate'"},
      {{"replay", "/no/such/file.hid", "--fast"}, 1, "/no/such/file.hid: no such file"},
      {{"replay", kExample, "--speed", "0"}, 2, "--speed must be > 0"},
      {{"replay", kExample, "--bogus"}, 2, "unknown option --bogus for 'replay'"},
      {{"replay", "evdev:/dev/input/event-none", "--duration", "1"}, 1,
       "/dev/input/event-none: No such file or directory"},
      {{"replay", "evdev:/dev/null"}, 1, "/dev/null: not an evdev input device"},
      {{"replay", "evdev:/dev/input/event0", "--fast"}, 2, "--fast is not for a live touch source"},
      {{"replay", kExample, "--grab"}, 2, "are for live touch input"},
      {{"replay", "touch.evemu", "--touch", "other.evemu"}, 2, "is a touch recording"},
      {{"record", "--device", "evdev:/dev/null", "-o", "/tmp/pb-never.evemu", "--duration", "1"}, 1,
       "/dev/null: not an evdev input device"},
      {{"sample", testing::SourcePath("examples/gestures.anvil"), "--track", "gesture",
        "--element", "7", "--jsonl"}, 1, "gestures.anvil"},
      {{"sample", testing::SourcePath("examples/gestures.anvil"), "--track", "gesture",
        "--element", "x", "--jsonl"}, 2, "not an integer"},
      {{"capture", "-o", "/tmp/x.anvil", "--fps", "-3"}, 2, "--fps must be > 0"},
      {{"capture"}, 2, "needs -o"},
      {{"skeleton", "robot.dae"}, 1, "robot.dae: no such file"},
      {{"ik"}, 2, "needs --chain C and --target X,Y,Z"},
  };
  for (const Case& c : cases) {
    const RunResult r = RunCli(c.argv);
    EXPECT_EQ(r.code, c.code) << c.argv[0] << " " << r.err;
    EXPECT_NE(r.err.find(c.words), std::string::npos) << "stderr: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

#ifndef PB_HAVE_RENDER
// Built without OSMesa or libpng: render says so (tests/cli/cli_render_test.cc
// covers the command where it is built).
TEST(CliRender, ABuildWithoutTheRendererSaysSo) {
  const RunResult r = RunCli({"render", "--pose", "p.jsonl", "-o", "/tmp/pb-never.png"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("built without OSMesa"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists("/tmp/pb-never.png"));
}
#endif

TEST(CliErrors, AReplayOfACorruptFileNamesTheLine) {
  const std::string dir = testing::TempDir("cli-corrupt");
  std::string text = *ReadFile(kExample);
  text.replace(text.find("\nE: "), 4, "\nE: zz");
  std::ofstream(dir + "/bad.hid") << text;
  const RunResult r = RunCli({"replay", dir + "/bad.hid", "--fast"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("bad.hid:"), std::string::npos) << r.err;
}

TEST(CliBinary, AKilledCaptureKeepsEveryKeyCapturedBeforeIt) {
  // capture saves the annotation after every key: kill -9 the real
  // executable mid-session (paced replay, presses at 1.0 and 1.8 s, the
  // session runs 4 s) and the file holds the keys captured so far.
  const std::string bin = std::string(PB_BINARY_DIR) + "/cli/posebridge";
  const std::string dir = testing::TempDir("cli-killed");
  const std::string out = dir + "/talk.anvil";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string log = dir + "/log";
    std::freopen(log.c_str(), "w", stdout);
    std::freopen(log.c_str(), "a", stderr);
    execl(bin.c_str(), bin.c_str(), "capture", "--replay", kExample.c_str(), "--speed", "1", "-o",
          out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait (up to 30 s) for the second key to be on disk.
  size_t keys_on_disk = 0;
  for (int i = 0; i < 300 && keys_on_disk < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (!std::filesystem::exists(out)) continue;
    auto doc = AnvilAnnotation::Load(out);
    ASSERT_TRUE(doc.has_value()) << "a saved file is always whole: " << doc.error().ToString();
    auto k = doc->ReadKeyPoses(DefaultHumanoid(), "gesture", 0);
    if (k) keys_on_disk = k->size();
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "capture ended before it was killed: "
                                   << ReadFile(dir + "/log").value_or("");
  auto doc = AnvilAnnotation::Load(out);
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  auto keys = doc->ReadKeyPoses(DefaultHumanoid(), "gesture", 0);
  ASSERT_TRUE(keys.has_value()) << keys.error().ToString();
  ASSERT_GE(keys->size(), 2u);
  EXPECT_NEAR(keys->keys()[0].time_s, 1.0, 1e-9);
  EXPECT_NEAR(keys->keys()[1].time_s, 1.8, 1e-9);
  EXPECT_TRUE(std::filesystem::exists(dir + "/talk.spec.xml"));
}

TEST(CliBinary, ExitCodesAndHelpFromTheRealExecutable) {
  const std::string bin = std::string(PB_BINARY_DIR) + "/cli/posebridge";
  ASSERT_TRUE(std::filesystem::exists(bin));
  const std::string dir = testing::TempDir("cli-binary");
  auto run = [&](const std::string& args) {
    const int status = std::system((bin + " " + args + " >" + dir + "/out 2>" + dir + "/err").c_str());
    return WEXITSTATUS(status);
  };
  EXPECT_EQ(run("--help"), 0);
  EXPECT_NE(ReadFile(dir + "/out")->find("usage: posebridge COMMAND"), std::string::npos);
  for (const char* cmd : {"capture", "replay", "record", "sample", "export", "skeleton", "devices"}) {
    EXPECT_EQ(run(std::string(cmd) + " --help"), 0) << cmd;
    EXPECT_NE(ReadFile(dir + "/out")->find("usage: posebridge"), std::string::npos) << cmd;
  }
  EXPECT_EQ(run("replay /no/such.hid"), 1);
  EXPECT_EQ(*ReadFile(dir + "/err"), "posebridge replay: /no/such.hid: no such file\n");
  EXPECT_EQ(run(""), 2);
}

}  // namespace
}  // namespace pb
