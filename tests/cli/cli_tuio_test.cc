// `posebridge replay tuio:...`: a live TUIO source over real loopback UDP,
// packets serialised by liblo while the CLI listens.
#include <gtest/gtest.h>

#include <chrono>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/kinematics/ik_solver.h"
#include "core/skeleton/default_humanoid.h"
#include "devices/touch_gestures.h"
#include "devices/tuio_listener.h"
#include "tests/helpers/pose_json.h"
#include "tests/helpers/run_cli.h"
#include "tests/helpers/test_data.h"
#include "tests/helpers/tuio_packets.h"

namespace pb {
namespace {

using testing::RunCli;
using testing::RunResult;
using testing::TuioBundle;

// A port nobody listens on now (bound once by the system, then freed).
uint16_t FreePort() {
  auto l = TuioListener::Open(TuioEndpoint{"127.0.0.1", 0});
  EXPECT_TRUE(l) << l.error().ToString();
  return l ? (*l)->port() : uint16_t{0};
}

// Runs the CLI in a thread while `send` sends to its port.
template <typename Send>
RunResult ListenWhile(const std::vector<std::string>& argv, Send send) {
  RunResult r{};
  std::thread cli([&] { r = RunCli(argv); });
  // The listener binds within milliseconds; TUIO repeats its whole state
  // every frame, so an early packet lost would cost nothing anyway.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  send();
  cli.join();
  return r;
}

std::vector<nlohmann::json> Lines(const std::string& out) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// One finger from (x0, y0) to (x1, y1) in `steps` frames, then a lift.
void Drag(uint16_t port, float x0, float y0, float x1, float y1, int steps) {
  lo_address to = lo_address_new("127.0.0.1", std::to_string(port).c_str());
  for (int k = 0; k <= steps; ++k) {
    const float s = static_cast<float>(k) / static_cast<float>(steps);
    TuioBundle b;
    b.Source("cli-test@127.0.0.1").Alive({3}).Set({3, x0 + s * (x1 - x0), y0 + s * (y1 - y0)});
    b.Fseq(k + 1);
    lo_send_bundle(to, b.get());
    std::this_thread::sleep_for(std::chrono::milliseconds(4));
  }
  TuioBundle lift;
  lift.Source("cli-test@127.0.0.1").Alive({}).Fseq(steps + 2);
  lo_send_bundle(to, lift.get());
  lo_address_free(to);
}

TEST(CliTuio, PrintsOneLinePerTuioFrameAndASummary) {
  const uint16_t port = FreePort();
  const std::string uri = "tuio:udp://127.0.0.1:" + std::to_string(port);
  const RunResult r = ListenWhile({"replay", uri, "--duration", "1", "--jsonl", "--surface-mm",
                                   "400,300"},
                                  [&] { Drag(port, 0.25f, 0.5f, 0.5f, 0.5f, 10); });
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("listening for TUIO on udp://127.0.0.1:" + std::to_string(port)),
            std::string::npos)
      << r.err;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 12u) << r.out;
  EXPECT_EQ(lines[0]["source"], "cli-test@127.0.0.1");
  ASSERT_EQ(lines[0]["contacts"].size(), 1u);
  EXPECT_NEAR(lines[0]["contacts"][0]["x_mm"].get<double>(), 100.0, 1e-3);
  EXPECT_NEAR(lines[10]["contacts"][0]["x_mm"].get<double>(), 200.0, 1e-3);
  EXPECT_NEAR(lines[10]["contacts"][0]["y_mm"].get<double>(), 150.0, 1e-3);
  EXPECT_NEAR(lines[10]["contacts"][0]["x_norm"].get<double>(), 0.5, 1e-6);
  EXPECT_EQ(lines[11]["ended"], lines[0]["began"]);
  EXPECT_TRUE(lines[11]["contacts"].empty());

  const uint16_t port2 = FreePort();
  const RunResult sum =
      ListenWhile({"replay", "tuio:udp://127.0.0.1:" + std::to_string(port2), "--duration", "1"},
                  [&] { Drag(port2, 0.1f, 0.1f, 0.2f, 0.2f, 4); });
  ASSERT_EQ(sum.code, 0) << sum.err;
  EXPECT_NE(sum.out.find(": 6 frames up to "), std::string::npos) << sum.out;
  EXPECT_NE(sum.out.find(" from 1 source (cli-test@127.0.0.1), 1 contacts, at most 1 at once"),
            std::string::npos)
      << sum.out;
}

TEST(CliTuio, GesturesDragAHandFromATuioTable) {
  // The table is 400 x 250 mm; find the left hand on it as the CLI frames
  // the default humanoid.
  const Skeleton skel = DefaultHumanoid();
  const Pose rest = Pose::Rest(skel);
  const Camera cam = GestureCamera(skel, rest, 400.0, 250.0);
  auto hand = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), rest));
  ASSERT_TRUE(hand);
  const float x0 = static_cast<float>(hand->x_mm / 400.0);
  const float y0 = static_cast<float>(hand->y_mm / 250.0);
  const float y1 = static_cast<float>((hand->y_mm - 30.0) / 250.0);  // 30 mm up
  const uint16_t port = FreePort();
  const RunResult r = ListenWhile({"replay", "tuio:udp://127.0.0.1:" + std::to_string(port),
                                   "--duration", "1", "--jsonl", "--gestures", "--surface-mm",
                                   "400,250"},
                                  [&] { Drag(port, x0, y0, x0, y1, 10); });
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<nlohmann::json> events, poses;
  for (const auto& j : Lines(r.out)) {
    if (j.contains("gesture")) events.push_back(j);
    if (j.contains("joints")) poses.push_back(j);
  }
  ASSERT_GE(events.size(), 2u) << r.out;
  EXPECT_EQ(events.front()["gesture"], "hand_drag");
  EXPECT_EQ(events.front()["handle"], "l_wrist");
  EXPECT_EQ(events.back()["phase"], "ended");
  ASSERT_FALSE(poses.empty());
  const Pose pose = testing::PoseFromJsonLine(skel, poses.back());
  auto now = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), pose));
  ASSERT_TRUE(now);
  // float positions over the wire: 0.25 mm of 400 mm is 6e-4, far above
  // float's 6e-8 steps.
  EXPECT_NEAR(now->x_mm, hand->x_mm, 0.25);
  EXPECT_NEAR(now->y_mm, hand->y_mm - 30.0, 0.25);
}

