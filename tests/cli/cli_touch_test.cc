// `posebridge replay` of touch recordings (evemu, libinput record).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/kinematics/ik_solver.h"
#include "core/skeleton/default_humanoid.h"
#include "devices/touch_gestures.h"
#include "tests/helpers/pose_json.h"
#include "tests/helpers/run_cli.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using testing::RunCli;
using testing::RunResult;

// Two fingers on a protocol B screen with 10 units per mm: one taps, one
// stays; written for this test.
constexpr const char* kTwoFingers =
    "# EVEMU 1.3\n"
    "N: Test Touch\n"
    "I: 0003 0001 0002 0001\n"
    "P: 02 00 00 00 00 00 00 00\n"
    "A: 2f 0 1 0 0 0\n"
    "A: 35 0 1000 0 0 10\n"
    "A: 36 0 500 0 0 10\n"
    "A: 39 0 65535 0 0 0\n"
    "E: 100.000000 0003 0039 5\n"
    "E: 100.000000 0003 0035 100\n"
    "E: 100.000000 0003 0036 200\n"
    "E: 100.000000 0001 014a 1\n"
    "E: 100.000000 0000 0000 0\n"
    "E: 100.010000 0003 002f 1\n"
    "E: 100.010000 0003 0039 6\n"
    "E: 100.010000 0003 0035 700\n"
    "E: 100.010000 0000 0000 0\n"
    "E: 100.020000 0003 0039 -1\n"
    "E: 100.020000 0000 0000 0\n";

