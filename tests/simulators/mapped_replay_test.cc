// A DIY encoder board through the whole pipeline: a joystick-class
// descriptor of our own (tests/helpers/as5600_board.h), reports for known
// angles, a hid-recorder file on disk, a replay with the shipped mapping
// file (examples/as5600-six-axis.map), PuppetMapper and the default
// humanoid.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "devices/filtered_device.h"
#include "devices/puppet_mapper.h"
#include "simulators/open_device.h"
#include "tests/helpers/as5600_board.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
using testing::kAs5600Axes;
using testing::kAs5600StepRad;

const std::string kMapPath = testing::SourcePath("examples/as5600-six-axis.map");

std::string WriteRecording(const std::string& name, const HidRecording& rec) {
  const std::string path = testing::TempDir(name) + "/board.hid";
  EXPECT_TRUE(SaveHidRecording(path, rec).has_value());
  return path;
}

DeviceMapping LoadExampleMapping() {
  auto m = LoadMappingFile(kMapPath);
  EXPECT_TRUE(m.has_value()) << m.error().ToString();
  return m.value_or(DeviceMapping{});
}

std::vector<JointFrame> Drain(InputDevice& dev) {
  std::vector<JointFrame> frames;
  for (int guard = 0; guard < 100000; ++guard) {
    auto ev = dev.Next(std::chrono::milliseconds(50));
    EXPECT_TRUE(ev.has_value());
    if (!ev || !ev->has_value()) continue;
    if (!std::holds_alternative<JointFrame>(**ev)) break;
    frames.push_back(std::get<JointFrame>(**ev));
  }
  return frames;
}

// The helper's axis (report order) that layout DOF `d` reads.
size_t AxisOfDof(const PuppetLayout& layout, size_t d) {
  const PuppetDofLayout& dof = layout.dofs[d];
  const std::string& joint = layout.joints[static_cast<size_t>(dof.joint)].name;
  const char axis = dof.axis == DofAxis::kX ? 'x' : dof.axis == DofAxis::kY ? 'y' : 'z';
  for (size_t i = 0; i < kAs5600Axes.size(); ++i) {
    if (joint == kAs5600Axes[i].joint && axis == kAs5600Axes[i].dof) return i;
  }
  ADD_FAILURE() << "DOF " << d << " (" << joint << " " << axis << ") is not on the board";
  return 0;
}

// A fast replay never sleeps; the device keeps a reference to the clock.
FakeClock g_clock;

Result<std::unique_ptr<InputDevice>> OpenBoard(const std::string& path,
                                               const DeviceMapping& mapping, FilterMode mode) {
  FakeClock& clock = g_clock;
  OpenOptions o;
  o.replay.fast = true;
  o.mapping = &mapping;
  o.filter.mode = mode;
  return OpenDevice("replay:" + path, clock, o);
}

