// bench/puppet_bench.cc: the tangible-puppet input path of issue #5, from
// HID reports to model-space joints, and how fast a recording replays.
//
//   pb_puppet_bench [--frames=N] [--replay-reports=M] [--repeats=R]
//                   [--markdown=FILE] [--no-gbench] [--benchmark_...]
// (small counts, e.g. --frames=2000 --replay-reports=20000, for a smoke run
// under ASan.)
//
// 1. Builds a 20-joint skeleton (the default humanoid plus l_midtarsal,
//    r_midtarsal and skull_tip: the one pb_kinematics_bench samples) and a
//    puppet with the same joint names: the default puppet's 13 ball joints
//    (3 full-turn DOFs each, -180..180 degrees) and 4 hinges, plus 3 more
//    hinges for the new joints. 46 DOFs at 14 bits, so one frame takes two
//    64-byte pose reports. The virtual puppet (simulators/virtual_puppet.h)
//    records it moving ten joints at 250 frames/s: N frames (default
//    100,000) for the pipeline.
// 2. A calibration of every DOF (devices/calibration.h): a neutral offset of
//    a few degrees each, every third sign -1, unwrap on for every other
//    full-turn DOF; bound to the decoded layout with Calibrator::Bind.
// 3. Per frame, timed with steady_clock around all of it: every report of
//    the frame through HidFrameDecoder::Feed (the puppet profile), then
//    Calibrator::Apply, DofFilterBank::Apply (One Euro, default parameters),
//    PuppetMapper::Apply and LocalToModel (FK). R passes (default 3), each
//    with a fresh pipeline; a frame's fastest pass counts. Per report is per
//    frame divided by the reports per frame. R more passes read the clock
//    between the stages as well, for each stage's time alone.
// 4. Replays a virtual-puppet recording of at least M reports (default
//    1,000,000) through HidReplayDevice with fast = true, on this thread,
//    calling Next() until EndOfStream, under a Clock that never sleeps. R
//    passes, each with a new device; the fastest counts: reports/s and
//    frames/s.
// 5. Runs the same cases as Google Benchmark benchmarks (unless
//    --no-gbench), and writes the Markdown tables to FILE (or stdout).
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "bench/report.h"
#include "bench/stats.h"
#include "core/animation/pose.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "core/time.h"
#include "devices/calibration.h"
#include "devices/one_euro_filter.h"
#include "devices/puppet_mapper.h"
#include "protocols/hid/hid_recording.h"
#include "protocols/mapping/hid_frame_decoder.h"
#include "protocols/puppet/puppet_profile.h"
#include "simulators/hid_replay_device.h"
#include "simulators/virtual_puppet.h"

