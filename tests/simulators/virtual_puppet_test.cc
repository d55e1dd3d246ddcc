#include "simulators/virtual_puppet.h"

#include <gtest/gtest.h>

#include <numbers>

#include "core/io/file.h"
#include "simulators/hid_replay_device.h"
#include "simulators/open_device.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

ReplayOptions Pacing(double speed, bool fast) {
  ReplayOptions o;
  o.speed = speed;
  o.fast = fast;
  return o;
}

std::vector<JointFrame> Drain(InputDevice& dev, uint64_t* timeouts = nullptr) {
  std::vector<JointFrame> frames;
  for (int guard = 0; guard < 1000000; ++guard) {
    auto ev = dev.Next(std::chrono::milliseconds(50));
    EXPECT_TRUE(ev.has_value());
    if (!ev->has_value()) {
      if (timeouts) ++*timeouts;
      continue;
    }
    if (std::holds_alternative<EndOfStream>(**ev)) break;
    frames.push_back(std::get<JointFrame>(**ev));
  }
  return frames;
}

TEST(VirtualPuppet, ReplayGivesBackTheScriptedAnglesThroughTheTextFormat) {
  const PuppetSpec spec = DefaultPuppetSpec();
  const PuppetScript script = WaveScript();
  auto rec = RecordVirtualPuppet(spec, script);
  ASSERT_TRUE(rec.has_value()) << rec.error().ToString();
  // Through hid-recorder text and back, as a file on disk would be.
  auto reparsed = ParseHidRecording(SerializeHidRecording(*rec), "wave.hid");
  ASSERT_TRUE(reparsed.has_value()) << reparsed.error().ToString();
  FakeClock clock;
  auto dev = HidReplayDevice::Create(std::move(*reparsed), "replay:wave.hid", clock,
                                     Pacing(1.0, true));
  ASSERT_TRUE(dev.has_value()) << dev.error().ToString();
  const auto frames = Drain(**dev);
  ASSERT_EQ(frames.size(), 201u) << "4 s at 50 Hz, both ends included";
  double worst = 0.0;
  for (const JointFrame& f : frames) {
    auto expected = EvaluatePuppetScript(spec, script, f.t_s);
    ASSERT_TRUE(expected.has_value());
    ASSERT_EQ(f.frame.dof_angles_rad.size(), expected->size());
    for (size_t d = 0; d < expected->size(); ++d) {
      worst = std::max(worst, std::abs(f.frame.dof_angles_rad[d] - (*expected)[d]));
    }
  }
  EXPECT_LT(worst, 1e-6) << "scripted angles come back to 1e-6 rad";
  EXPECT_EQ((*dev)->stats().decoder.incomplete_frames, 0u);
  EXPECT_EQ((*dev)->stats().decoder.malformed_reports, 0u);
  ASSERT_NE((*dev)->joint_layout(), nullptr);
  EXPECT_EQ((*dev)->joint_layout()->joints[6].name, "l_elbow");
}

TEST(VirtualPuppet, CaptureButtonPressesAreEdgesAtTheScriptedTimes) {
  FakeClock clock;
  auto dev = OpenDevice("sim:virtual-puppet", clock, Pacing(1.0, true));
  ASSERT_TRUE(dev.has_value()) << dev.error().ToString();
  std::vector<double> presses;
  for (const JointFrame& f : Drain(**dev)) {
    if (f.buttons_pressed & puppet::kButtonCapture) presses.push_back(f.t_s);
  }
  const std::vector<double> expected = {1.0, 1.8, 2.6, 3.4};
  ASSERT_EQ(presses.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(presses[i], expected[i], 1e-6) << "press " << i;
  }
}

TEST(VirtualPuppet, PacedReplayFollowsTheInjectedClock) {
  FakeClock clock(100.0);
  auto dev = OpenDevice("sim:virtual-puppet", clock, Pacing(2.0, false));
  ASSERT_TRUE(dev.has_value());
  uint64_t timeouts = 0;
  const auto frames = Drain(**dev, &timeouts);
  ASSERT_EQ(frames.size(), 201u);
  // At speed 2 the 4 s session takes 2 s of clock time; waits longer than
  // the 50 ms timeout come back as timeouts, never as early frames.
  EXPECT_NEAR(clock.NowS(), 102.0, 1e-9);
  EXPECT_EQ(timeouts, 0u) << "frames are 20 ms apart, under the timeout";
}

TEST(VirtualPuppet, SlowPacingTimesOutInsteadOfBlocking) {
  FakeClock clock;
  auto dev = OpenDevice("sim:virtual-puppet", clock, Pacing(0.01, false));
  ASSERT_TRUE(dev.has_value());
  // Frame 0 is released at once; frame 1 is due 2 s later at speed 0.01.
  auto first = (*dev)->Next(std::chrono::milliseconds(50));
  ASSERT_TRUE(first.has_value() && first->has_value());
  auto second = (*dev)->Next(std::chrono::milliseconds(50));
  ASSERT_TRUE(second.has_value());
  EXPECT_FALSE(second->has_value());
  EXPECT_NEAR(clock.NowS(), 0.05, 1e-9);
}

TEST(VirtualPuppet, TheBundledExampleIsThisRecording) {
  auto rec = RecordVirtualPuppet(DefaultPuppetSpec(), WaveScript());
  ASSERT_TRUE(rec.has_value());
  auto file = ReadFile(testing::SourcePath("examples/virtual-puppet-wave.hid"));
  ASSERT_TRUE(file.has_value()) << file.error().ToString();
  EXPECT_EQ(*file, SerializeHidRecording(*rec))
      << "regenerate with: posebridge record --device sim:virtual-puppet "
         "-o examples/virtual-puppet-wave.hid";
}

TEST(VirtualPuppet, ScriptErrorsNameTheJoint) {
  PuppetScript s = WaveScript();
  s.keys[1].angles_rad["tail"] = {0.0};
  auto r = RecordVirtualPuppet(DefaultPuppetSpec(), s);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("'tail'"), std::string::npos);
  s = WaveScript();
  s.keys[1].angles_rad["l_elbow"] = {0.0, 1.0};
  EXPECT_FALSE(RecordVirtualPuppet(DefaultPuppetSpec(), s).has_value());
}

TEST(VirtualPuppet, ScriptAnglesAreClampedToTheDofRange) {
  PuppetScript s;
  s.keys.push_back({0.0, {{"l_elbow", {-300 * kDeg}}}});
  auto v = EvaluatePuppetScript(DefaultPuppetSpec(), s, 0.0);
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR((*v)[18], -160 * kDeg, 1e-12);  // six 3-DOF joints come first
}

TEST(HidReplayDevice, ARecordingWithoutAPuppetIsAClearError) {
  PB_REQUIRE_SHARED_DATA("recordings/hid/Wacom_PenPartner.hidrecord.txt");
  FakeClock clock;
  auto dev = OpenDevice(testing::SharedDataPath("recordings/hid/Wacom_PenPartner.hidrecord.txt"),
                        clock);
  ASSERT_FALSE(dev.has_value());
  EXPECT_EQ(dev.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(dev.error().message.find("WACOM FT-0203-UV1.4-2"), std::string::npos);
  EXPECT_NE(dev.error().message.find("not a posebridge puppet"), std::string::npos);
}

}  // namespace
}  // namespace pb