TEST(MappedReplay, AnglesComeBackWithinOneEncoderStepThroughTheWholePipeline) {
  const HidRecording rec = testing::As5600Recording();
  // The script really crosses the 4095 -> 0 boundary on the twist sensor.
  int high = 0, low = 0;
  for (const HidRecordedReport& r : rec.devices[0].reports) {
    const int y = (r.bytes[3] >> 4) | (r.bytes[4] << 4);  // the second 12-bit axis
    if (y > 3900) ++high;
    if (y < 700) ++low;
  }
  ASSERT_GT(high, 0);
  ASSERT_GT(low, 0) << "the recording must wrap";

  const std::string path = WriteRecording("mapped-replay", rec);
  const DeviceMapping mapping = LoadExampleMapping();
  const Skeleton skel = DefaultHumanoid();
  ASSERT_TRUE(CheckMappingJoints(mapping, skel).has_value());
  auto dev = OpenBoard(path, mapping, FilterMode::kOff);
  ASSERT_TRUE(dev.has_value()) << dev.error().ToString();
  EXPECT_EQ(dynamic_cast<FilteredDevice*>(dev->get()), nullptr);
  EXPECT_EQ((*dev)->info().name, testing::kAs5600Name);
  const PuppetLayout* layout = (*dev)->joint_layout();
  ASSERT_NE(layout, nullptr) << "a mapped layout is known before the first frame";
  ASSERT_EQ(layout->dofs.size(), 6u);
  auto mapper = PuppetMapper::Create(skel, *layout);
  ASSERT_TRUE(mapper.has_value()) << mapper.error().ToString();

  const auto frames = Drain(**dev);
  ASSERT_EQ(frames.size(), 301u);
  const size_t sh = static_cast<size_t>(*skel.FindJoint("l_shoulder"));
  const size_t el = static_cast<size_t>(*skel.FindJoint("l_elbow"));
  const size_t wr = static_cast<size_t>(*skel.FindJoint("l_wrist"));
  double worst_dof = 0.0, worst_pose = 0.0, biggest_jump = 0.0;
  std::vector<double> previous;
  std::vector<double> presses;
  Pose pose;
  for (const JointFrame& f : frames) {
    const auto deg = testing::As5600ScriptDeg(f.t_s);
    const auto& a = f.frame.dof_angles_rad;
    for (size_t d = 0; d < a.size(); ++d) {
      worst_dof = std::max(worst_dof, std::abs(a[d] - deg[AxisOfDof(*layout, d)] * kDeg));
      if (!previous.empty()) biggest_jump = std::max(biggest_jump, std::abs(a[d] - previous[d]));
    }
    previous = a;
    if (f.buttons_pressed & puppet::kButtonCapture) presses.push_back(f.t_s);

    ASSERT_TRUE(mapper->Apply(f.frame, &pose));
    // The file composes the shoulder Z, Y, X; the wrist Y, X.
    const Quat shoulder = AxisAngle(Vec3::UnitZ(), deg[0] * kDeg) *
                          AxisAngle(Vec3::UnitY(), deg[1] * kDeg) *
                          AxisAngle(Vec3::UnitX(), deg[2] * kDeg);
    const Quat elbow = AxisAngle(Vec3::UnitX(), deg[3] * kDeg);
    const Quat wrist =
        AxisAngle(Vec3::UnitY(), deg[4] * kDeg) * AxisAngle(Vec3::UnitX(), deg[5] * kDeg);
    worst_pose = std::max({worst_pose, AngleBetween(shoulder, pose.local_rotations[sh]),
                           AngleBetween(elbow, pose.local_rotations[el]),
                           AngleBetween(wrist, pose.local_rotations[wr])});
    EXPECT_QUAT_NEAR(Quat::Identity(), pose.local_rotations[0], 1e-12) << "unmapped joints rest";
  }
  std::printf("[ measured ] worst DOF error %.3g counts, worst joint rotation error %.3g counts\n",
              worst_dof / kAs5600StepRad, worst_pose / kAs5600StepRad);
  EXPECT_LE(worst_dof, kAs5600StepRad) << "every DOF within one encoder step";
  EXPECT_LE(worst_pose, 3 * kAs5600StepRad) << "a joint: its DOFs' errors add up at most";
  EXPECT_LT(biggest_jump, 2.0 * kDeg) << "no 360-degree jump where the twist sensor wraps";

  // The held pose (1.5 -> 2.5 s), with sign, zero and offset applied: the
  // twist is -60 degrees although its sensor reads 587, past 4095 -> 0 from
  // its zero of 4000.
  const JointFrame& held = frames[200];
  ASSERT_NEAR(held.t_s, 2.0, 1e-9);
  const auto& held_report = rec.devices[0].reports[200].bytes;
  EXPECT_EQ((held_report[3] >> 4) | (held_report[4] << 4), 587);
  for (size_t d = 0; d < held.frame.dof_angles_rad.size(); ++d) {
    if (AxisOfDof(*layout, d) == 1) {
      EXPECT_NEAR(held.frame.dof_angles_rad[d], -60 * kDeg, kAs5600StepRad);
    }
  }
  Pose held_pose;
  ASSERT_TRUE(mapper->Apply(held.frame, &held_pose));
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), -90 * kDeg), held_pose.local_rotations[el],
                   kAs5600StepRad);
  ASSERT_EQ(presses.size(), 1u);
  EXPECT_NEAR(presses[0], testing::kAs5600CaptureAtS, 1e-9);

  const DeviceStats s = (*dev)->stats();
  EXPECT_EQ(s.decoder.frames, 301u);
  EXPECT_EQ(s.decoder.malformed_reports + s.decoder.out_of_range + s.decoder.unknown_reports, 0u);
}

TEST(MappedReplay, TheFilterIsOnByDefaultForAMappedBoard) {
  const std::string path = WriteRecording("mapped-filter", testing::As5600Recording());
  const DeviceMapping mapping = LoadExampleMapping();
  auto dev = OpenBoard(path, mapping, FilterMode::kAuto);
  ASSERT_TRUE(dev.has_value()) << dev.error().ToString();
  ASSERT_NE(dynamic_cast<FilteredDevice*>(dev->get()), nullptr);
  const PuppetLayout* layout = (*dev)->joint_layout();
  ASSERT_NE(layout, nullptr);
  size_t elbow = 0;
  for (size_t d = 0; d < layout->dofs.size(); ++d) {
    if (AxisOfDof(*layout, d) == 3) elbow = d;
  }
  double max_lag = 0.0, hold_error = 0.0;
  for (const JointFrame& f : Drain(**dev)) {
    const double script = testing::As5600ScriptDeg(f.t_s)[3] * kDeg;
    const double got = f.frame.dof_angles_rad[elbow];
    if (f.t_s > 0.6 && f.t_s < 1.5) {
      // Bending from 0 to -90 degrees: the filtered elbow trails behind.
      EXPECT_GT(got, script) << "t=" << f.t_s;
      max_lag = std::max(max_lag, got - script);
    }
    if (std::abs(f.t_s - testing::kAs5600CaptureAtS) < 1e-9) hold_error = std::abs(got - script);
  }
  std::printf("[ measured ] elbow at 90 deg/s: filtered lag up to %.2f deg; %.3g counts off "
              "0.9 s into the hold\n",
              max_lag / kDeg, hold_error / kAs5600StepRad);
  EXPECT_GT(max_lag, kAs5600StepRad) << "the filter does something";
  EXPECT_LT(max_lag, 10 * kDeg);
  EXPECT_LE(hold_error, kAs5600StepRad) << "settled when the capture button is pressed";
}