namespace pb::bench {
namespace {

using Steady = std::chrono::steady_clock;

constexpr int kJoints = 20;
constexpr int kBitsPerDof = 14;
constexpr double kRate_hz = 250.0;
constexpr double kKeySpacing_s = 1.0;
constexpr double kDeg = std::numbers::pi / 180.0;
// The targets.
constexpr double kTargetP99PerReport_s = 5e-6;
constexpr double kTargetReportsPerSecond = 1e6;

double Seconds(Steady::duration d) { return std::chrono::duration<double>(d).count(); }

[[noreturn]] void Die(const std::string& what) {
  std::cerr << "pb_puppet_bench: " << what << "\n";
  std::abort();
}

// This thread's CPU time, seconds.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// ---------------------------------------------------------------------------
// Command line

struct Options {
  int64_t frames = 100000;             // pipeline frames
  int64_t replay_reports = 1000000;    // at least this many reports replayed
  int repeats = 3;                     // passes (the fastest counts)
  std::string markdown;                // empty: stdout
  bool gbench = true;
};

bool ParseOptions(int argc, char** argv, Options* options) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&](std::string_view flag) -> std::optional<std::string> {
      if (arg.substr(0, flag.size()) == flag && arg.size() > flag.size() &&
          arg[flag.size()] == '=') {
        return std::string(arg.substr(flag.size() + 1));
      }
      return std::nullopt;
    };
    if (auto f = value("--frames")) {
      options->frames = std::atoll(f->c_str());
      if (options->frames < 2) {
        std::cerr << "pb_puppet_bench: --frames needs a count of at least 2\n";
        return false;
      }
    } else if (auto n = value("--replay-reports")) {
      options->replay_reports = std::atoll(n->c_str());
      if (options->replay_reports < 1) {
        std::cerr << "pb_puppet_bench: --replay-reports needs a positive count\n";
        return false;
      }
    } else if (auto r = value("--repeats")) {
      options->repeats = std::atoi(r->c_str());
      if (options->repeats < 1) {
        std::cerr << "pb_puppet_bench: --repeats needs a positive count\n";
        return false;
      }
    } else if (auto m = value("--markdown")) {
      options->markdown = *m;
    } else if (arg == "--no-gbench") {
      options->gbench = false;
    } else {
      std::cerr << "pb_puppet_bench: unknown argument '" << arg << "'\n";
      return false;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// The skeleton, the puppet, its calibration and its recordings

RawJoint* FindRaw(std::vector<RawJoint>& joints, std::string_view name) {
  for (RawJoint& j : joints) {
    if (j.name == name) return &j;
    if (RawJoint* found = FindRaw(j.children, name)) return found;
  }
  return nullptr;
}

void AddLeaf(RawSkeleton* raw, std::string_view parent, std::string name, const Vec3& at_m) {
  RawJoint* p = FindRaw(raw->roots, parent);
  if (p == nullptr) Die("no joint " + std::string(parent) + " in the default humanoid");
  RawJoint leaf;
  leaf.name = std::move(name);
  leaf.rest_local.translation_m = at_m;
  p->children.push_back(std::move(leaf));
}

// The default humanoid (17 joints) plus three H-Anim leaves: 20 joints, as
// in pb_kinematics_bench.
Skeleton TwentyJointSkeleton() {
  RawSkeleton raw = DefaultHumanoidRaw();
  AddLeaf(&raw, "l_ankle", "l_midtarsal", Vec3(0.0, -0.05, 0.10));
  AddLeaf(&raw, "r_ankle", "r_midtarsal", Vec3(0.0, -0.05, 0.10));
  AddLeaf(&raw, "head", "skull_tip", Vec3(0.0, 0.12, 0.0));
  Result<Skeleton> built = BuildSkeleton(raw);
  if (!built) Die("BuildSkeleton: " + built.error().ToString());
  if (built->num_joints() != kJoints) Die("the skeleton does not have 20 joints");
  return std::move(built).value();
}

int SpecJoint(const PuppetSpec& spec, std::string_view name) {
  for (size_t j = 0; j < spec.joints.size(); ++j) {
    if (spec.joints[j].name == name) return static_cast<int>(j);
  }
  Die("no joint " + std::string(name) + " in the puppet");
}

// The default puppet (13 full-turn ball joints, 4 hinges) plus hinges for
// the skeleton's three extra joints, at 14 bits per DOF.
PuppetSpec TwentyJointPuppet() {
  PuppetSpec spec = DefaultPuppetSpec();
  spec.bits_per_dof = kBitsPerDof;
  spec.serial = "VP-BENCH-20";
  const int l_ankle = SpecJoint(spec, "l_ankle"), r_ankle = SpecJoint(spec, "r_ankle"),
            head = SpecJoint(spec, "head");
  spec.joints.push_back({"l_midtarsal", l_ankle, {{DofAxis::kX, -30, 30}}});
  spec.joints.push_back({"r_midtarsal", r_ankle, {{DofAxis::kX, -30, 30}}});
  spec.joints.push_back({"skull_tip", head, {{DofAxis::kX, -30, 30}}});
  if (spec.joints.size() != static_cast<size_t>(kJoints)) Die("the puppet does not have 20 joints");
  if (auto valid = ValidatePuppetSpec(spec); !valid) {
    Die("ValidatePuppetSpec: " + valid.error().ToString());
  }
  return spec;
}

size_t DofCount(const PuppetSpec& spec) {
  size_t n = 0;
  for (const PuppetJointSpec& j : spec.joints) n += j.dofs.size();
  return n;
}

// Ten joints moving at once, each DOF a sine of its own period and phase,
// sampled into a key every kKeySpacing_s (linear in between). The waist and
// the pelvis twist far (up to 150 degrees), the limbs swing, the knees and
// elbows bend through their hinge ranges; the capture button goes down
// every 2 s.
PuppetScript MovingScript(const PuppetSpec& spec, int64_t frames) {
  struct Mover {
    const char* joint;
    std::vector<double> amplitude_deg;  // per DOF, in the joint's DOF order
    std::vector<double> center_deg;
  };
  // Ball joints list Z, Y, X (DefaultPuppetSpec); hinges X.
  const std::vector<Mover> movers = {
      {"pelvis_root", {10, 150, 5}, {0, 0, 0}},
      {"waist", {15, 120, 10}, {0, 0, 0}},
      {"head", {20, 60, 30}, {0, 0, 0}},
      {"l_shoulder", {60, 30, 40}, {70, 0, -10}},
      {"l_elbow", {70}, {-75}},
      {"r_shoulder", {50, 20, 30}, {-50, 0, 0}},
      {"r_elbow", {60}, {-70}},
      {"l_hip", {20, 10, 40}, {0, 0, 10}},
      {"l_knee", {70}, {75}},
      {"skull_tip", {25}, {0}},
  };
  PuppetScript script;
  script.rate_hz = kRate_hz;
  script.duration_s = static_cast<double>(frames - 1) / kRate_hz;
  const auto keys = static_cast<int64_t>(std::ceil(script.duration_s / kKeySpacing_s));
  for (int64_t k = 0; k <= keys; ++k) {
    PuppetScriptKey key;
    key.t_s = static_cast<double>(k) * kKeySpacing_s;
    int m = 0;
    for (const Mover& mover : movers) {
      const PuppetJointSpec& joint = spec.joints[static_cast<size_t>(SpecJoint(spec, mover.joint))];
      if (mover.amplitude_deg.size() != joint.dofs.size()) Die("script DOF count");
      std::vector<double> angles;
      for (size_t d = 0; d < joint.dofs.size(); ++d) {
        const double period_s = 3.0 + 0.7 * static_cast<double>(m) + 1.3 * static_cast<double>(d);
        const double phase = 0.9 * static_cast<double>(m) + 0.4 * static_cast<double>(d);
        angles.push_back((mover.center_deg[d] +
                          mover.amplitude_deg[d] *
                              std::sin(2.0 * std::numbers::pi * key.t_s / period_s + phase)) *
                         kDeg);
      }
      key.angles_rad[mover.joint] = std::move(angles);
      ++m;
    }
    script.keys.push_back(std::move(key));
  }
  for (double t = 1.0; t < script.duration_s; t += 2.0) script.capture_presses_s.push_back(t);
  return script;
}

HidRecordedDevice Record(const PuppetSpec& spec, int64_t frames) {
  Result<HidRecording> recording = RecordVirtualPuppet(spec, MovingScript(spec, frames));
  if (!recording) Die("RecordVirtualPuppet: " + recording.error().ToString());
  if (recording->devices.size() != 1) Die("the recording does not hold one device");
  return std::move(recording->devices.front());
}

// A neutral offset of -10..+10 degrees per DOF, every third sign -1, and
// unwrap on for every other full-turn DOF.
PuppetCalibration BenchCalibration(const PuppetSpec& spec) {
  PuppetCalibration c;
  c.vendor_id = spec.vendor_id;
  c.product_id = spec.product_id;
  c.serial = spec.serial;
  c.name = spec.product;
  size_t i = 0;
  for (const PuppetJointSpec& joint : spec.joints) {
    for (size_t d = 0; d < joint.dofs.size(); ++d, ++i) {
      const PuppetDofSpec& dof = joint.dofs[d];
      DofCalibration cal;
      cal.joint = joint.name;
      cal.dof = static_cast<int>(d) + 1;
      cal.axis = dof.axis;
      cal.sign = i % 3 == 2 ? -1 : 1;
      cal.neutral_rad = (static_cast<double>((i * 37) % 41) - 20.0) * 0.5 * kDeg;
      cal.min_rad = dof.min_deg * kDeg;
      cal.max_rad = dof.max_deg * kDeg;
      cal.unwrap = dof.max_deg - dof.min_deg == 360 && i % 2 == 0;
      c.dofs.push_back(std::move(cal));
    }
  }
  return c;
}

// One frame's reports in the recording: [first, first + count).
struct FrameSpan {
  size_t first = 0;
  size_t count = 0;
  double t_s = 0.0;  // recorded time
};

// What every pass shares. Not moved once pipelines exist (PuppetMapper
// keeps a pointer to `skeleton`).
struct Setup {
  Skeleton skeleton;
  PuppetSpec spec;
  PuppetCalibration calibration;
  HidRecordedDevice device;         // the pipeline recording
  size_t directory_reports = 0;     // the recording's first reports
  std::vector<FrameSpan> frames;
  size_t reports_per_frame = 0;
  std::vector<size_t> part_bytes;   // each pose report's size, report ID included
  size_t dofs = 0;
  int unwrapped_dofs = 0, negative_signs = 0;
};

// ---------------------------------------------------------------------------
// The pipeline

struct Pipeline {
  HidFrameDecoder decoder;
  Calibrator calibrator;
  DofFilterBank filter;
  PuppetMapper mapper;
  PuppetFrame frame;
  Pose pose;
  std::vector<Transform> models;
};

// A decoder that has read the recording's joint directory.
HidFrameDecoder DirectoryReadDecoder(const Setup& s) {
  Result<HidFrameDecoder> decoder = HidFrameDecoder::Create(s.device.report_descriptor, nullptr);
  if (!decoder) Die("HidFrameDecoder::Create: " + decoder.error().ToString());
  for (size_t r = 0; r < s.directory_reports; ++r) {
    if (auto fed = decoder->Feed(s.device.reports[r].bytes); !fed) {
      Die("directory report: " + fed.error().ToString());
    }
  }
  if (!decoder->directory_complete()) Die("the recording's directory is incomplete");
  return std::move(decoder).value();
}

// A fresh pipeline (untimed): decoder with the directory read, calibration
// bound, filters empty, mapper bound.
std::unique_ptr<Pipeline> MakePipeline(const Setup& s) {
  HidFrameDecoder decoder = DirectoryReadDecoder(s);
  Result<Calibrator> calibrator = Calibrator::Bind(s.calibration, decoder.layout(), "bench");
  if (!calibrator) Die("Calibrator::Bind: " + calibrator.error().ToString());
  Result<PuppetMapper> mapper = PuppetMapper::Create(s.skeleton, decoder.layout());
  if (!mapper) Die("PuppetMapper::Create: " + mapper.error().ToString());
  return std::make_unique<Pipeline>(Pipeline{
      std::move(decoder), std::move(calibrator).value(), DofFilterBank(OneEuroParams{}),
      std::move(mapper).value(), PuppetFrame{}, Pose::Rest(s.skeleton),
      std::vector<Transform>(static_cast<size_t>(s.skeleton.num_joints()))});
}

constexpr size_t kStages = 5;
constexpr std::array<const char*, kStages> kStageNames = {"decode", "calibrate", "filter",
                                                          "map", "FK"};
constexpr std::array<const char*, kStages> kStageWhat = {
    "HidFrameDecoder::Feed, every report of the frame (and the frame it returns)",
    "Calibrator::Apply, every DOF",
    "DofFilterBank::Apply, One Euro per DOF, default parameters",
    "PuppetMapper::Apply, angles to local rotations",
    "LocalToModel, every joint",
};

// One frame through the whole pipeline; false when a stage failed.
// `mark(stage)` runs after each stage (the stage pass reads the clock
// there; the frame pass does nothing).
template <typename Mark>
bool RunFrame(Pipeline& p, const Setup& s, const FrameSpan& f, Mark&& mark) {
  bool complete = false;
  for (size_t r = f.first; r < f.first + f.count; ++r) {
    Result<std::optional<PuppetFrame>> out = p.decoder.Feed(s.device.reports[r].bytes);
    if (!out) return false;
    if (out->has_value()) {
      p.frame = std::move(**out);
      complete = true;
    }
  }
  mark(0);
  if (!complete) return false;
  p.calibrator.Apply(p.frame.dof_angles_rad);
  mark(1);
  p.filter.Apply(f.t_s, p.frame.dof_angles_rad);
  mark(2);
  if (!p.mapper.Apply(p.frame, &p.pose)) return false;
  mark(3);
  const bool ok = LocalToModel(s.skeleton, p.pose, p.models);
  mark(4);
  return ok;
}

void NoMark(size_t) {}

// Checks a pass's decoder counters: every frame decoded, nothing dropped.
void CheckDecoderStats(const Pipeline& p, const Setup& s) {
  const PuppetDecoderStats& st = p.decoder.stats();
  if (st.frames != s.frames.size() || st.malformed_reports != 0 || st.out_of_range != 0 ||
      st.unknown_reports != 0 || st.incomplete_frames != 0 || st.stale_reports != 0 ||
      st.duplicate_reports != 0 || st.counter_jumps != 0) {
    Die("the decoder did not decode the recording cleanly (" + std::to_string(st.frames) + " of " +
        std::to_string(s.frames.size()) + " frames)");
  }
}

struct Summary {
  double median_s = 0.0, p99_s = 0.0, max_s = 0.0;
};

Summary Summarize3(std::vector<double> times_s) {
  Summary out;
  if (times_s.empty()) return out;
  std::sort(times_s.begin(), times_s.end());
  out.median_s = Percentile(times_s, 50.0);
  out.p99_s = Percentile(times_s, 99.0);
  out.max_s = times_s.back();
  return out;
}

struct PipelineResult {
  Summary frame;                        // whole frames
  std::array<Summary, kStages> stages;  // each stage alone
  double checksum = 0.0;
};

PipelineResult MeasurePipeline(const Setup& s, int repeats) {
  const size_t n = s.frames.size();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> frame_s(n, inf);
  std::array<std::vector<double>, kStages> stage_s;
  for (auto& v : stage_s) v.assign(n, inf);
  PipelineResult result;
  // Whole frames: the clock read before and after each.
  for (int pass = 0; pass < repeats; ++pass) {
    std::unique_ptr<Pipeline> p = MakePipeline(s);
    for (size_t i = 0; i < n; ++i) {
      const Steady::time_point t0 = Steady::now();
      const bool ok = RunFrame(*p, s, s.frames[i], NoMark);
      const Steady::time_point t1 = Steady::now();
      if (!ok) Die("frame " + std::to_string(i) + " failed in the pipeline");
      frame_s[i] = std::min(frame_s[i], Seconds(t1 - t0));
      result.checksum += p->models.back().translation_m.x();
    }
    CheckDecoderStats(*p, s);
  }
  // Each stage alone: the clock read between the stages too.
  for (int pass = 0; pass < repeats; ++pass) {
    std::unique_ptr<Pipeline> p = MakePipeline(s);
    std::array<Steady::time_point, kStages + 1> marks;
    for (size_t i = 0; i < n; ++i) {
      marks[0] = Steady::now();
      const bool ok = RunFrame(*p, s, s.frames[i], [&marks](size_t stage) {
        marks[stage + 1] = Steady::now();
      });
      if (!ok) Die("frame " + std::to_string(i) + " failed in the stage pass");
      for (size_t k = 0; k < kStages; ++k) {
        stage_s[k][i] = std::min(stage_s[k][i], Seconds(marks[k + 1] - marks[k]));
      }
      result.checksum += p->models.back().translation_m.x();
    }
    CheckDecoderStats(*p, s);
  }
  if (!std::isfinite(result.checksum)) Die("the pipeline produced a non-finite joint position");
  result.frame = Summarize3(std::move(frame_s));
  for (size_t k = 0; k < kStages; ++k) result.stages[k] = Summarize3(std::move(stage_s[k]));
  return result;
}

// The median of two back-to-back steady_clock reads: what every timed
// item above includes once.
double ClockOverheadSeconds() {
  std::vector<double> d(100000);
  for (double& v : d) {
    const Steady::time_point t0 = Steady::now();
    const Steady::time_point t1 = Steady::now();
    v = Seconds(t1 - t0);
  }
  return Summarize3(std::move(d)).median_s;
}

// ---------------------------------------------------------------------------
// Replay

// Reads steady_clock; never sleeps, and counts the times it was asked to.
class NoSleepClock final : public pb::Clock {
 public:
  double NowS() override { return Seconds(Steady::now().time_since_epoch()); }
  void SleepUntilS(double) override { ++sleep_calls; }
  int64_t sleep_calls = 0;
};

struct ReplayPass {
  double wall_s = 0.0, cpu_s = 0.0;
  uint64_t reports = 0, frames = 0;
  int64_t sleep_calls = 0;
  double checksum = 0.0;
};

// Replays `device` (a copy, made before the clock starts) to its end.
ReplayPass Replay(const HidRecordedDevice& device) {
  HidRecording recording;
  recording.devices.push_back(device);
  NoSleepClock clock;
  ReplayOptions options;
  options.fast = true;
  Result<std::unique_ptr<HidReplayDevice>> replay =
      HidReplayDevice::Create(std::move(recording), "replay:pb_puppet_bench", clock, options);
  if (!replay) Die("HidReplayDevice::Create: " + replay.error().ToString());
  HidReplayDevice& dev = **replay;
  ReplayPass pass;
  const double cpu0 = ThreadCpuSeconds();
  const Steady::time_point t0 = Steady::now();
  for (;;) {
    Result<std::optional<DeviceEvent>> event = dev.Next(std::chrono::microseconds(0));
    if (!event) Die("replay: " + event.error().ToString());
    if (!event->has_value()) continue;
    const DeviceEvent& e = **event;
    if (const auto* frame = std::get_if<JointFrame>(&e)) {
      ++pass.frames;
      pass.checksum += frame->frame.dof_angles_rad.front();
    } else if (std::holds_alternative<EndOfStream>(e)) {
      break;
    } else {
      Die("replay: the device was lost");
    }
  }
  const Steady::time_point t1 = Steady::now();
  pass.cpu_s = ThreadCpuSeconds() - cpu0;
  pass.wall_s = Seconds(t1 - t0);
  pass.reports = dev.stats().decoder.reports;
  pass.sleep_calls = clock.sleep_calls;
  return pass;
}

struct ReplayResult {
  ReplayPass fastest, slowest;
  uint64_t recorded_reports = 0;
  int passes = 0;
};

ReplayResult MeasureReplay(const HidRecordedDevice& device, size_t expected_frames, int repeats) {
  ReplayResult r;
  r.recorded_reports = device.reports.size();
  r.passes = repeats;
  for (int pass = 0; pass < repeats; ++pass) {
    const ReplayPass p = Replay(device);
    if (p.reports != device.reports.size() || p.frames != expected_frames) {
      Die("replay: " + std::to_string(p.frames) + " frames from " + std::to_string(p.reports) +
          " reports, expected " + std::to_string(expected_frames) + " from " +
          std::to_string(device.reports.size()));
    }
    if (pass == 0 || p.wall_s < r.fastest.wall_s) r.fastest = p;
    if (pass == 0 || p.wall_s > r.slowest.wall_s) r.slowest = p;
  }
  return r;
}

// ---------------------------------------------------------------------------
// Inputs of the single-stage Google Benchmark cases

// The first frames of the recording after each stage, for the cases that
// run one stage on its own input.
struct StageInputs {
  std::vector<std::vector<double>> raw;         // decoded
  std::vector<std::vector<double>> calibrated;  // calibrated
  std::vector<PuppetFrame> filtered;            // filtered: the mapper's input
  std::vector<Pose> poses;                      // mapped: FK's input
  std::vector<double> t_s;
};

StageInputs CollectStageInputs(const Setup& s, size_t count) {
  StageInputs in;
  std::unique_ptr<Pipeline> p = MakePipeline(s);
  count = std::min(count, s.frames.size());
  size_t stage_seen = 0;
  for (size_t i = 0; i < count; ++i) {
    const bool ok = RunFrame(*p, s, s.frames[i], [&](size_t stage) {
      stage_seen = stage;
      if (stage == 0) in.raw.push_back(p->frame.dof_angles_rad);
      if (stage == 1) in.calibrated.push_back(p->frame.dof_angles_rad);
      if (stage == 2) in.filtered.push_back(p->frame);
      if (stage == 3) in.poses.push_back(p->pose);
    });
    if (!ok || stage_seen != kStages - 1) Die("collecting the stage inputs failed");
    in.t_s.push_back(s.frames[i].t_s);
  }
  return in;
}

// ---------------------------------------------------------------------------
// Google Benchmark

void RegisterBenchmarks(const Setup& s, const StageInputs& in) {
  const auto reports_per_frame = static_cast<int64_t>(s.reports_per_frame);
  benchmark::RegisterBenchmark("BM_PuppetFrame_Pipeline", [&s, reports_per_frame](
                                                              benchmark::State& state) {
    std::unique_ptr<Pipeline> p = MakePipeline(s);
    size_t i = 0;
    for (auto _ : state) {
      if (i == s.frames.size()) {
        state.PauseTiming();
        p = MakePipeline(s);
        i = 0;
        state.ResumeTiming();
      }
      if (!RunFrame(*p, s, s.frames[i], NoMark)) Die("BM_PuppetFrame_Pipeline: a frame failed");
      benchmark::DoNotOptimize(p->models.data());
      ++i;
    }
    state.SetItemsProcessed(state.iterations() * reports_per_frame);  // reports/s
  })->Unit(benchmark::kMicrosecond);

  benchmark::RegisterBenchmark("BM_PuppetStage_Decode", [&s](benchmark::State& state) {
    std::optional<HidFrameDecoder> decoder(DirectoryReadDecoder(s));
    size_t i = 0;
    for (auto _ : state) {
      if (i == s.frames.size()) {
        state.PauseTiming();
        decoder.emplace(DirectoryReadDecoder(s));
        i = 0;
        state.ResumeTiming();
      }
      const FrameSpan& f = s.frames[i];
      for (size_t r = f.first; r < f.first + f.count; ++r) {
        auto out = decoder->Feed(s.device.reports[r].bytes);
        if (!out) Die("BM_PuppetStage_Decode: " + out.error().ToString());
        benchmark::DoNotOptimize(out);
      }
      ++i;
    }
  })->Unit(benchmark::kNanosecond);

  benchmark::RegisterBenchmark("BM_PuppetStage_Calibrate", [&s, &in](benchmark::State& state) {
    Calibrator calibrator = MakePipeline(s)->calibrator;
    std::vector<double> angles(s.dofs);
    size_t i = 0;
    for (auto _ : state) {
      if (i == in.raw.size()) {
        calibrator.Reset();
        i = 0;
      }
      std::copy(in.raw[i].begin(), in.raw[i].end(), angles.begin());
      calibrator.Apply(angles);
      benchmark::DoNotOptimize(angles.data());
      ++i;
    }
  })->Unit(benchmark::kNanosecond);

  benchmark::RegisterBenchmark("BM_PuppetStage_Filter", [&s, &in](benchmark::State& state) {
    DofFilterBank filter{OneEuroParams{}};
    std::vector<double> angles(s.dofs);
    const double lap_s = static_cast<double>(in.calibrated.size()) / kRate_hz;
    double lap_start_s = 0.0;
    size_t i = 0;
    for (auto _ : state) {
      if (i == in.calibrated.size()) {
        lap_start_s += lap_s;  // time goes on: the filter never restarts
        i = 0;
      }
      std::copy(in.calibrated[i].begin(), in.calibrated[i].end(), angles.begin());
      filter.Apply(lap_start_s + in.t_s[i], angles);
      benchmark::DoNotOptimize(angles.data());
      ++i;
    }
  })->Unit(benchmark::kNanosecond);

  benchmark::RegisterBenchmark("BM_PuppetStage_Map", [&s, &in](benchmark::State& state) {
    std::unique_ptr<Pipeline> p = MakePipeline(s);
    size_t i = 0;
    for (auto _ : state) {
      if (i == in.filtered.size()) i = 0;
      if (!p->mapper.Apply(in.filtered[i], &p->pose)) Die("BM_PuppetStage_Map failed");
      benchmark::DoNotOptimize(p->pose.local_rotations.data());
      ++i;
    }
  })->Unit(benchmark::kNanosecond);

  benchmark::RegisterBenchmark("BM_PuppetStage_Fk", [&s, &in](benchmark::State& state) {
    std::vector<Transform> models(static_cast<size_t>(s.skeleton.num_joints()));
    size_t i = 0;
    for (auto _ : state) {
      if (i == in.poses.size()) i = 0;
      if (!LocalToModel(s.skeleton, in.poses[i], models)) Die("BM_PuppetStage_Fk failed");
      benchmark::DoNotOptimize(models.data());
      ++i;
    }
  })->Unit(benchmark::kNanosecond);

  // Replays the pipeline recording; making the device (and its copy of the
  // recording) is not timed.
  benchmark::RegisterBenchmark("BM_PuppetReplay_Fast", [&s](benchmark::State& state) {
    int64_t reports = 0, frames = 0;
    for (auto _ : state) {
      state.PauseTiming();
      HidRecording recording;
      recording.devices.push_back(s.device);
      NoSleepClock clock;
      ReplayOptions options;
      options.fast = true;
      auto replay = HidReplayDevice::Create(std::move(recording), "replay:gbench", clock, options);
      if (!replay) Die("HidReplayDevice::Create: " + replay.error().ToString());
      state.ResumeTiming();
      for (;;) {
        auto event = (*replay)->Next(std::chrono::microseconds(0));
        if (!event) Die("BM_PuppetReplay_Fast: " + event.error().ToString());
        if (!event->has_value()) continue;
        if (std::holds_alternative<JointFrame>(**event)) {
          ++frames;
        } else {
          break;
        }
      }
      state.PauseTiming();
      reports += static_cast<int64_t>((*replay)->stats().decoder.reports);
      replay->reset();  // the device is freed untimed
      state.ResumeTiming();
    }
    state.SetItemsProcessed(reports);  // reports/s
    state.counters["frames_per_second"] =
        benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  })->Unit(benchmark::kMillisecond);
}

// ---------------------------------------------------------------------------
// Report

struct Report {
  std::string cpu, load_before, load_after;
  int repeats = 1;
  double clock_overhead_s = 0.0;
  PipelineResult pipeline;
  ReplayResult replay;
  uint64_t replay_frames = 0;
  std::map<std::string, GbenchTimes> gbench;
};

std::string GbenchCell(const Report& r, const std::string& name, double scale, int digits) {
  const auto it = r.gbench.find(name);
  if (it == r.gbench.end()) return "—";
  return Fixed(it->second.real_ns * scale, digits) + " / " + Fixed(it->second.cpu_ns * scale, digits);
}

void WriteMarkdown(const Report& r, const Setup& s, std::ostream& out) {
  const auto verdict = [](bool met) { return met ? "met" : "**NOT met**"; };
  const double rpf = static_cast<double>(s.reports_per_frame);
  std::string part_bytes;
  for (size_t i = 0; i < s.part_bytes.size(); ++i) {
    part_bytes += (i == 0 ? "" : i + 1 == s.part_bytes.size() ? " and " : ", ") +
                  std::to_string(s.part_bytes[i]);
  }
  out << "Machine: " << r.cpu << ", " << std::thread::hardware_concurrency()
      << " hardware threads (nproc); load average (1 / 5 / 15 min) " << r.load_before
      << " before and " << r.load_after << " after the run. Build: " PB_BENCH_BUILD_INFO ".\n\n";

  out << "### Puppet input: a " << kJoints << "-joint, " << s.dofs << "-DOF puppet, "
      << WithThousands(s.frames.size()) << " frames from report to model-space joints\n\n"
      << "Puppet: the default puppet's 13 ball joints (3 full-turn DOFs, -180..180°) and 4 hinges, "
         "plus hinges for l_midtarsal, r_midtarsal and skull_tip, "
      << kBitsPerDof << " bits per DOF: " << s.reports_per_frame << " pose reports per frame, of "
      << part_bytes << " bytes with the report ID (a report holds at most "
      << puppet::kReportPayloadBytes << " payload bytes). Skeleton: the default humanoid plus those three "
         "joints. Recording: the virtual puppet moving ten joints at "
      << Fixed(kRate_hz, 0) << " frames/s (the 16-bit frame counter wraps every 65,536 frames). "
      << "Calibration: every DOF, neutral offsets -10..+10°, "
      << s.negative_signs << " signs -1, unwrap on " << s.unwrapped_dofs
      << " full-turn DOFs. Filter: One Euro per DOF, default parameters. "
      << "Times: each frame timed alone with steady_clock (all its reports through "
         "HidFrameDecoder::Feed, then Calibrator::Apply, DofFilterBank::Apply, "
         "PuppetMapper::Apply, LocalToModel), "
      << r.repeats << " passes with a fresh pipeline each, a frame's fastest pass counts; "
         "nearest-rank percentiles. Every timed item includes one steady_clock read pair, "
      << Fixed(r.clock_overhead_s * 1e9, 0) << " ns at the median.\n\n";

  const Summary& f = r.pipeline.frame;
  out << "| | p50 (µs) | p99 (µs) | max (µs) | Google Benchmark mean, real / CPU (µs) |\n"
      << "|---|---:|---:|---:|---:|\n"
      << "| per frame (" << s.reports_per_frame
      << " reports; decode, calibrate, filter, map, FK) | " << Fixed(f.median_s * 1e6, 3)
      << " | " << Fixed(f.p99_s * 1e6, 3) << " | " << Fixed(f.max_s * 1e6, 3) << " | "
      << GbenchCell(r, "BM_PuppetFrame_Pipeline", 1e-3, 3) << " |\n"
      << "| per report (derived: per frame ÷ " << s.reports_per_frame << " reports per frame) | "
      << Fixed(f.median_s / rpf * 1e6, 3) << " | " << Fixed(f.p99_s / rpf * 1e6, 3) << " | "
      << Fixed(f.max_s / rpf * 1e6, 3) << " | "
      << GbenchCell(r, "BM_PuppetFrame_Pipeline", 1e-3 / rpf, 3) << " |\n\n";

  out << "Each stage alone (a separate set of " << r.repeats
      << " passes that also reads the clock between the stages; a frame's fastest pass counts):\n\n"
      << "| stage | what | median (µs) | p99 (µs) | share of the summed medians | "
         "Google Benchmark mean, real / CPU (µs) |\n"
      << "|---|---|---:|---:|---:|---:|\n";
  double summed = 0.0;
  for (const Summary& st : r.pipeline.stages) summed += st.median_s;
  const std::array<const char*, kStages> gbench_names = {
      "BM_PuppetStage_Decode", "BM_PuppetStage_Calibrate", "BM_PuppetStage_Filter",
      "BM_PuppetStage_Map", "BM_PuppetStage_Fk"};
  for (size_t k = 0; k < kStages; ++k) {
    const Summary& st = r.pipeline.stages[k];
    out << "| " << kStageNames[k] << " | " << kStageWhat[k] << " | "
        << Fixed(st.median_s * 1e6, 3) << " | " << Fixed(st.p99_s * 1e6, 3) << " | "
        << (summed > 0.0 ? Fixed(100.0 * st.median_s / summed, 0) + " %" : std::string("n/a"))
        << " | " << GbenchCell(r, gbench_names[k], 1e-3, 3) << " |\n";
  }
  out << "\nThe issue's FK stage is map + FK here (PuppetMapper::Apply, then LocalToModel). "
         "The Google Benchmark stage cases run each stage on stored inputs (the first "
      << WithThousands(std::min<size_t>(s.frames.size(), 4096))
      << " frames after the previous stage); calibrate and filter include copying the "
      << s.dofs << " angles into the buffer they work in place on.\n";

  const ReplayPass& fast = r.replay.fastest;
  const double reports_per_s = static_cast<double>(fast.reports) / fast.wall_s;
  const double frames_per_s = static_cast<double>(fast.frames) / fast.wall_s;
  out << "\n### Replay: " << WithThousands(fast.reports)
      << " reports through HidReplayDevice, fast, one thread\n\n"
      << "A virtual-puppet recording of the same puppet (" << WithThousands(r.replay_frames)
      << " frames, " << s.reports_per_frame << " reports each, after " << s.directory_reports
      << " directory report" << (s.directory_reports == 1 ? "" : "s")
      << "), replayed with ReplayOptions::fast under a Clock that never sleeps (asked to "
      << fast.sleep_calls << " times), Next() until EndOfStream on the main thread. Timed with "
         "steady_clock (wall) and CLOCK_THREAD_CPUTIME_ID (CPU) around the Next() loop only; "
      << r.replay.passes << " passes with a new device each, the fastest (wall) shown; the "
         "slowest took " << Fixed(r.replay.slowest.wall_s, 3) << " s. Google Benchmark replays the "
      << WithThousands(s.device.reports.size()) << "-report pipeline recording.\n\n"
      << "| | reports | frames | wall (s) | reports/s | frames/s | reports/s by CPU time | "
         "Google Benchmark reports/s |\n"
      << "|---|---:|---:|---:|---:|---:|---:|---:|\n"
      << "| HidReplayDevice, fast | " << WithThousands(fast.reports) << " | "
      << WithThousands(fast.frames) << " | " << Fixed(fast.wall_s, 3) << " | " << Rate(reports_per_s)
      << " | " << Rate(frames_per_s) << " | "
      << Rate(static_cast<double>(fast.reports) / fast.cpu_s) << " | ";
  if (const auto it = r.gbench.find("BM_PuppetReplay_Fast");
      it != r.gbench.end() && it->second.items_per_s > 0.0) {
    out << Rate(it->second.items_per_s);
  } else {
    out << "—";
  }
  out << " |\n";

  const double p99_per_report_s = f.p99_s / rpf;
  out << "\nIssue targets:\n\n"
      << "- p99 per report ≤ 5 µs (decode + calibrate + filter + FK): "
      << Fixed(p99_per_report_s * 1e6, 3) << " µs, "
      << verdict(p99_per_report_s <= kTargetP99PerReport_s) << ".\n"
      << "- replay ≥ 1,000,000 reports/s on one core: " << Rate(reports_per_s) << " reports/s, "
      << verdict(reports_per_s >= kTargetReportsPerSecond) << ".\n";
}

int Main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);  // takes the --benchmark_* flags
  Options options;
  if (!ParseOptions(argc, argv, &options)) return 2;

