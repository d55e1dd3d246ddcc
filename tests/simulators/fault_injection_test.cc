// Replays of the virtual puppet with every kind of injected fault: counts
// on both sides (injected, detected) are exact, nothing crashes, and no
// frame comes from a corrupt report.
#include "simulators/fault_injection.h"

#include <gtest/gtest.h>

#include "simulators/hid_replay_device.h"
#include "simulators/virtual_puppet.h"

namespace pb {
namespace {

constexpr size_t kFrames = 201;  // WaveScript: 4 s at 50 Hz
constexpr size_t kParts = 3;     // pose reports per frame

struct Replayed {
  std::vector<JointFrame> frames;
  PuppetDecoderStats stats;
  InjectedFaults injected;
  std::optional<Error> lost;
};

Replayed Replay(const FaultPlan& plan) {
  auto rec = RecordVirtualPuppet(DefaultPuppetSpec(), WaveScript());
  EXPECT_TRUE(rec.has_value());
  FakeClock clock;
  ReplayOptions options;
  options.fast = true;
  options.faults = plan;
  auto dev = HidReplayDevice::Create(std::move(*rec), "sim", clock, options);
  EXPECT_TRUE(dev.has_value()) << dev.error().ToString();
  Replayed out;
  for (int guard = 0; guard < 100000; ++guard) {
    auto ev = (*dev)->Next(std::chrono::milliseconds(50));
    EXPECT_TRUE(ev.has_value());
    if (!ev->has_value()) continue;
    if (std::holds_alternative<EndOfStream>(**ev)) break;
    if (auto* lost = std::get_if<DeviceLost>(&**ev)) {
      out.lost = lost->error;
      break;
    }
    out.frames.push_back(std::get<JointFrame>(**ev));
  }
  out.stats = (*dev)->stats().decoder;
  out.injected = (*dev)->injected();
  return out;
}

// Every frame that comes out carries exactly the script's angles for its
// time: a corrupt report never leaks into a pose.
void ExpectFramesMatchTheScript(const Replayed& r) {
  const PuppetSpec spec = DefaultPuppetSpec();
  const PuppetScript script = WaveScript();
  for (const JointFrame& f : r.frames) {
    auto expected = EvaluatePuppetScript(spec, script, f.t_s);
    ASSERT_TRUE(expected.has_value());
    for (size_t d = 0; d < expected->size(); ++d) {
      ASSERT_NEAR(f.frame.dof_angles_rad[d], (*expected)[d], 1e-6)
          << "frame at t=" << f.t_s << " dof " << d;
    }
  }
}

TEST(FaultInjection, NoFaultsIsTheCleanReplay) {
  const Replayed r = Replay(FaultPlan{});
  EXPECT_EQ(r.frames.size(), kFrames);
  EXPECT_EQ(r.stats.frames_missing, 0u);
  EXPECT_FALSE(r.lost.has_value());
}

TEST(FaultInjection, DroppedReportsCostExactlyTheirFrames) {
  FaultPlan plan;
  plan.drop = 0.05;
  plan.seed = 3;
  const Replayed r = Replay(plan);
  ASSERT_GT(r.injected.dropped, 0u);
  // A frame is lost when any of its parts is; the counter says how many.
  EXPECT_EQ(r.frames.size() + r.stats.frames_missing, kFrames);
  EXPECT_LE(r.stats.frames_missing, r.injected.dropped);
  EXPECT_GE(r.stats.incomplete_frames, 1u);
  ExpectFramesMatchTheScript(r);
}

TEST(FaultInjection, DuplicatesAreRecognisedAndCostNothing) {
  FaultPlan plan;
  plan.duplicate = 0.1;
  const Replayed r = Replay(plan);
  ASSERT_GT(r.injected.duplicated, 0u);
  EXPECT_EQ(r.frames.size(), kFrames);
  // A repeated part of an unfinished frame just refreshes it; a repeat of a
  // frame's last part arrives after the frame completed.
  EXPECT_LE(r.stats.duplicate_reports, r.injected.duplicated);
  EXPECT_EQ(r.stats.incomplete_frames, 0u);
  ExpectFramesMatchTheScript(r);
}

TEST(FaultInjection, TruncatedAndGarbageReportsAreRejectedAndCounted) {
  FaultPlan plan;
  plan.truncate = 0.03;
  plan.garbage = 0.03;
  plan.seed = 9;
  const Replayed r = Replay(plan);
  ASSERT_GT(r.injected.truncated, 0u);
  ASSERT_GT(r.injected.garbage, 0u);
  // Garbage has a length no report has; its first byte may still name a
  // known report, so it is malformed or unknown, never decoded.
  EXPECT_EQ(r.stats.malformed_reports + r.stats.unknown_reports,
            r.injected.truncated + r.injected.garbage);
  EXPECT_EQ(r.frames.size() + r.stats.frames_missing, kFrames);
  ExpectFramesMatchTheScript(r);
}

TEST(FaultInjection, ReorderedReportsAreStaleOrLoseTheirFrame) {
  FaultPlan plan;
  plan.reorder = 0.05;
  plan.seed = 4;
  const Replayed r = Replay(plan);
  ASSERT_GT(r.injected.reordered, 0u);
  EXPECT_EQ(r.frames.size() + r.stats.frames_missing, kFrames);
  EXPECT_LE(r.stats.frames_missing, r.injected.reordered);
  ExpectFramesMatchTheScript(r);
}

TEST(FaultInjection, ACounterJumpIsCountedWithTheFramesItSkips) {
  FaultPlan plan;
  plan.counter_jumps_at_s = {1.5, 3.0};
  plan.counter_jump = 40;
  const Replayed r = Replay(plan);
  EXPECT_EQ(r.injected.counter_jumps, 2u);
  EXPECT_EQ(r.frames.size(), kFrames) << "no frame is lost, only renumbered";
  EXPECT_EQ(r.stats.counter_jumps, 2u);
  EXPECT_EQ(r.stats.frames_missing, 80u);
  ExpectFramesMatchTheScript(r);
}

TEST(FaultInjection, ADisconnectEndsTheReplayWithDeviceLost) {
  FaultPlan plan;
  plan.disconnect_at_s = 2.0;
  const Replayed r = Replay(plan);
  ASSERT_TRUE(r.lost.has_value());
  EXPECT_EQ(r.lost->code, ErrorCode::kDisconnected);
  EXPECT_NE(r.lost->message.find("disconnected at t=2.000"), std::string::npos);
  EXPECT_EQ(r.frames.size(), 100u) << "frames at 0.00 .. 1.98 s";
}

TEST(FaultInjection, EverythingAtOnceNeverCrashesOrLeaks) {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    FaultPlan plan;
    plan.seed = seed;
    plan.drop = plan.duplicate = plan.reorder = plan.truncate = plan.garbage = 0.05;
    plan.counter_jumps_at_s = {2.0};
    const Replayed r = Replay(plan);
    ExpectFramesMatchTheScript(r);
    EXPECT_LE(r.frames.size(), kFrames);
  }
}

TEST(ParseFaultPlan, ReadsEveryKeyAndRejectsNonsense) {
  auto p = ParseFaultPlan("drop=0.1,dup=0.2,reorder=0.05,truncate=0.01,garbage=0.02,"
                          "jump=1.5,jump_by=7,disconnect=3,seed=42");
  ASSERT_TRUE(p.has_value()) << p.error().ToString();
  EXPECT_EQ(p->drop, 0.1);
  EXPECT_EQ(p->duplicate, 0.2);
  EXPECT_EQ(p->counter_jumps_at_s, std::vector<double>{1.5});
  EXPECT_EQ(p->counter_jump, 7);
  EXPECT_EQ(p->disconnect_at_s, 3.0);
  EXPECT_EQ(p->seed, 42u);
  EXPECT_FALSE(ParseFaultPlan("drop=2").has_value());
  EXPECT_FALSE(ParseFaultPlan("explode=1").has_value());
  EXPECT_FALSE(ParseFaultPlan("drop").has_value());
}

}  // namespace
}  // namespace pb
