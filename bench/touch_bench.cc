// bench/touch_bench.cc: the multitouch input path, per touch frame: evdev
// events -> MtFrameAssembler -> TouchGestureMapper::Update ->
// ApplyPoseCommand (IK) -> pose, on the default humanoid with the default
// gesture config (DefaultTouchGestureConfig, examples/touch-gestures.json).
//
//   pb_touch_bench [--frames=N] [--repeats=R] [--markdown=FILE] [--no-gbench]
//                  [--benchmark_...]
// (small counts, e.g. --frames=2000 --repeats=1 --no-gbench, for a smoke
// run under ASan.)
//
// 1. A synthetic protocol-B touchscreen: 345 x 194 mm (a 15.6" 16:9 panel)
//    at 20 units/mm, 10 slots, INPUT_PROP_DIRECT. The figure: the default
//    humanoid with both forearms forward, framed by GestureCamera on that
//    screen (as `posebridge replay --gestures` frames it).
// 2. A scripted, deterministic two-handed session of N frames (default
//    36,000: 150 s) at 240 frames/s, written here as protocol-B events (only
//    changed values, ABS_MT_SLOT when the slot changes, BTN_TOUCH and
//    BTN_TOOL_*): one finger drags the right hand along a Lissajous figure
//    for the whole session; the left hand meanwhile goes through 1.5 s
//    phases, each begun by touching down on the hand where it is and ended
//    by lifting: a drag along a circle, a pinch (a second finger spreads to
//    1.35x and in to 0.65x its distance: the hand moves in depth) and a
//    two-finger wrist roll (the second finger turns +-45 degrees about the
//    first). So every frame carries IK targets, and most change. The
//    session is generated closed-loop: a generator pipeline runs every
//    frame, so each touch-down lands on the hand where it then is.
// 3. Checks, in the generator pass (untimed): the gestures are the
//    intended ones (a drag of each hand, every pinch and roll recognised,
//    no camera or elbow gesture); every frame asks for IK; every effector
//    ends within 1 mm of its target and every asked orientation within 1
//    degree (by FK here, not the solver's word); both hands travel. Any
//    miss aborts: the bench cannot time a no-op.
// 4. Per frame, timed with steady_clock around all of it: every event of
//    the frame through MtFrameAssembler::Feed, TouchGestureMapper::Update,
//    ApplyPoseCommand (the analytic arm solver for both arms), the pose
//    taken over. R passes (default 3), each with a fresh pipeline; a
//    frame's fastest pass counts; each pass must end in the generator's
//    pose. R more passes read the clock between the stages as well. R
//    passes more run the whole session without per-frame clock reads, for
//    frames/s (wall and thread CPU time).
// 5. Runs the same frames as a Google Benchmark benchmark (unless
//    --no-gbench), and writes the Markdown tables to FILE (or stdout).
#include <benchmark/benchmark.h>
#include <linux/input.h>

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
#include "core/kinematics/ik_solver.h"
#include "core/skeleton/default_humanoid.h"
#include "devices/touch_gestures.h"
#include "protocols/evdev/evdev_device.h"
#include "protocols/evdev/mt_frame_assembler.h"