TEST(MappedReplay, ProfileReplaysStayUnfilteredUnlessAskedFor) {
  FakeClock clock;
  OpenOptions o;
  o.replay.fast = true;
  auto plain = OpenDevice("sim:virtual-puppet", clock, o);
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(dynamic_cast<FilteredDevice*>(plain->get()), nullptr);
  o.filter.mode = FilterMode::kOn;
  o.filter.params.beta = 1.5;
  auto filtered = OpenDevice("sim:virtual-puppet", clock, o);
  ASSERT_TRUE(filtered.has_value());
  auto* f = dynamic_cast<FilteredDevice*>(filtered->get());
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->params().beta, 1.5);
  o.filter.params.min_cutoff_hz = 0.0;
  auto bad = OpenDevice("sim:virtual-puppet", clock, o);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);

  const DeviceMapping mapping = LoadExampleMapping();
  OpenOptions with_mapping;
  with_mapping.mapping = &mapping;
  auto sim = OpenDevice("sim:virtual-puppet", clock, with_mapping);
  ASSERT_FALSE(sim.has_value()) << "the virtual puppet speaks the profile";
}

TEST(MappedReplay, WithoutAMappingTheBoardIsRefusedWithAHint) {
  const std::string path = WriteRecording("mapped-none", testing::As5600Recording());
  FakeClock clock;
  auto dev = OpenDevice(path, clock);
  ASSERT_FALSE(dev.has_value());
  EXPECT_EQ(dev.error().code, ErrorCode::kUnsupported);
  EXPECT_EQ(dev.error().file, path);
  EXPECT_NE(dev.error().message.find("not a posebridge puppet"), std::string::npos);
  EXPECT_NE(dev.error().message.find("needs a mapping file"), std::string::npos)
      << dev.error().message;
}

TEST(MappedReplay, AMappingForAnotherBoardIsRefused) {
  const std::string path = WriteRecording("mapped-other", testing::As5600Recording());
  auto text = ReadFile(kMapPath);
  ASSERT_TRUE(text.has_value());
  const std::string other = std::string(*text).replace(text->find("product = 0002"), 14,
                                                       "product = 0a56");
  auto mapping = ParseMappingFile(other, "other.map");
  ASSERT_TRUE(mapping.has_value()) << mapping.error().ToString();
  auto dev = OpenBoard(path, *mapping, FilterMode::kOff);
  ASSERT_FALSE(dev.has_value());
  EXPECT_NE(dev.error().message.find("1209:0002 is not the mapping's 1209:0a56"),
            std::string::npos)
      << dev.error().ToString();
}

TEST(MappedReplay, BindErrorsPointIntoTheMappingFileNotTheRecording) {
  const std::string path = WriteRecording("mapped-bind", testing::As5600Recording());
  auto mapping = ParseMappingFile(
      "version = 1\n\n[axis]\nusage = generic-desktop:wheel\njoint = l_elbow\ndof = x\n"
      "scale = 1\n",
      "wheel.map");
  ASSERT_TRUE(mapping.has_value());
  auto dev = OpenBoard(path, *mapping, FilterMode::kAuto);
  ASSERT_FALSE(dev.has_value());
  EXPECT_EQ(dev.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(dev.error().ToString().rfind("wheel.map:4:9: usage generic-desktop:wheel", 0), 0u)
      << dev.error().ToString();
}

TEST(MappedReplay, TheBundledExampleIsThisRecording) {
  auto file = ReadFile(testing::SourcePath("examples/as5600-six-axis.hid"));
  ASSERT_TRUE(file.has_value()) << file.error().ToString();
  EXPECT_EQ(*file, SerializeHidRecording(testing::As5600Recording()))
      << "regenerate with: mapped_replay_test --gtest_also_run_disabled_tests "
         "--gtest_filter=*RegenerateExample";
}

TEST(MappedReplay, DISABLED_RegenerateExample) {
  ASSERT_TRUE(SaveHidRecording(testing::SourcePath("examples/as5600-six-axis.hid"),
                               testing::As5600Recording())
                  .has_value());
}

}  // namespace
}  // namespace pb