  Report report;
  report.cpu = FirstLine("/proc/cpuinfo", "model name");
  report.load_before = LoadAverage();
  report.repeats = options.repeats;

  // 1.-2. The skeleton, the puppet, the pipeline recording, the calibration.
  Setup s{TwentyJointSkeleton(), TwentyJointPuppet(), {}, {}, 0, {}, 0, {}, 0, 0, 0};
  s.dofs = DofCount(s.spec);
  s.calibration = BenchCalibration(s.spec);
  for (const DofCalibration& d : s.calibration.dofs) {
    s.unwrapped_dofs += d.unwrap ? 1 : 0;
    s.negative_signs += d.sign < 0 ? 1 : 0;
  }
  std::cerr << "recording " << options.frames << " frames of the virtual puppet\n";
  s.device = Record(s.spec, options.frames);
  while (s.directory_reports < s.device.reports.size() &&
         s.device.reports[s.directory_reports].bytes.at(0) == puppet::kDirectoryReportId) {
    ++s.directory_reports;
  }
  for (size_t r = s.directory_reports; r < s.device.reports.size(); ++r) {
    const HidRecordedReport& report_r = s.device.reports[r];
    if (report_r.bytes.at(0) == puppet::kFirstPoseReportId) {
      s.frames.push_back({r, 0, static_cast<double>(report_r.time_us) * 1e-6});
    }
    if (s.frames.empty()) Die("the recording's first pose report is not part 1");
    ++s.frames.back().count;
  }
  const HidFrameDecoder layout_decoder = DirectoryReadDecoder(s);
  for (const PuppetPartLayout& part : layout_decoder.layout().parts) {
    s.part_bytes.push_back(part.wire_size);
  }
  s.reports_per_frame = s.part_bytes.size();
  if (s.frames.size() != static_cast<size_t>(options.frames)) {
    Die("the recording has " + std::to_string(s.frames.size()) + " frames, not " +
        std::to_string(options.frames));
  }
  for (const FrameSpan& f : s.frames) {
    if (f.count != s.reports_per_frame) Die("a frame with a missing or extra report");
  }
  std::cerr << s.dofs << " DOFs, " << s.reports_per_frame << " reports per frame, "
            << s.negative_signs << " signs -1, " << s.unwrapped_dofs << " DOFs unwrapped\n";