std::string WriteFixture(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir("cli-touch") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(CliTouch, PrintsOneJsonLinePerFrame) {
  const std::string path = WriteFixture("two.evemu", kTwoFingers);
  const RunResult r = RunCli({"replay", path, "--fast", "--jsonl"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out);
  std::vector<nlohmann::json> frames;
  for (std::string line; std::getline(lines, line);) frames.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_DOUBLE_EQ(frames[0]["t"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(frames[1]["t"].get<double>(), 0.01);
  ASSERT_EQ(frames[0]["contacts"].size(), 1u);
  EXPECT_EQ(frames[0]["contacts"][0]["x"], 100);
  EXPECT_DOUBLE_EQ(frames[0]["contacts"][0]["x_mm"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(frames[0]["contacts"][0]["y_mm"].get<double>(), 20.0);
  EXPECT_TRUE(frames[0]["btn_touch"].get<bool>());
  ASSERT_EQ(frames[1]["contacts"].size(), 2u);
  EXPECT_EQ(frames[1]["contacts"][1]["slot"], 1);
  EXPECT_EQ(frames[1]["began"].size(), 1u);
  ASSERT_EQ(frames[2]["contacts"].size(), 1u);
  EXPECT_EQ(frames[2]["ended"], frames[1]["began"]);
}

TEST(CliTouch, SummarizesAndReportsBadInput) {
  const std::string path = WriteFixture("two.events", kTwoFingers);
  const RunResult r = RunCli({"replay", path, "--fast"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Test Touch (" + path + "): 3 frames over 0.02 s, 2 contacts, at most 2 "
                       "at once, protocol B with 2 slots, touchscreen"),
            std::string::npos)
      << r.out;

  const std::string bad = WriteFixture("bad.evemu", "N: x\nE: 0.1 0003 zz 1\n");
  const RunResult b = RunCli({"replay", bad, "--fast"});
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.err.find(bad + ":2:13: E: 'zz' is not a hex event code"), std::string::npos)
      << b.err;
  EXPECT_EQ(std::count(b.err.begin(), b.err.end(), '\n'), 1);

  const std::string events = WriteFixture("only.events", "E: 5.0 0000 0000 0\n");
  const RunResult e = RunCli({"replay", events, "--fast"});
  EXPECT_EQ(e.code, 1);
  EXPECT_NE(e.err.find("holds events only; give its description with --desc"), std::string::npos);

  const RunResult s = RunCli({"replay", path, "--skeleton", "default"});
  EXPECT_EQ(s.code, 2);
  EXPECT_NE(s.err.find("--skeleton is for puppet recordings"), std::string::npos) << s.err;
  const RunResult f = RunCli({"replay", path, "--fast", "--speed", "2"});
  EXPECT_EQ(f.code, 2);
  EXPECT_NE(f.err.find("exclude each other"), std::string::npos) << f.err;
}

// kTwoFingers as `libinput record` writes it, after a keyboard recorded
// in the same file (the replay takes the touchscreen); written for this
// test.
constexpr const char* kTwoFingersYaml = R"(# libinput record
version: 1
ndevices: 2
libinput:
  version: "1.22.1"
  git: "unknown"
system:
  kernel: "6.1.0"
  dmi: "dmi:unknown"
devices:
- node: /dev/input/event3
  evdev:
    name: "AT Translated Set 2 keyboard"
    id: [17, 1, 1, 43841]
    codes:
      0: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] # EV_SYN
      1: [1, 30] # EV_KEY
    properties: []
  events:
- node: /dev/input/event7
  evdev:
    name: "Test Touch"
    id: [3, 1, 2, 1]
    codes:
      0: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] # EV_SYN
      1: [330] # EV_KEY
      3: [47, 53, 54, 57] # EV_ABS
    absinfo:
      47: [0, 1, 0, 0, 0]
      53: [0, 1000, 0, 0, 10]
      54: [0, 500, 0, 0, 10]
      57: [0, 65535, 0, 0, 0]
    properties: [1]
  events:
  - evdev:
    - [100,      0,   3,  57,       5] # EV_ABS / ABS_MT_TRACKING_ID         5
    - [100,      0,   3,  53,     100] # EV_ABS / ABS_MT_POSITION_X        100 (+100)
    - [100,      0,   3,  54,     200] # EV_ABS / ABS_MT_POSITION_Y        200 (+200)
    - [100,      0,   1, 330,       1] # EV_KEY / BTN_TOUCH                  1
    - [100,      0,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +0ms
  - evdev:
    - [100,  10000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT                1
    - [100,  10000,   3,  57,       6] # EV_ABS / ABS_MT_TRACKING_ID         6
    - [100,  10000,   3,  53,     700] # EV_ABS / ABS_MT_POSITION_X        700 (+700)
    - [100,  10000,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +10ms
  - evdev:
    - [100,  20000,   3,  57,      -1] # EV_ABS / ABS_MT_TRACKING_ID        -1
    - [100,  20000,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +10ms
)";

TEST(CliTouch, ReplaysALibinputRecordingLikeTheSameEvemuRecording) {
  const std::string evemu = WriteFixture("two.evemu", kTwoFingers);
  const RunResult e = RunCli({"replay", evemu, "--fast", "--jsonl"});
  ASSERT_EQ(e.code, 0) << e.err;
  ASSERT_FALSE(e.out.empty());

  const std::string yml = WriteFixture("two.yml", kTwoFingersYaml);
  const RunResult r = RunCli({"replay", yml, "--fast"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "Test Touch (" + yml + "): 3 frames over 0.02 s, 2 contacts, at most 2 at "
                   "once, protocol B with 2 slots, touchscreen\n");
  const RunResult j = RunCli({"replay", yml, "--fast", "--jsonl"});
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_EQ(j.out, e.out) << "the same frames as from the evemu file";

  const std::string yaml = WriteFixture("two.yaml", kTwoFingersYaml);
  const RunResult d = RunCli({"replay", yaml, "--fast", "--desc", yaml});
  EXPECT_EQ(d.code, 2);
  EXPECT_NE(d.err.find("--desc is for events-only evemu files"), std::string::npos) << d.err;

  std::string broken = kTwoFingersYaml;
  broken.replace(broken.find("[100,  10000,   3,  57,       6]"), 32, "[100,  10000,   3,  57]");
  const std::string bad = WriteFixture("bad.yml", broken);
  const RunResult b = RunCli({"replay", bad, "--fast"});
  EXPECT_EQ(b.code, 1);
  EXPECT_EQ(b.err, "posebridge replay: " + bad + ":43:7: devices[1].events[1].evdev[1]: expected "
                   "an event [sec, usec, type, code, value], found 4 fields\n");
}

TEST(CliTouch, ReplaysTheLibinputRecordExample) {
  const RunResult r =
      RunCli({"replay", testing::SourcePath("examples/two-finger-pinch.yml"), "--fast"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("posebridge example touchscreen ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("): 10 frames over 0.108 s, 2 contacts, at most 2 at once, protocol B "
                       "with 10 slots, touchscreen"),
            std::string::npos)
      << r.out;
}

TEST(CliTouch, ReplaysARealProtocolARecordingWithItsDescription) {
  PB_REQUIRE_SHARED_DATA("recordings/evemu/N-Trig_MultiTouch.desc");
  const std::string dir = testing::SharedDataPath("recordings/evemu/");
  const RunResult r = RunCli({"replay", dir + "N-Trig_MultiTouch.2-fingers-touch-release.events",
                              "--desc", dir + "N-Trig_MultiTouch.desc", "--fast"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("N-Trig MultiTouch"), std::string::npos);
  EXPECT_NE(r.out.find(": 219 frames over 2.99382 s, 2 contacts, at most 2 at once, protocol A"),
            std::string::npos)
      << r.out;
}

// A 400 x 250 mm protocol B touchscreen (10 units per mm): one finger drags
// the default humanoid's left hand up by 20 mm, lifts, then another finger
// orbits the view; written for this test.
std::string GestureRecording(double hand_x_mm, double hand_y_mm) {
  std::string text =
      "# EVEMU 1.3\n"
      "N: Gesture Screen\n"
      "I: 0003 0001 0002 0001\n"
      "P: 02 00 00 00 00 00 00 00\n"
      "A: 2f 0 1 0 0 0\n"
      "A: 35 0 4000 0 0 10\n"
      "A: 36 0 2500 0 0 10\n"
      "A: 39 0 65535 0 0 0\n";
  char line[96];
  double t = 10.0;
  auto ev = [&](int type, int code, long value) {
    std::snprintf(line, sizeof line, "E: %.6f %04x %04x %ld\n", t, type, code, value);
    text += line;
  };
  const long x = std::lround(hand_x_mm * 10.0), y = std::lround(hand_y_mm * 10.0);
  ev(3, 0x39, 1);
  ev(3, 0x35, x);
  ev(3, 0x36, y);
  ev(1, 0x14a, 1);
  ev(0, 0, 0);
  for (int i = 1; i <= 4; ++i) {
    t += 0.01;
    ev(3, 0x36, y - 50 * i);
    ev(0, 0, 0);
  }
  t += 0.01;
  ev(3, 0x39, -1);
  ev(1, 0x14a, 0);
  ev(0, 0, 0);
  t += 0.01;
  ev(3, 0x39, 2);
  ev(3, 0x35, 200);
  ev(3, 0x36, 200);
  ev(1, 0x14a, 1);
  ev(0, 0, 0);
  t += 0.01;
  ev(3, 0x35, 300);
  ev(0, 0, 0);
  t += 0.01;
  ev(3, 0x39, -1);
  ev(1, 0x14a, 0);
  ev(0, 0, 0);
  return text;
}

TEST(CliTouch, GesturesDragAHandAndPrintEventsAndPoses) {
  const Skeleton skel = DefaultHumanoid();
  const Pose rest = Pose::Rest(skel);
  const Camera cam = GestureCamera(skel, rest, 400.0, 250.0);
  auto hand = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), rest));
  ASSERT_TRUE(hand);
  const std::string path =
      WriteFixture("gestures.evemu", GestureRecording(hand->x_mm, hand->y_mm));
  const RunResult r = RunCli({"replay", path, "--fast", "--jsonl", "--gestures"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out);
  std::vector<nlohmann::json> events, poses, cameras;
  for (std::string line; std::getline(lines, line);) {
    auto j = nlohmann::json::parse(line);
    if (j.contains("gesture")) events.push_back(j);
    if (j.contains("joints")) poses.push_back(j);
    if (j.contains("camera")) cameras.push_back(j);
  }
  ASSERT_EQ(poses.size(), 5u) << r.out;
  ASSERT_GE(events.size(), 6u);
  EXPECT_EQ(events[0]["gesture"], "hand_drag");
  EXPECT_EQ(events[0]["phase"], "began");
  EXPECT_EQ(events[0]["handle"], "l_wrist");
  EXPECT_EQ(events[0]["chain"], "l_arm");
  EXPECT_EQ(events[5]["phase"], "ended");
  EXPECT_EQ(events[5]["frame"], 5);
  // The drag endpoint: where the hand was, moved with the finger (the grab
  // offset from the device's 0.1 mm steps is kept).
  const double end_x = hand->x_mm;
  const double end_y = hand->y_mm - 20.0;
  EXPECT_NEAR(events[5]["x_mm"].get<double>(), end_x, 1e-9);
  EXPECT_NEAR(events[5]["y_mm"].get<double>(), end_y, 1e-9);
  // The last pose puts the hand under the finger, 20 mm up.
  const auto& last = poses.back();
  EXPECT_EQ(last["frame"], 4);
  const Pose pose = testing::PoseFromJsonLine(skel, last);
  auto now = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), pose));
  ASSERT_TRUE(now);
  EXPECT_NEAR(now->x_mm, end_x, 0.5);
  EXPECT_NEAR(now->y_mm, end_y, 0.5);
  EXPECT_TRUE(last["positions"].contains("l_wrist"));
  // Then a finger on empty space orbits: 10 mm right turns the yaw by -0.1 rad.
  ASSERT_EQ(cameras.size(), 1u);
  EXPECT_NEAR(cameras[0]["camera"]["yaw_deg"].get<double>(), -0.1 * 180.0 / 3.141592653589793,
              1e-9);
  EXPECT_EQ(events.back()["gesture"], "camera_orbit");
  EXPECT_EQ(events.back()["phase"], "ended");

  // Without --jsonl: a summary; a bad config is located.
  const RunResult sum = RunCli({"replay", path, "--fast", "--gestures"});
  ASSERT_EQ(sum.code, 0) << sum.err;
  EXPECT_NE(sum.out.find("; gestures: "), std::string::npos) << sum.out;
  const std::string bad = testing::TempDir("cli-touch-config") + "/bad.json";
  std::ofstream(bad) << "{\"version\": 1, \"pan_gain\": true}";
  const RunResult b = RunCli({"replay", path, "--fast", "--gestures=" + bad});
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.err.find(bad + ": pan_gain must be a number (element /pan_gain)"), std::string::npos)
      << b.err;
  const RunResult example = RunCli({"replay", path, "--fast", "--jsonl",
                                    "--gestures=" + std::string(PB_SOURCE_DIR) +
                                        "/examples/touch-gestures.json"});
  EXPECT_EQ(example.code, 0) << example.err;
  EXPECT_EQ(example.out, r.out) << "the example is the built-in default";
}

std::vector<nlohmann::json> PoseLines(const std::string& out) {
  std::vector<nlohmann::json> poses;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) poses.push_back(nlohmann::json::parse(line));
  return poses;
}

Pose PoseOf(const Skeleton& skel, const nlohmann::json& line) {
  return testing::PoseFromJsonLine(skel, line);
}

double JointAngleBetween(const Skeleton& skel, const nlohmann::json& a, const nlohmann::json& b,
                         const char* joint) {
  const int j = *skel.FindJoint(joint);
  return AngleBetween(PoseOf(skel, a).local_rotations[static_cast<size_t>(j)],
                      PoseOf(skel, b).local_rotations[static_cast<size_t>(j)]);
}

TEST(CliTouch, ATouchRecordingMixesIntoAPuppetReplay) {
  const Skeleton skel = DefaultHumanoid();
  const Pose rest = Pose::Rest(skel);
  const Camera cam = GestureCamera(skel, rest, 400.0, 250.0);
  auto hand = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), rest));
  ASSERT_TRUE(hand);
  const std::string touch = WriteFixture("mix.evemu", GestureRecording(hand->x_mm, hand->y_mm));
  const std::string puppet = testing::SourcePath("examples/virtual-puppet-wave.hid");
  const RunResult alone = RunCli({"replay", puppet, "--fast", "--jsonl"});
  ASSERT_EQ(alone.code, 0) << alone.err;
  const RunResult mixed = RunCli({"replay", puppet, "--fast", "--jsonl", "--touch", touch});
  ASSERT_EQ(mixed.code, 0) << mixed.err;
  const auto a = PoseLines(alone.out);
  const auto m = PoseLines(mixed.out);
  ASSERT_EQ(a.size(), m.size());
  ASSERT_GT(m.size(), 50u);
  const auto& a_last = a.back();
  const auto& m_last = m.back();
  // By default the arms follow the touch and the rest the puppet: the
  // puppet's body is kept exactly...
  for (const char* joint : {"waist", "chest", "neck", "head", "l_hip", "r_knee"}) {
    EXPECT_LT(JointAngleBetween(skel, a_last, m_last, joint), 1e-12) << joint;
  }
  // ... the left hand went where the finger dragged it (20 mm up the
  // screen), on the puppet's body ...
  auto now = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), PoseOf(skel, m_last)));
  ASSERT_TRUE(now);
  EXPECT_NEAR(now->x_mm, hand->x_mm, 0.5);
  EXPECT_NEAR(now->y_mm, hand->y_mm - 20.0, 0.5);
  // ... and the right arm, the touch's but never touched, stays at rest
  // although the puppet moves it.
  double puppet_moved = 0.0;
  for (const auto& line : a) {
    puppet_moved = std::max(puppet_moved, JointAngleBetween(skel, line, a.front(), "r_shoulder") +
                                              JointAngleBetween(skel, line, a.front(), "l_shoulder"));
  }
  ASSERT_GT(puppet_moved, 0.1) << "the wave moves an arm";
  EXPECT_LT(AngleBetween(PoseOf(skel, m_last).local_rotations[static_cast<size_t>(
                             *skel.FindJoint("r_shoulder"))],
                         Quat::Identity()),
            1e-12);

  // Last writer: the puppet's moving arms are its own again...
  const RunResult last = RunCli({"replay", puppet, "--fast", "--jsonl", "--touch", touch, "--mix",
                                 "last-writer"});
  ASSERT_EQ(last.code, 0) << last.err;
  const auto l = PoseLines(last.out);
  ASSERT_EQ(l.size(), a.size());
  EXPECT_LT(JointAngleBetween(skel, a.back(), l.back(), "r_shoulder"), 1e-12);

  // The summary says who holds what; bad rules are usage errors.
  const RunResult sum = RunCli({"replay", puppet, "--fast", "--touch", touch});
  ASSERT_EQ(sum.code, 0) << sum.err;
  EXPECT_NE(sum.out.find("mixed by ownership (body: puppet, l_arm: touch, r_arm: touch, l_leg: "
                         "puppet, r_leg: puppet)"),
            std::string::npos)
      << sum.out;
  RunResult bad = RunCli({"replay", puppet, "--fast", "--touch", touch, "--mix", "loudest"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--mix loudest: unknown rule (ownership, last-writer or priority)"),
            std::string::npos)
      << bad.err;
  bad = RunCli({"replay", puppet, "--fast", "--touch", touch, "--owner", "l_arm=mouse"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown source 'mouse'"), std::string::npos) << bad.err;
  bad = RunCli({"replay", puppet, "--fast", "--touch", touch, "--owner", "tail=touch"});
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("'tail', which is not a region"), std::string::npos) << bad.err;
  bad = RunCli({"replay", puppet, "--fast", "--mix", "priority"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--mix is for mixing a touch recording in"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace pb