namespace pb::bench {
namespace {

using Steady = std::chrono::steady_clock;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kRate_hz = 240.0;
constexpr double kScreenWidth_mm = 345.0;
constexpr double kScreenHeight_mm = 194.0;
constexpr int32_t kUnitsPerMm = 20;
constexpr int kSlots = 10;
// The left hand's phases: drag, pinch, roll, each this long (1.5 s).
constexpr int64_t kPhaseFrames = 360;
constexpr int64_t kSecondFingerDelay = 12;  // frames after the first (50 ms)
// The checks of step 3.
constexpr double kMaxTargetError_m = 1e-3;
constexpr double kMaxOrientationError_rad = 1.0 * kDeg;
constexpr double kMinTravel_m = 0.05;
// The target, and the frame time of a 240 Hz screen.
constexpr double kTargetP99PerFrame_s = 20e-6;
constexpr double kFrameBudget_s = 1.0 / kRate_hz;

double Seconds(Steady::duration d) { return std::chrono::duration<double>(d).count(); }

[[noreturn]] void Die(const std::string& what) {
  std::cerr << "pb_touch_bench: " << what << "\n";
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
  int64_t frames = 36000;  // touch frames (150 s at 240 Hz)
  int repeats = 3;         // passes (the fastest counts)
  std::string markdown;    // empty: stdout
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
      if (options->frames < kPhaseFrames) {
        std::cerr << "pb_touch_bench: --frames needs a count of at least " << kPhaseFrames
                  << " (one phase of the left hand)\n";
        return false;
      }
    } else if (auto r = value("--repeats")) {
      options->repeats = std::atoi(r->c_str());
      if (options->repeats < 1) {
        std::cerr << "pb_touch_bench: --repeats needs a positive count\n";
        return false;
      }
    } else if (auto m = value("--markdown")) {
      options->markdown = *m;
    } else if (arg == "--no-gbench") {
      options->gbench = false;
    } else {
      std::cerr << "pb_touch_bench: unknown argument '" << arg << "'\n";
      return false;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// The screen, the figure and the session

EvdevDeviceInfo SyntheticTouchscreen() {
  EvdevDeviceInfo d;
  d.name = "pb_touch_bench synthetic touchscreen";
  d.bus = BUS_VIRTUAL;
  d.properties = {1u << INPUT_PROP_DIRECT};
  const auto x_max = static_cast<int32_t>(std::lround(kScreenWidth_mm * kUnitsPerMm));
  const auto y_max = static_cast<int32_t>(std::lround(kScreenHeight_mm * kUnitsPerMm));
  d.abs[ABS_MT_SLOT] = EvdevAbsInfo{0, 0, kSlots - 1, 0, 0, 0};
  d.abs[ABS_MT_TRACKING_ID] = EvdevAbsInfo{0, 0, 65535, 0, 0, 0};
  d.abs[ABS_MT_POSITION_X] = EvdevAbsInfo{0, 0, x_max, 0, 0, kUnitsPerMm};
  d.abs[ABS_MT_POSITION_Y] = EvdevAbsInfo{0, 0, y_max, 0, 0, kUnitsPerMm};
  return d;
}

// Both forearms forward and a little in, elbows bent (the pose of
// tests/devices/touch_gestures_test.cc): hands and elbows on show from the
// front, with room to move every way.
Pose ForearmsForward(const Skeleton& skeleton) {
  Pose pose = Pose::Rest(skeleton);
  std::vector<Transform> models(static_cast<size_t>(skeleton.num_joints()));
  if (!LocalToModel(skeleton, pose, models)) Die("LocalToModel of the rest pose failed");
  const auto at = [&](std::string_view joint) {
    const auto j = skeleton.FindJoint(joint);
    if (!j) Die("the default humanoid has no " + std::string(joint));
    return models[static_cast<size_t>(*j)].translation_m;
  };
  PoseCommand start;
  IkTarget l, r;
  l.chain = "l_arm";
  l.position_m = at("l_shoulder") + Vec3(0.02, -0.26, 0.30);
  r.chain = "r_arm";
  r.position_m = at("r_shoulder") + Vec3(-0.02, -0.26, 0.30);
  start.ik_targets = {l, r};
  Result<AppliedCommand> applied = ApplyPoseCommand(skeleton, pose, start, nullptr);
  if (!applied || !applied->reached) Die("the start pose is not reachable");
  return std::move(applied->pose);
}

// A finger on the screen, mm (y down).
struct Finger {
  double x_mm = 0.0, y_mm = 0.0;
};

// The fingers down in one frame, by slot: 0 the left hand's first finger,
// 1 the right hand's finger, 2 the left hand's second finger.
using FrameFingers = std::array<std::optional<Finger>, 3>;

enum class LeftPhase { kDrag, kPinch, kRoll };
constexpr std::array<const char*, 3> kPhaseNames = {"drag", "pinch", "roll"};

LeftPhase PhaseOf(int64_t frame) {
  return static_cast<LeftPhase>((frame / kPhaseFrames) % 3);
}

// Where the fingers are in `frame`. `left0` and `right0` are the hands'
// screen points when their fingers came down (the anchors).
FrameFingers Fingers(int64_t frame, const Finger& left0, const Finger& right0) {
  FrameFingers f;
  // The right hand: a Lissajous figure (1:2) through its anchor, period 3 s.
  const double tr = 2.0 * kPi * static_cast<double>(frame) / (3.0 * kRate_hz);
  f[1] = Finger{right0.x_mm - 9.0 * std::sin(tr), right0.y_mm + 6.0 * std::sin(2.0 * tr)};
  // The left hand: down on frame 0 of its phase, lifted on the last.
  const int64_t j = frame % kPhaseFrames;
  if (j == kPhaseFrames - 1) return f;
  const double s = static_cast<double>(j) / static_cast<double>(kPhaseFrames - 2);  // 0..1
  const double u = std::clamp(static_cast<double>(j - kSecondFingerDelay) /
                                  static_cast<double>(kPhaseFrames - 2 - kSecondFingerDelay),
                              0.0, 1.0);  // the second finger's 0..1
  switch (PhaseOf(frame)) {
    case LeftPhase::kDrag:
      // A circle of 9 mm radius that starts and ends on the anchor.
      f[0] = Finger{left0.x_mm + 9.0 * (1.0 - std::cos(2.0 * kPi * s)),
                    left0.y_mm - 9.0 * std::sin(2.0 * kPi * s)};
      break;
    case LeftPhase::kPinch: {
      // The first finger sways a little; the second, right of it and a
      // little down, spreads to 1.35x and closes to 0.65x its distance.
      f[0] = Finger{left0.x_mm, left0.y_mm + 2.0 * std::sin(2.0 * kPi * s)};
      if (j >= kSecondFingerDelay) {
        const double k = 1.0 + 0.35 * std::sin(2.0 * kPi * u);
        f[2] = Finger{f[0]->x_mm + 30.0 * k, f[0]->y_mm + 10.0 * k};
      }
      break;
    }
    case LeftPhase::kRoll: {
      // The second finger, 32 mm away, turns +-45 degrees about the first.
      f[0] = Finger{left0.x_mm - 2.0 * std::sin(2.0 * kPi * s), left0.y_mm};
      if (j >= kSecondFingerDelay) {
        const double a = -20.0 * kDeg + 45.0 * kDeg * std::sin(2.0 * kPi * u);
        f[2] = Finger{f[0]->x_mm + 32.0 * std::cos(a), f[0]->y_mm - 32.0 * std::sin(a)};
      }
      break;
    }
  }
  return f;
}

// Writes one frame as protocol-B events: only what changed, ABS_MT_SLOT
// before a slot's events when the slot changes, BTN_TOUCH and BTN_TOOL_*
// when the number of fingers does, then SYN_REPORT.
class ProtocolBWriter {
 public:
  explicit ProtocolBWriter(const EvdevDeviceInfo& device)
      : x_max_(device.abs.at(ABS_MT_POSITION_X).maximum),
        y_max_(device.abs.at(ABS_MT_POSITION_Y).maximum) {}

  void Frame(int64_t time_us, const FrameFingers& fingers, std::vector<EvdevEvent>* out) {
    auto emit = [&](uint16_t type, uint16_t code, int32_t value) {
      out->push_back(EvdevEvent{time_us, type, code, value});
    };
    int down = 0;
    for (size_t s = 0; s < fingers.size(); ++s) {
      Slot& slot = slots_[s];
      const auto pick_slot = [&] {
        if (current_ != static_cast<int>(s)) {
          current_ = static_cast<int>(s);
          emit(EV_ABS, ABS_MT_SLOT, current_);
        }
      };
      if (!fingers[s]) {
        if (slot.tracking_id >= 0) {
          pick_slot();
          emit(EV_ABS, ABS_MT_TRACKING_ID, -1);
          slot.tracking_id = -1;
        }
        continue;
      }
      ++down;
      const int32_t x = std::clamp(Units(fingers[s]->x_mm), 0, x_max_);
      const int32_t y = std::clamp(Units(fingers[s]->y_mm), 0, y_max_);
      if (slot.tracking_id < 0) {
        pick_slot();
        slot.tracking_id = next_tracking_id_;
        next_tracking_id_ = (next_tracking_id_ + 1) % 65536;
        emit(EV_ABS, ABS_MT_TRACKING_ID, slot.tracking_id);
        emit(EV_ABS, ABS_MT_POSITION_X, x);
        emit(EV_ABS, ABS_MT_POSITION_Y, y);
      } else {
        if (x != slot.x || y != slot.y) pick_slot();
        if (x != slot.x) emit(EV_ABS, ABS_MT_POSITION_X, x);
        if (y != slot.y) emit(EV_ABS, ABS_MT_POSITION_Y, y);
      }
      slot.x = x;
      slot.y = y;
    }
    if ((down > 0) != (down_ > 0)) emit(EV_KEY, BTN_TOUCH, down > 0 ? 1 : 0);
    if (down != down_) {
      if (down_ > 0) emit(EV_KEY, Tool(down_), 0);
      if (down > 0) emit(EV_KEY, Tool(down), 1);
      down_ = down;
    }
    emit(EV_SYN, SYN_REPORT, 0);
  }

 private:
  struct Slot {
    int32_t tracking_id = -1;
    int32_t x = 0, y = 0;
  };
  static int32_t Units(double mm) {
    return static_cast<int32_t>(std::lround(mm * kUnitsPerMm));
  }
  static uint16_t Tool(int fingers) {
    switch (fingers) {
      case 1: return BTN_TOOL_FINGER;
      case 2: return BTN_TOOL_DOUBLETAP;
      default: return BTN_TOOL_TRIPLETAP;
    }
  }

  int32_t x_max_, y_max_;
  std::array<Slot, 3> slots_{};
  int current_ = 0;  // the description's ABS_MT_SLOT value
  int32_t next_tracking_id_ = 100;
  int down_ = 0;
};

// One frame's events in the session: [first, first + count).
struct FrameSpan {
  size_t first = 0;
  size_t count = 0;
};

// What every pass shares. Not moved once pipelines exist (the mapper keeps
// a pointer to `skeleton`).
struct Setup {
  Skeleton skeleton;
  EvdevDeviceInfo device;
  TouchGestureConfig config;
  Pose start_pose;
  Camera camera;
  std::vector<EvdevEvent> events;
  std::vector<FrameSpan> frames;
  Pose end_pose;  // the generator's pose after the last frame
};

// What the generator pass saw and checked.
struct SessionFacts {
  std::map<std::string, int64_t> began;  // "hand_pinch l_wrist" -> gestures begun
  int64_t frames_two_targets = 0;        // frames that moved both arms
  int64_t frames_orientation = 0;        // frames with a wrist orientation asked for
  int64_t frames_changed = 0;            // frames whose pose differs from the one before
  double worst_error_m = 0.0;            // effector vs target, by FK
  double worst_orientation_rad = 0.0;    // wrist vs asked orientation, by FK
  double left_travel_m = 0.0, right_travel_m = 0.0;  // farthest from the start
  double widest_roll_rad = 0.0;          // the largest hand_rotate angle
  double deepest_pinch = 1.0, widest_pinch = 1.0;  // hand_pinch scale range
  std::array<int64_t, 3> phases{};       // left-hand phases begun, by LeftPhase
};

// ---------------------------------------------------------------------------
// The pipeline

struct Pipeline {
  MtFrameAssembler assembler;
  TouchGestureMapper mapper;
  Pose pose;
  Camera camera;
  GestureOutput last;  // the last frame's mapper output (untimed checks read it)
};

std::unique_ptr<Pipeline> MakePipeline(const Setup& s) {
  Result<TouchGestureMapper> mapper = TouchGestureMapper::Create(s.skeleton, s.config);
  if (!mapper) Die("TouchGestureMapper::Create: " + mapper.error().ToString());
  return std::make_unique<Pipeline>(
      Pipeline{MtFrameAssembler(s.device), std::move(mapper).value(), s.start_pose, s.camera, {}});
}

constexpr size_t kStages = 3;
constexpr std::array<const char*, kStages> kStageNames = {"assemble", "map", "IK"};
constexpr std::array<const char*, kStages> kStageWhat = {
    "MtFrameAssembler::Feed, every event of the frame (and the TouchFrame it returns)",
    "TouchGestureMapper::Update: hit tests, gestures, unprojection -> PoseCommand",
    "ApplyPoseCommand: the analytic solver for the arms held, the pose taken over",
};

// One frame through the whole pipeline; false when a stage failed.
// `mark(stage)` runs after each stage.
template <typename Mark>
bool RunFrame(Pipeline& p, const Setup& s, const FrameSpan& f, Mark&& mark) {
  std::optional<TouchFrame> frame;
  for (size_t e = f.first; e < f.first + f.count; ++e) {
    if (auto done = p.assembler.Feed(s.events[e])) frame = std::move(done);
  }
  mark(0);
  if (!frame) return false;
  Result<GestureOutput> mapped = p.mapper.Update(*frame, p.assembler.axes(), p.pose, p.camera);
  if (!mapped) return false;
  p.last = std::move(*mapped);
  mark(1);
  Result<AppliedCommand> applied = ApplyPoseCommand(s.skeleton, p.pose, p.last.command, &p.camera);
  if (!applied) return false;
  p.pose = std::move(applied->pose);
  mark(2);
  return true;
}

void NoMark(size_t) {}

double PoseDifference(const Pose& a, const Pose& b) {
  double worst = 0.0;
  for (size_t j = 0; j < a.local_rotations.size(); ++j) {
    worst = std::max(worst, AngleBetween(a.local_rotations[j], b.local_rotations[j]));
  }
  return worst;
}

// ---------------------------------------------------------------------------
// Generating and checking the session

Finger OnScreen(const Camera& camera, const Vec3& p) {
  const std::optional<ScreenPoint> sp = camera.Project(p);
  if (!sp) Die("a hand is behind the camera");
  return Finger{sp->x_mm, sp->y_mm};
}

// Writes the session's events frame by frame, running a pipeline on them
// as it goes (each touch-down lands on the hand where it is then), and
// checks what that pipeline does (step 3).
SessionFacts Generate(Setup* s, int64_t frames) {
  const Skeleton& skel = s->skeleton;
  const Chain* l_arm = skel.FindChain("l_arm");
  const Chain* r_arm = skel.FindChain("r_arm");
  const auto l_wrist = skel.FindJoint("l_wrist");
  const auto r_wrist = skel.FindJoint("r_wrist");
  if (l_arm == nullptr || r_arm == nullptr || !l_wrist || !r_wrist) {
    Die("the default humanoid lacks l_arm/r_arm");
  }
  ProtocolBWriter writer(s->device);
  std::unique_ptr<Pipeline> p = MakePipeline(*s);
  SessionFacts facts;
  const Vec3 left_start = EffectorPosition(skel, *l_arm, s->start_pose);
  const Vec3 right_start = EffectorPosition(skel, *r_arm, s->start_pose);
  const Finger right0 = OnScreen(s->camera, right_start);
  Finger left0;
  std::vector<Transform> models(static_cast<size_t>(skel.num_joints()));
  for (int64_t i = 0; i < frames; ++i) {
    if (i % kPhaseFrames == 0) {
      left0 = OnScreen(p->camera, EffectorPosition(skel, *l_arm, p->pose));
      ++facts.phases[static_cast<size_t>(PhaseOf(i))];
    }
    const FrameSpan span{s->events.size(), 0};
    const auto time_us = static_cast<int64_t>(std::llround(static_cast<double>(i) * 1e6 / kRate_hz));
    writer.Frame(time_us, Fingers(i, left0, right0), &s->events);
    s->frames.push_back(FrameSpan{span.first, s->events.size() - span.first});
    const Pose before = p->pose;
    if (!RunFrame(*p, *s, s->frames.back(), NoMark)) {
      Die("frame " + std::to_string(i) + " failed in the generator pass");
    }
    // What the mapper recognised.
    for (const GestureEvent& e : p->last.events) {
      if (e.phase == GesturePhase::kBegan) {
        ++facts.began[std::string(GestureKindName(e.kind)) +
                      (e.handle.empty() ? "" : " " + e.handle)];
      }
      if (e.kind == GestureKind::kHandRotate) {
        facts.widest_roll_rad = std::max(facts.widest_roll_rad, std::abs(e.value) * kDeg);
      }
      if (e.kind == GestureKind::kHandPinch) {
        facts.deepest_pinch = std::min(facts.deepest_pinch, e.value);
        facts.widest_pinch = std::max(facts.widest_pinch, e.value);
      }
    }
    // Every frame asks for IK, and gets it (by FK, not the solver's word).
    const PoseCommand& command = p->last.command;
    if (command.ik_targets.empty()) Die("frame " + std::to_string(i) + " asks for no IK");
    if (!command.camera.empty()) Die("frame " + std::to_string(i) + " moves the camera");
    if (!LocalToModel(skel, p->pose, models)) Die("LocalToModel failed");
    for (const IkTarget& t : command.ik_targets) {
      const Chain* chain = skel.FindChain(t.chain);
      if (chain == nullptr) Die("a target for an unknown chain " + t.chain);
      const double error = (EffectorPosition(skel, *chain, p->pose) - t.position_m).norm();
      facts.worst_error_m = std::max(facts.worst_error_m, error);
      if (error > kMaxTargetError_m) {
        Die("frame " + std::to_string(i) + ": " + t.chain + " ended " +
            std::to_string(error * 1e3) + " mm from its target");
      }
      if (t.orientation) {
        ++facts.frames_orientation;
        const double off = AngleBetween(
            models[static_cast<size_t>(chain->joints.back())].rotation, *t.orientation);
        facts.worst_orientation_rad = std::max(facts.worst_orientation_rad, off);
        if (off > kMaxOrientationError_rad) {
          Die("frame " + std::to_string(i) + ": " + t.chain + " ended " +
              std::to_string(off / kDeg) + " degrees from the asked orientation");
        }
      }
    }
    facts.frames_two_targets += command.ik_targets.size() == 2 ? 1 : 0;
    facts.frames_changed += PoseDifference(before, p->pose) > 1e-9 ? 1 : 0;
    facts.left_travel_m = std::max(
        facts.left_travel_m, (models[static_cast<size_t>(*l_wrist)].translation_m - left_start).norm());
    facts.right_travel_m = std::max(
        facts.right_travel_m,
        (models[static_cast<size_t>(*r_wrist)].translation_m - right_start).norm());
  }
  s->end_pose = p->pose;

  // The gestures are the intended ones.
  const auto began = [&](const std::string& key) {
    const auto it = facts.began.find(key);
    return it == facts.began.end() ? int64_t{0} : it->second;
  };
  const int64_t drags = facts.phases[0] + facts.phases[1] + facts.phases[2];
  if (began("hand_drag l_wrist") != drags) {
    Die("the left hand was grabbed " + std::to_string(began("hand_drag l_wrist")) + " times, not " +
        std::to_string(drags));
  }
  if (began("hand_drag r_wrist") != 1) Die("the right hand was not grabbed once");
  if (began("hand_pinch l_wrist") != facts.phases[1]) {
    Die("not every pinch phase was recognised as a pinch");
  }
  if (began("hand_rotate l_wrist") != facts.phases[2]) {
    Die("not every roll phase was recognised as a rotation");
  }
  int64_t all_began = 0;
  for (const auto& [key, n] : facts.began) all_began += n;
  const int64_t rotate_pinch_extra = began("hand_rotate l_wrist") + began("hand_pinch l_wrist");
  if (all_began != drags + 1 + rotate_pinch_extra) {
    std::string seen;
    for (const auto& [key, n] : facts.began) seen += " " + key + "=" + std::to_string(n);
    Die("unexpected gestures:" + seen);
  }
  if (facts.left_travel_m < kMinTravel_m || facts.right_travel_m < kMinTravel_m) {
    Die("the hands hardly moved: left " + std::to_string(facts.left_travel_m) + " m, right " +
        std::to_string(facts.right_travel_m) + " m");
  }
  if (facts.frames_changed < frames * 9 / 10) {
    Die("only " + std::to_string(facts.frames_changed) + " of " + std::to_string(frames) +
        " frames changed the pose");
  }
  return facts;
}

// ---------------------------------------------------------------------------
// Measuring

struct Summary {
  double median_s = 0.0, p99_s = 0.0, max_s = 0.0, mean_s = 0.0;
};

Summary Summarize3(std::vector<double> times_s) {
  Summary out;
  if (times_s.empty()) return out;
  std::sort(times_s.begin(), times_s.end());
  out.median_s = Percentile(times_s, 50.0);
  out.p99_s = Percentile(times_s, 99.0);
  out.max_s = times_s.back();
  out.mean_s = Summarize(times_s).total_s / static_cast<double>(times_s.size());
  return out;
}

// Checks that a pass ended where the generator did.
void CheckEndPose(const Pipeline& p, const Setup& s, const char* pass) {
  const double off = PoseDifference(p.pose, s.end_pose);
  if (off > 1e-9) {
    Die(std::string(pass) + " pass ended " + std::to_string(off / kDeg) +
        " degrees away from the generator's pose");
  }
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
  for (int pass = 0; pass < repeats; ++pass) {
    std::unique_ptr<Pipeline> p = MakePipeline(s);
    for (size_t i = 0; i < n; ++i) {
      const Steady::time_point t0 = Steady::now();
      const bool ok = RunFrame(*p, s, s.frames[i], NoMark);
      const Steady::time_point t1 = Steady::now();
      if (!ok) Die("frame " + std::to_string(i) + " failed in the pipeline");
      frame_s[i] = std::min(frame_s[i], Seconds(t1 - t0));
      result.checksum += p->pose.local_rotations.back().w();
    }
    CheckEndPose(*p, s, "a timed");
  }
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
      result.checksum += p->pose.local_rotations.back().w();
    }
    CheckEndPose(*p, s, "a stage");
  }
  if (!std::isfinite(result.checksum)) Die("the pipeline produced a non-finite rotation");
  result.frame = Summarize3(std::move(frame_s));
  for (size_t k = 0; k < kStages; ++k) result.stages[k] = Summarize3(std::move(stage_s[k]));
  return result;
}

struct ThroughputPass {
  double wall_s = 0.0, cpu_s = 0.0;
};

struct ThroughputResult {
  ThroughputPass fastest, slowest;
  int passes = 0;
};

// The whole session without per-frame clock reads.
ThroughputResult MeasureThroughput(const Setup& s, int repeats) {
  ThroughputResult r;
  r.passes = repeats;
  for (int pass = 0; pass < repeats; ++pass) {
    std::unique_ptr<Pipeline> p = MakePipeline(s);
    const double cpu0 = ThreadCpuSeconds();
    const Steady::time_point t0 = Steady::now();
    for (const FrameSpan& f : s.frames) {
      if (!RunFrame(*p, s, f, NoMark)) Die("a frame failed in the throughput pass");
    }
    const Steady::time_point t1 = Steady::now();
    const ThroughputPass t{Seconds(t1 - t0), ThreadCpuSeconds() - cpu0};
    CheckEndPose(*p, s, "a throughput");
    if (pass == 0 || t.wall_s < r.fastest.wall_s) r.fastest = t;
    if (pass == 0 || t.wall_s > r.slowest.wall_s) r.slowest = t;
  }
  return r;
}

// The median of two back-to-back steady_clock reads: what every timed
// frame above includes once.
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
// Google Benchmark

void RegisterBenchmarks(const Setup& s) {
  // The session's frames in order, one per iteration; at its end a fresh
  // pipeline (untimed) starts it again.
  benchmark::RegisterBenchmark("BM_TouchFrame_Pipeline", [&s](benchmark::State& state) {
    std::unique_ptr<Pipeline> p = MakePipeline(s);
    size_t i = 0;
    for (auto _ : state) {
      if (i == s.frames.size()) {
        state.PauseTiming();
        CheckEndPose(*p, s, "a Google Benchmark");
        p = MakePipeline(s);
        i = 0;
        state.ResumeTiming();
      }
      if (!RunFrame(*p, s, s.frames[i], NoMark)) Die("BM_TouchFrame_Pipeline: a frame failed");
      benchmark::DoNotOptimize(p->pose.local_rotations.data());
      ++i;
    }
    state.SetItemsProcessed(state.iterations());  // frames/s
  })->Unit(benchmark::kMicrosecond);
}

// ---------------------------------------------------------------------------
// Report

struct Report {
  std::string cpu, load_before, load_after;
  int repeats = 1;
  double clock_overhead_s = 0.0;
  SessionFacts facts;
  PipelineResult pipeline;
  ThroughputResult throughput;
  std::map<std::string, GbenchTimes> gbench;
};

std::string GbenchCell(const Report& r, const std::string& name, double scale, int digits) {
  const auto it = r.gbench.find(name);
  if (it == r.gbench.end()) return "—";
  return Fixed(it->second.real_ns * scale, digits) + " / " + Fixed(it->second.cpu_ns * scale, digits);
}

void WriteMarkdown(const Report& r, const Setup& s, std::ostream& out) {
  const auto verdict = [](bool met) { return met ? "met" : "**NOT met**"; };
  const SessionFacts& facts = r.facts;
  const size_t n = s.frames.size();
  const double seconds = static_cast<double>(n) / kRate_hz;
  out << "Machine: " << r.cpu << ", " << std::thread::hardware_concurrency()
      << " hardware threads (nproc); load average (1 / 5 / 15 min) " << r.load_before
      << " before and " << r.load_after << " after the run. Build: " PB_BENCH_BUILD_INFO ".\n\n";

  out << "### Touch input: a two-handed session, " << WithThousands(n) << " frames at "
      << Fixed(kRate_hz, 0) << " Hz from evdev events to an IK-solved pose\n\n"
      << "Screen: a synthetic protocol-B touchscreen, " << Fixed(kScreenWidth_mm, 0) << " × "
      << Fixed(kScreenHeight_mm, 0) << " mm at " << kUnitsPerMm << " units/mm, " << kSlots
      << " slots, INPUT_PROP_DIRECT. Figure: the default humanoid with both forearms forward, "
         "framed by GestureCamera; the default gesture config. Session ("
      << Fixed(seconds, 0) << " s, generated in the bench, closed-loop so that each touch-down "
         "lands on the hand): one finger drags the right hand along a Lissajous figure "
         "throughout; the left hand cycles through "
      << Fixed(static_cast<double>(kPhaseFrames) / kRate_hz, 1)
      << " s phases, touched down on and lifted each time: a drag along a circle ("
      << facts.phases[0] << " times), a pinch (" << facts.phases[1] << " times; scale "
      << Fixed(facts.deepest_pinch, 2) << "–" << Fixed(facts.widest_pinch, 2)
      << ") and a two-finger wrist roll (" << facts.phases[2] << " times; up to ±"
      << Fixed(facts.widest_roll_rad / kDeg, 1) << "°). "
      << WithThousands(s.events.size()) << " evdev events ("
      << Fixed(static_cast<double>(s.events.size()) / static_cast<double>(n), 1)
      << " a frame on average). Checked before timing (aborts otherwise): the mapper "
         "recognised exactly these gestures; every frame asks for IK ("
      << WithThousands(static_cast<uint64_t>(facts.frames_two_targets)) << " frames for both arms, "
      << WithThousands(static_cast<uint64_t>(facts.frames_orientation))
      << " arm targets with a wrist orientation) and "
      << WithThousands(static_cast<uint64_t>(facts.frames_changed)) << " change the pose; every effector "
         "ends within 1 mm of its target by FK (worst "
      << Fixed(facts.worst_error_m * 1e3, 4) << " mm) and every asked wrist orientation within 1° "
         "(worst "
      << Fixed(facts.worst_orientation_rad / kDeg, 4) << "°); the hands travel up to "
      << Fixed(facts.left_travel_m * 100.0, 1) << " cm (left) and "
      << Fixed(facts.right_travel_m * 100.0, 1) << " cm (right) from where they start. "
      << "Times: each frame timed alone with steady_clock (its events through "
         "MtFrameAssembler::Feed, then TouchGestureMapper::Update, ApplyPoseCommand), "
      << r.repeats << " passes with a fresh pipeline each, each ending in the generator's pose; a "
         "frame's fastest pass counts; nearest-rank percentiles. Every timed frame includes one "
         "steady_clock read pair, "
      << Fixed(r.clock_overhead_s * 1e9, 0) << " ns at the median.\n\n";

  const Summary& f = r.pipeline.frame;
  out << "| | p50 (µs) | p99 (µs) | max (µs) | Google Benchmark mean, real / CPU (µs) |\n"
      << "|---|---:|---:|---:|---:|\n"
      << "| per frame (assemble, map, IK) | " << Fixed(f.median_s * 1e6, 3) << " | "
      << Fixed(f.p99_s * 1e6, 3) << " | " << Fixed(f.max_s * 1e6, 3) << " | "
      << GbenchCell(r, "BM_TouchFrame_Pipeline", 1e-3, 3) << " |\n\n";

  out << "Each stage alone (a separate set of " << r.repeats
      << " passes that also reads the clock between the stages; a frame's fastest pass counts):\n\n"
      << "| stage | what | median (µs) | p99 (µs) | share of the summed medians |\n"
      << "|---|---|---:|---:|---:|\n";
  double summed = 0.0;
  for (const Summary& st : r.pipeline.stages) summed += st.median_s;
  for (size_t k = 0; k < kStages; ++k) {
    const Summary& st = r.pipeline.stages[k];
    out << "| " << kStageNames[k] << " | " << kStageWhat[k] << " | "
        << Fixed(st.median_s * 1e6, 3) << " | " << Fixed(st.p99_s * 1e6, 3) << " | "
        << (summed > 0.0 ? Fixed(100.0 * st.median_s / summed, 0) + " %" : std::string("n/a"))
        << " |\n";
  }

  const ThroughputPass& fast = r.throughput.fastest;
  const double frames_per_s = static_cast<double>(n) / fast.wall_s;
  out << "\nThroughput: the whole session through one pipeline on the main thread, no clock "
         "reads per frame; timed with steady_clock (wall) and CLOCK_THREAD_CPUTIME_ID (CPU), "
      << r.throughput.passes << " passes, the fastest (wall) shown; the slowest took "
      << Fixed(r.throughput.slowest.wall_s, 3) << " s.\n\n"
      << "| | frames | wall (s) | frames/s | frames/s by CPU time | Google Benchmark frames/s |\n"
      << "|---|---:|---:|---:|---:|---:|\n"
      << "| evdev events → pose | " << WithThousands(n) << " | " << Fixed(fast.wall_s, 3) << " | "
      << Rate(frames_per_s) << " | " << Rate(static_cast<double>(n) / fast.cpu_s) << " | ";
  if (const auto it = r.gbench.find("BM_TouchFrame_Pipeline");
      it != r.gbench.end() && it->second.items_per_s > 0.0) {
    out << Rate(it->second.items_per_s);
  } else {
    out << "—";
  }
  out << " |\n";

  out << "\nIssue targets:\n\n"
      << "- p99 per frame ≤ 20 µs (events to pose): " << Fixed(f.p99_s * 1e6, 3) << " µs, "
      << verdict(f.p99_s <= kTargetP99PerFrame_s) << ".\n"
      << "- every frame within a 240 Hz screen's frame time (" << Fixed(kFrameBudget_s * 1e6, 0)
      << " µs): max " << Fixed(f.max_s * 1e6, 3) << " µs, " << verdict(f.max_s <= kFrameBudget_s)
      << " (" << Fixed(100.0 * f.median_s / kFrameBudget_s, 2)
      << " % of the frame time at the median).\n";
}

int Main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);  // takes the --benchmark_* flags
  Options options;
  if (!ParseOptions(argc, argv, &options)) return 2;

  Report report;
  report.cpu = FirstLine("/proc/cpuinfo", "model name");
  report.load_before = LoadAverage();
  report.repeats = options.repeats;

  // 1.-3. The screen, the figure, the session and its checks.
  Setup s{DefaultHumanoid(), SyntheticTouchscreen(), DefaultTouchGestureConfig(), {}, {}, {}, {}, {}};
  s.start_pose = ForearmsForward(s.skeleton);
  s.camera = GestureCamera(s.skeleton, s.start_pose, kScreenWidth_mm, kScreenHeight_mm);
  std::cerr << "generating " << options.frames << " frames of the touch session\n";
  report.facts = Generate(&s, options.frames);
  std::cerr << s.events.size() << " events; worst effector error "
            << report.facts.worst_error_m * 1e3 << " mm, worst orientation error "
            << report.facts.worst_orientation_rad / kDeg << " deg\n";

  // 4. The pipeline, per frame and per stage; then throughput.
  report.clock_overhead_s = ClockOverheadSeconds();
  std::cerr << "timing " << s.frames.size() << " frames, " << options.repeats << " passes\n";
  report.pipeline = MeasurePipeline(s, options.repeats);
  report.throughput = MeasureThroughput(s, options.repeats);
  benchmark::DoNotOptimize(report.pipeline.checksum);

  // 5. Google Benchmark, on the same session.
  if (options.gbench) {
    RegisterBenchmarks(s);
    RecordingReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    report.gbench = reporter.times;
  }
  benchmark::Shutdown();

  report.load_after = LoadAverage();
  return WriteMarkdownTo(options.markdown, "pb_touch_bench",
                         [&](std::ostream& out) { WriteMarkdown(report, s, out); });
}

}  // namespace
}  // namespace pb::bench

int main(int argc, char** argv) { return pb::bench::Main(argc, argv); }