TEST(CliTuio, FingersOnATuioTableRefineAPuppetReplayLive) {
  const Skeleton skel = DefaultHumanoid();
  const Pose rest = Pose::Rest(skel);
  const Camera cam = GestureCamera(skel, rest, 400.0, 250.0);
  auto hand = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), rest));
  ASSERT_TRUE(hand);
  const float x0 = static_cast<float>(hand->x_mm / 400.0);
  const float y0 = static_cast<float>(hand->y_mm / 250.0);
  const float y1 = static_cast<float>((hand->y_mm - 30.0) / 250.0);
  const uint16_t port = FreePort();
  // The 4 s wave session plays in real time while the fingers come in.
  const RunResult r = ListenWhile(
      {"replay", testing::SourcePath("examples/virtual-puppet-wave.hid"), "--jsonl", "--touch",
       "tuio:udp://127.0.0.1:" + std::to_string(port), "--surface-mm", "400,250"},
      [&] { Drag(port, x0, y0, x0, y1, 10); });
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = Lines(r.out);
  ASSERT_GT(lines.size(), 100u);
  const Pose last = testing::PoseFromJsonLine(skel, lines.back());
  // The hand stays where the finger left it (the arms are the touch's),
  // the body is the puppet's wave.
  auto now = cam.Project(EffectorPosition(skel, *skel.FindChain("l_arm"), last));
  ASSERT_TRUE(now);
  EXPECT_NEAR(now->x_mm, hand->x_mm, 0.25);
  EXPECT_NEAR(now->y_mm, hand->y_mm - 30.0, 0.25);
  const RunResult alone =
      RunCli({"replay", testing::SourcePath("examples/virtual-puppet-wave.hid"), "--fast", "--jsonl"});
  ASSERT_EQ(alone.code, 0) << alone.err;
  const auto puppet = Lines(alone.out);
  ASSERT_EQ(puppet.size(), lines.size());
  for (const char* joint : {"waist", "chest", "neck", "head", "r_hip"}) {
    EXPECT_EQ(puppet.back()["joints"][joint], lines.back()["joints"][joint]) << joint;
  }
}

TEST(CliTuio, RejectsBadOptionsAndReportsABusyPort) {
  RunResult r = RunCli({"replay", "tuio:udp://127.0.0.1:3333", "--surface-mm", "400x300"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--surface-mm wants WIDTH,HEIGHT in millimetres"), std::string::npos)
      << r.err;
  r = RunCli({"replay", "tuio:udp://127.0.0.1:3333", "--fast"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--fast is not for a live touch source"), std::string::npos) << r.err;
  r = RunCli({"replay", "tuio:udp://1.2.3:3333"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not an IPv4 address"), std::string::npos) << r.err;
  r = RunCli({"replay", "recording.evemu", "--duration", "2"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--duration is for live touch input"), std::string::npos) << r.err;
  auto busy = TuioListener::Open(TuioEndpoint{"127.0.0.1", 0});
  ASSERT_TRUE(busy);
  r = RunCli({"replay", "tuio:udp://127.0.0.1:" + std::to_string((*busy)->port()), "--duration",
              "1"});
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot listen on udp://127.0.0.1:"), std::string::npos) << r.err;
}

TEST(CliTuio, DevicesListsTheSourcesItHears) {
  const uint16_t port = FreePort();
  const std::string uri = "tuio:udp://127.0.0.1:" + std::to_string(port);
  const RunResult r = ListenWhile({"devices", "--json", "--tuio=" + uri, "--listen", "0.8"}, [&] {
    Drag(port, 0.1f, 0.1f, 0.2f, 0.2f, 4);
  });
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  std::vector<nlohmann::json> tuio;
  for (const auto& d : j["devices"]) {
    if (d["kind"] == "tuio") tuio.push_back(d);
  }
  ASSERT_EQ(tuio.size(), 1u) << r.out;
  EXPECT_EQ(tuio[0]["uri"], uri);
  EXPECT_EQ(tuio[0]["name"], "cli-test@127.0.0.1");
  EXPECT_EQ(tuio[0]["frames"], 6);
  EXPECT_EQ(tuio[0]["cursors"], 1);

  const RunResult quiet =
      RunCli({"devices", "--tuio=tuio:udp://127.0.0.1:" + std::to_string(FreePort()), "--listen",
              "0.1"});
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_NE(quiet.out.find("note: no TUIO source heard on tuio:udp://127.0.0.1:"),
            std::string::npos)
      << quiet.out;
  EXPECT_EQ(RunCli({"devices", "--listen", "1"}).code, 2);
}

}  // namespace
}  // namespace pb