  // 3. The pipeline.
  report.clock_overhead_s = ClockOverheadSeconds();
  std::cerr << "timing " << s.frames.size() << " frames, " << options.repeats << " passes\n";
  report.pipeline = MeasurePipeline(s, options.repeats);

  // 4. Replay.
  const uint64_t wanted = static_cast<uint64_t>(options.replay_reports);
  const uint64_t after_directory =
      wanted > s.directory_reports ? wanted - s.directory_reports : 1;
  report.replay_frames = (after_directory + s.reports_per_frame - 1) / s.reports_per_frame;
  std::cerr << "recording " << report.replay_frames << " frames for the replay\n";
  {
    const HidRecordedDevice replay_device =
        Record(s.spec, static_cast<int64_t>(std::max<uint64_t>(report.replay_frames, 2)));
    report.replay_frames = (replay_device.reports.size() - s.directory_reports) / s.reports_per_frame;
    std::cerr << "replaying " << replay_device.reports.size() << " reports, " << options.repeats
              << " passes\n";
    report.replay = MeasureReplay(replay_device, report.replay_frames, options.repeats);
  }
  benchmark::DoNotOptimize(report.pipeline.checksum + report.replay.fastest.checksum);

  // 5. Google Benchmark, on the same objects.
  if (options.gbench) {
    const StageInputs inputs = CollectStageInputs(s, 4096);
    RegisterBenchmarks(s, inputs);
    RecordingReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    report.gbench = reporter.times;
  }
  benchmark::Shutdown();

  report.load_after = LoadAverage();
  return WriteMarkdownTo(options.markdown, "pb_puppet_bench",
                         [&](std::ostream& out) { WriteMarkdown(report, s, out); });
}

}  // namespace
}  // namespace pb::bench

int main(int argc, char** argv) { return pb::bench::Main(argc, argv); }
