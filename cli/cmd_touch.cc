// Touch input on the command line: `posebridge replay` of multitouch
// recordings (evemu files, libinput record YAML), of live touchscreens
// (evdev:) and TUIO trackers (tuio:), touch mixed into a puppet replay
// (--touch), and `posebridge record` from a touchscreen.
#include <charconv>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>
#include <thread>

#include "cli/cli.h"
#include "cli/common.h"
#include "cli/touch_mix.h"
#include "devices/evdev_touch_device.h"
#include "devices/touch_gestures.h"
#include "devices/tuio_listener.h"
#include "protocols/evdev/evemu_recording.h"
#include "protocols/evdev/libinput_recording.h"
#include "protocols/evdev/mt_frame_assembler.h"

namespace pb::cli {
namespace {

Json ContactJson(const TouchContact& c, const TouchAxes& axes, bool normalized) {
  Json j{{"id", c.id}};
  if (c.slot >= 0) j["slot"] = c.slot;
  j["x"] = c.x;
  j["y"] = c.y;
  if (axes.has_mm()) {
    j["x_mm"] = std::round(axes.XMm(c.x) * 1000.0) / 1000.0;
    j["y_mm"] = std::round(axes.YMm(c.y) * 1000.0) / 1000.0;
  }
  if (normalized) {
    j["x_norm"] = std::round(axes.XNorm(c.x) * 1e6) / 1e6;
    j["y_norm"] = std::round(axes.YNorm(c.y) * 1e6) / 1e6;
  }
  if (c.pressure) j["pressure"] = *c.pressure;
  if (c.touch_major) j["touch_major"] = *c.touch_major;
  if (c.touch_minor) j["touch_minor"] = *c.touch_minor;
  if (c.orientation) j["orientation"] = *c.orientation;
  return j;
}

constexpr double kDegPerRad = 57.29577951308232;

Json GestureEventJson(const GestureEvent& e, double t_s, int64_t frame) {
  Json j{{"t", t_s},
         {"frame", frame},
         {"gesture", std::string(GestureKindName(e.kind))},
         {"phase", std::string(GesturePhaseName(e.phase))},
         {"fingers", e.fingers}};
  if (!e.handle.empty()) j["handle"] = e.handle;
  if (!e.chain.empty()) j["chain"] = e.chain;
  j["value"] = e.value;
  j["x_mm"] = e.x_mm;
  j["y_mm"] = e.y_mm;
  return j;
}

Json CameraJson(const Camera& c, double t_s, int64_t frame) {
  return Json{{"t", t_s},
              {"frame", frame},
              {"camera",
               {{"target", {c.target_m.x(), c.target_m.y(), c.target_m.z()}},
                {"yaw_deg", c.yaw_rad * kDegPerRad},
                {"pitch_deg", c.pitch_rad * kDegPerRad},
                {"distance_m", c.distance_m}}}};
}

// The --gestures state: the mapper, the pose it moves and the view.
struct GestureReplay {
  Skeleton skeleton;
  Pose pose;
  Camera camera;
  std::optional<TouchGestureMapper> mapper;
  std::vector<Transform> models;
  int64_t events = 0, poses = 0;
};

// What a touch replay does with each frame, whatever made it (a recording
// through the frame assembler, or a TUIO listener): the gestures when
// --gestures asks for them, and the JSON lines when --jsonl does.
class TouchSink {
 public:
  // Reads --gestures, --skeleton and --jsonl. The screen is the device's
  // size in mm when its axes give it, else 300 x 200 mm.
  static Result<TouchSink> Create(const Args& args, const TouchAxes& axes) {
    TouchSink sink;
    sink.jsonl_ = args.Has("--jsonl");
    if (!args.Has("--gestures")) return sink;
    const std::string config_path = args.GetOr("--gestures", "");
    auto config = config_path.empty() ? Result<TouchGestureConfig>(DefaultTouchGestureConfig())
                                      : LoadTouchGestureConfig(config_path);
    if (!config) return Fail(config.error());
    auto skel = LoadSkeleton(args.GetOr("--skeleton", "default"));
    if (!skel) return Fail(skel.error());
    // On the heap: the mapper borrows the skeleton, and the sink moves.
    sink.g_ = std::make_unique<GestureReplay>(
        GestureReplay{std::move(*skel), {}, {}, std::nullopt, {}, 0, 0});
    GestureReplay& g = *sink.g_;
    auto mapper = TouchGestureMapper::Create(g.skeleton, std::move(*config));
    if (!mapper) return Fail(mapper.error());
    g.mapper.emplace(std::move(*mapper));
    g.pose = Pose::Rest(g.skeleton);
    g.models.resize(static_cast<size_t>(g.skeleton.num_joints()));
    double w = 300.0, h = 200.0;
    if (axes.has_mm() && axes.x.maximum > axes.x.minimum && axes.y.maximum > axes.y.minimum) {
      // In double: a hostile header's INT32_MIN..INT32_MAX would overflow.
      w = (double(axes.x.maximum) - double(axes.x.minimum)) / axes.x.resolution;
      h = (double(axes.y.maximum) - double(axes.y.minimum)) / axes.y.resolution;
    }
    g.camera = GestureCamera(g.skeleton, g.pose, w, h);
    return sink;
  }

  // One frame: maps and applies its gestures, and prints its lines.
  // `source` (TUIO) is added to frame lines when given; `normalized` adds
  // x_norm / y_norm to contacts.
  Result<void> Frame(const TouchFrame& frame, const TouchAxes& axes, std::ostream& out,
                     const std::string* source = nullptr, bool normalized = false) {
    const double t_s = static_cast<double>(frame.time_us) / 1e6;
    if (g_) {
      GestureReplay& g = *g_;
      auto mapped = g.mapper->Update(frame, axes, g.pose, g.camera);
      if (!mapped) return Fail(mapped.error());
      auto applied = ApplyPoseCommand(g.skeleton, g.pose, mapped->command, &g.camera);
      if (!applied) return Fail(applied.error());
      g.pose = std::move(applied->pose);
      g.events += static_cast<int64_t>(mapped->events.size());
      if (!mapped->command.ik_targets.empty()) ++g.poses;
      if (!jsonl_) return {};
      for (const GestureEvent& ge : mapped->events) {
        WriteJsonLine(out, GestureEventJson(ge, t_s, frame.index));
      }
      if (!mapped->command.ik_targets.empty()) {
        WriteJsonLine(out, PoseLine(g.skeleton, g.pose, t_s, frame.index, g.models));
      }
      if (!mapped->command.camera.empty()) {
        WriteJsonLine(out, CameraJson(g.camera, t_s, frame.index));
      }
      return {};
    }
    if (!jsonl_) return {};
    Json contacts = Json::array();
    for (const TouchContact& c : frame.contacts) contacts.push_back(ContactJson(c, axes, normalized));
    Json j{{"t", t_s}};
    if (source) j["source"] = *source;
    j["frame"] = frame.index;
    j["contacts"] = contacts;
    j["began"] = frame.began;
    j["ended"] = frame.ended;
    j["btn_touch"] = frame.btn_touch;
    if (frame.tool_fingers > 0) j["tool_fingers"] = frame.tool_fingers;
    if (frame.resynced) j["resynced"] = true;
    WriteJsonLine(out, j);
    return {};
  }

  // "; gestures: N events, M poses", or nothing without --gestures.
  std::string Summary() const {
    if (!g_) return {};
    return "; gestures: " + std::to_string(g_->events) + " events, " + std::to_string(g_->poses) +
           " poses";
  }

 private:
  bool jsonl_ = false;
  std::unique_ptr<GestureReplay> g_;
};

bool EndsWithAny(const std::string& path, std::initializer_list<const char*> exts) {
  for (const char* ext : exts) {
    const std::string e = ext;
    if (path.size() > e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0) {
      return true;
    }
  }
  return false;
}

bool IsLibinputRecording(const std::string& path) {
  return EndsWithAny(path, {".yml", ".yaml"});
}

// Either format, as the one value the replay below works on. A libinput
// recording always carries its description; of several devices its reader
// takes the first multitouch one.
Result<EvemuRecording> LoadTouchRecording(const std::string& path) {
  if (!IsLibinputRecording(path)) return LoadEvemu(path);
  auto rec = LoadLibinputRecording(path);
  if (!rec) return Fail(rec.error());
  return std::move(rec->recording);
}

}  // namespace

bool IsTouchRecording(const std::string& path) {
  return EndsWithAny(path, {".evemu", ".events", ".event"}) || IsLibinputRecording(path);
}

int ReplayTouch(const std::string& path, const Args& args, std::ostream& out, std::ostream& err) {
  const bool gestures = args.Has("--gestures");
  if (args.Has("--skeleton") && !gestures) {
    err << "posebridge replay: --skeleton is for puppet recordings, not touch recordings ("
        << path << "), unless --gestures poses it\n";
    return kExitUsage;
  }
  for (const char* opt : {"--faults", "--mapping", "--filter", "--no-filter",
                          "--filter-min-cutoff", "--filter-beta", "--filter-d-cutoff"}) {
    if (args.Has(opt)) {
      err << "posebridge replay: " << opt << " is for puppet recordings, not touch recordings ("
          << path << ")\n";
      return kExitUsage;
    }
  }
  auto speed = args.GetDouble("--speed");
  if (!speed) {
    err << "posebridge replay: " << speed.error().message << '\n';
    return kExitUsage;
  }
  if (speed->has_value() && !(**speed > 0.0)) {
    err << "posebridge replay: --speed must be > 0\n";
    return kExitUsage;
  }
  if (speed->has_value() && args.Has("--fast")) {
    err << "posebridge replay: --fast and --speed exclude each other\n";
    return kExitUsage;
  }
  const double pace = speed->value_or(1.0);
  if (args.Has("--desc") && IsLibinputRecording(path)) {
    err << "posebridge replay: --desc is for events-only evemu files; " << path
        << " (libinput record) has its description\n";
    return kExitUsage;
  }
  auto rec = LoadTouchRecording(path);
  if (!rec) {
    err << "posebridge replay: " << rec.error().ToString() << '\n';
    return kExitFailure;
  }
  if (auto desc_path = args.Get("--desc")) {
    auto desc = LoadEvemu(*desc_path);
    if (!desc) {
      err << "posebridge replay: " << desc.error().ToString() << '\n';
      return kExitFailure;
    }
    auto merged = MergeEvemu(std::move(*desc), std::move(*rec));
    if (!merged) {
      err << "posebridge replay: " << *desc_path << ": " << merged.error().message << '\n';
      return kExitFailure;
    }
    rec = std::move(merged);
  } else if (!rec->has_description) {
    err << "posebridge replay: " << path
        << ": holds events only; give its description with --desc FILE.desc\n";
    return kExitFailure;
  }
  // The description as the evdev backend reads a real device's: through
  // libevdev (devices/evdev_touch_device.h).
  auto described = ThroughLibevdev(rec->device);
  if (!described) {
    err << "posebridge replay: " << path << ": " << described.error().message << '\n';
    return kExitFailure;
  }
  MtFrameAssembler assembler(*described);
  auto sink = TouchSink::Create(args, assembler.axes());
  if (!sink) {
    err << "posebridge replay: " << sink.error().ToString() << '\n';
    return kExitFailure;
  }
  const bool jsonl = args.Has("--jsonl");
  const bool paced = !args.Has("--fast");
  InstallStopHandler();
  const auto start = std::chrono::steady_clock::now();
  double last_t = 0.0;
  for (const EvdevEvent& e : rec->events) {
    if (StopRequested()) break;
    auto frame = assembler.Feed(e);
    if (!frame) continue;
    last_t = static_cast<double>(frame->time_us) / 1e6;
    if (paced) {
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                      std::chrono::duration<double>(last_t / pace)));
    }
    auto done = sink->Frame(*frame, assembler.axes(), out);
    if (!done) {
      err << "posebridge replay: " << path << ": frame " << frame->index << ": "
          << done.error().ToString() << '\n';
      return kExitFailure;
    }
  }
  out.flush();
  if (!jsonl) {
    const MtStats& s = assembler.stats();
    out << rec->device.name << " (" << path << "): " << s.frames << " frames over " << last_t
        << " s";
    if (assembler.is_multitouch()) {
      out << ", " << s.contacts << " contacts, at most " << s.max_concurrent << " at once, "
          << (assembler.protocol_b() ? "protocol B with " + std::to_string(assembler.slots()) +
                                           " slots"
                                     : std::string("protocol A"))
          << (assembler.axes().direct ? ", touchscreen" : ", indirect (touchpad or tablet)");
      if (s.palms > 0) out << ", " << s.palms << " palms ignored";
      if (s.syn_dropped > 0) out << ", " << s.syn_dropped << " SYN_DROPPED";
      if (s.bad_slots > 0) out << ", " << s.bad_slots << " events for slots out of range";
    } else {
      out << ", not a multitouch device (no ABS_MT_POSITION_X/Y)";
    }
    out << sink->Summary() << '\n';
  }
  return kExitOk;
}

namespace {

// --surface-mm W,H: the TUIO surface's size, for millimetres and gestures.
Result<std::optional<std::pair<double, double>>> SurfaceOption(const Args& args) {
  auto v = args.Get("--surface-mm");
  if (!v) return std::optional<std::pair<double, double>>();
  std::istringstream in(*v);
  double w = 0.0, h = 0.0;
  char comma = 0;
  if (!(in >> w >> comma >> h) || comma != ',' || !(in >> std::ws).eof() || !(w > 0.0) ||
      !(h > 0.0) || w > kTuioMaxSurfaceMm || h > kTuioMaxSurfaceMm) {
    return Fail(ErrorCode::kInvalidArgument,
                "--surface-mm wants WIDTH,HEIGHT in millimetres, each above 0 and at most " +
                    std::to_string(static_cast<int>(kTuioMaxSurfaceMm)) + " (got '" + *v + "')");
  }
  return std::optional<std::pair<double, double>>(std::pair{w, h});
}

// Says what went wrong with the network's input, the first few times.
class NetworkComplaints {
 public:
  void Check(const std::string& what, int64_t count, const std::string& last, std::ostream& err) {
    if (count == seen_[what]) return;
    seen_[what] = count;
    if (++said_ <= kMax) {
      err << "posebridge replay: warning: " << last << '\n';
    } else if (said_ == kMax + 1) {
      err << "posebridge replay: warning: more bad input; counted in the summary only\n";
    }
  }

 private:
  static constexpr int kMax = 10;
  std::map<std::string, int64_t> seen_;
  int said_ = 0;
};

}  // namespace

namespace {

// The options a live touch source takes: refuses the puppet and recording
// ones (and `also_refused`), and reads --duration. nullopt inside: until
// Ctrl-C. Writes the usage error itself and returns nullopt outside.
std::optional<std::optional<double>> LiveOptions(const Args& args, const std::string& uri,
                                                 std::initializer_list<const char*> also_refused,
                                                 std::ostream& err) {
  std::vector<const char*> refused = {"--faults", "--mapping", "--filter", "--no-filter",
                                      "--filter-min-cutoff", "--filter-beta", "--filter-d-cutoff",
                                      "--desc", "--speed", "--fast", "--calibration",
                                      "--no-calibration", "--touch", "--mix", "--owner",
                                      "--priority"};
  refused.insert(refused.end(), also_refused.begin(), also_refused.end());
  for (const char* opt : refused) {
    if (args.Has(opt)) {
      err << "posebridge replay: " << opt << " is not for a live touch source (" << uri << ")\n";
      return std::nullopt;
    }
  }
  if (args.Has("--skeleton") && !args.Has("--gestures")) {
    err << "posebridge replay: --skeleton is for puppets, or for touch with --gestures\n";
    return std::nullopt;
  }
  auto duration = args.GetDouble("--duration");
  if (!duration) {
    err << "posebridge replay: " << duration.error().message << '\n';
    return std::nullopt;
  }
  if (duration->has_value() && !(**duration > 0.0)) {
    err << "posebridge replay: --duration must be > 0\n";
    return std::nullopt;
  }
  return *duration;
}

// Reads a live source until `duration` has passed or Ctrl-C: `poll(wait)`
// handles what arrived within `wait` and returns false (having said why on
// `err`) to stop with a failure.
template <typename Poll>
bool RunLive(std::optional<double> duration, Poll&& poll) {
  InstallStopHandler();
  const auto end = duration ? std::chrono::steady_clock::now() +
                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(*duration))
                            : std::chrono::steady_clock::time_point::max();
  while (!StopRequested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= end) break;
    const auto wait =
        std::min<std::chrono::steady_clock::duration>(end - now, std::chrono::milliseconds(100));
    if (!poll(std::chrono::ceil<std::chrono::milliseconds>(wait))) return false;
  }
  return true;
}

}  // namespace

int ListenTuio(const std::string& uri, const Args& args, std::ostream& out, std::ostream& err) {
  auto duration = LiveOptions(args, uri, {"--grab"}, err);
  if (!duration) return kExitUsage;
  auto endpoint = ParseTuioUri(uri);
  if (!endpoint) {
    err << "posebridge replay: " << endpoint.error().ToString() << '\n';
    return kExitUsage;
  }
  auto surface = SurfaceOption(args);
  if (!surface) {
    err << "posebridge replay: " << surface.error().message << '\n';
    return kExitUsage;
  }
  auto listener = TuioListener::Open(*endpoint, *surface);
  if (!listener) {
    err << "posebridge replay: " << listener.error().ToString() << '\n';
    return kExitFailure;
  }
  TuioListener& l = **listener;
  auto sink = TouchSink::Create(args, l.decoder().axes());
  if (!sink) {
    err << "posebridge replay: " << sink.error().ToString() << '\n';
    return kExitFailure;
  }
  err << "posebridge replay: listening for TUIO on " << l.address()
      << (duration->has_value() ? "" : "; Ctrl-C stops") << '\n';
  NetworkComplaints complaints;
  double last_t = 0.0;
  const bool ok = RunLive(*duration, [&](std::chrono::milliseconds wait) {
    auto frames = l.Poll(wait);
    if (!frames) {
      err << "posebridge replay: " << frames.error().ToString() << '\n';
      return false;
    }
    complaints.Check("packets", l.stats().bad_packets, l.stats().last_error, err);
    complaints.Check("messages", l.decoder().stats().bad_messages, l.decoder().stats().last_error,
                     err);
    for (const TuioFrame& f : *frames) {
      last_t = static_cast<double>(f.frame.time_us) / 1e6;
      // The gestures see one surface: every source's fingers together (one
      // source's frame alone would lift the others' fingers).
      auto done = args.Has("--gestures")
                      ? sink->Frame(f.merged, l.decoder().axes(), out)
                      : sink->Frame(f.frame, l.decoder().axes(), out, &f.source, true);
      if (!done) {
        err << "posebridge replay: TUIO " << f.source << ": frame " << f.frame.index << ": "
            << done.error().ToString() << '\n';
        return false;
      }
    }
    out.flush();
    return true;
  });
  if (!ok) return kExitFailure;
  if (!args.Has("--jsonl")) {
    const TuioStats& s = l.decoder().stats();
    const std::vector<std::string> sources = l.decoder().sources();
    out << "TUIO " << l.address() << ": " << s.frames << " frames";
    if (s.frames > 0) out << " up to " << last_t << " s";
    out << " from " << sources.size() << (sources.size() == 1 ? " source" : " sources");
    for (size_t k = 0; k < sources.size(); ++k) out << (k == 0 ? " (" : ", ") << sources[k];
    if (!sources.empty()) out << ')';
    out << ", " << s.contacts << " contacts, at most " << s.max_concurrent << " at once";
    if (s.late_frames > 0) out << ", " << s.late_frames << " late frames dropped";
    if (l.stats().bad_packets > 0) out << ", " << l.stats().bad_packets << " datagrams not OSC";
    if (s.bad_messages > 0) out << ", " << s.bad_messages << " bad TUIO messages";
    out << sink->Summary() << '\n';
  }
  return kExitOk;
}

int ReadEvdev(const std::string& uri, const Args& args, std::ostream& out, std::ostream& err) {
  auto duration = LiveOptions(args, uri, {"--surface-mm"}, err);
  if (!duration) return kExitUsage;
  auto path = ParseEvdevUri(uri);
  if (!path) {
    err << "posebridge replay: " << path.error().message << '\n';
    return kExitUsage;
  }
  auto device = EvdevTouchDevice::Open(*path, args.Has("--grab"));
  if (!device) {
    err << "posebridge replay: " << device.error().ToString() << '\n';
    return kExitFailure;
  }
  EvdevTouchDevice& d = **device;
  const TouchAxes& axes = d.assembler().axes();
  auto sink = TouchSink::Create(args, axes);
  if (!sink) {
    err << "posebridge replay: " << sink.error().ToString() << '\n';
    return kExitFailure;
  }
  err << "posebridge replay: reading " << d.info().name << " (" << *path << ")"
      << (duration->has_value() ? "" : "; Ctrl-C stops") << '\n';
  const bool ok = RunLive(*duration, [&](std::chrono::milliseconds wait) {
    auto frames = d.Poll(wait);
    if (!frames) {
      err << "posebridge replay: " << frames.error().ToString() << '\n';
      return false;
    }
    for (const TouchFrame& f : *frames) {
      auto done = sink->Frame(f, axes, out);
      if (!done) {
        err << "posebridge replay: " << *path << ": frame " << f.index << ": "
            << done.error().ToString() << '\n';
        return false;
      }
    }
    out.flush();
    return true;
  });
  if (!ok) return kExitFailure;
  if (!args.Has("--jsonl")) {
    const MtStats& s = d.assembler().stats();
    out << d.info().name << " (" << *path << "): " << s.frames << " frames, " << s.contacts
        << " contacts, at most " << s.max_concurrent << " at once";
    if (d.stats().resyncs > 0) out << ", " << d.stats().resyncs << " SYN_DROPPED resynced";
    out << sink->Summary() << '\n';
  }
  return kExitOk;
}

namespace {

// "a=b,c=d" -> pairs; an empty list is an error.
Result<std::vector<std::pair<std::string, std::string>>> PairList(const std::string& option,
                                                                  const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      return Fail(ErrorCode::kInvalidArgument,
                  option + " wants NAME=VALUE[,NAME=VALUE...] (got '" + item + "')");
    }
    out.emplace_back(item.substr(0, eq), item.substr(eq + 1));
  }
  if (out.empty()) return Fail(ErrorCode::kInvalidArgument, option + " is empty");
  return out;
}

Result<std::string> MixSource(const std::string& option, const std::string& name) {
  if (name != "puppet" && name != "touch") {
    return Fail(ErrorCode::kInvalidArgument,
                option + ": unknown source '" + name + "' (the sources are puppet and touch)");
  }
  return name;
}

}  // namespace

Result<MixConfig> MixConfigFromArgs(const Args& args, const std::vector<std::string>& touch_chains) {
  MixConfig c;
  const std::string rule = args.GetOr("--mix", "ownership");
  auto parsed = ParseMixRule(rule);
  if (!parsed) {
    return Fail(ErrorCode::kInvalidArgument,
                "--mix " + rule + ": unknown rule (ownership, last-writer or priority)");
  }
  c.rule = *parsed;
  if (args.Has("--owner") && c.rule != MixRule::kOwnership) {
    return Fail(ErrorCode::kInvalidArgument, "--owner is for --mix ownership");
  }
  if (args.Has("--priority") && c.rule != MixRule::kPriority) {
    return Fail(ErrorCode::kInvalidArgument, "--priority is for --mix priority");
  }
  c.default_owner = "puppet";
  if (c.rule == MixRule::kOwnership) {
    if (auto owners = args.Get("--owner")) {
      auto pairs = PairList("--owner", *owners);
      if (!pairs) return Fail(pairs.error());
      for (const auto& [region, source] : *pairs) {
        auto s = MixSource("--owner", source);
        if (!s) return Fail(s.error());
        c.owners[region] = *s;
      }
    } else {
      // The fingers refine what they can grab (the hands, on the default
      // humanoid); the puppet sets the rest.
      for (const std::string& chain : touch_chains) c.owners[chain] = "touch";
    }
  }
  if (auto priorities = args.Get("--priority")) {
    auto pairs = PairList("--priority", *priorities);
    if (!pairs) return Fail(pairs.error());
    for (const auto& [source, value] : *pairs) {
      auto s = MixSource("--priority", source);
      if (!s) return Fail(s.error());
      int v = 0;
      auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
      if (ec != std::errc() || end != value.data() + value.size()) {
        return Fail(ErrorCode::kInvalidArgument,
                    "--priority " + source + "=" + value + ": not an integer");
      }
      c.priorities[*s] = v;
    }
  } else if (c.rule == MixRule::kPriority) {
    c.priorities["touch"] = 1;  // fingers on a hand win while they are down
  }
  return c;
}

Result<std::unique_ptr<TouchMix>> TouchMix::Create(const std::string& source, const Args& args,
                                                   const Skeleton& skeleton) {
  const std::string gestures_path = args.GetOr("--gestures", "");
  auto gestures = gestures_path.empty() ? Result<TouchGestureConfig>(DefaultTouchGestureConfig())
                                        : LoadTouchGestureConfig(gestures_path);
  if (!gestures) return Fail(gestures.error());
  std::vector<std::string> touch_chains;  // the chains the gestures can move
  for (const GestureHandle& h : gestures->handles) {
    if (skeleton.FindChain(h.chain) &&
        std::find(touch_chains.begin(), touch_chains.end(), h.chain) == touch_chains.end()) {
      touch_chains.push_back(h.chain);
    }
  }
  auto config = MixConfigFromArgs(args, touch_chains);
  if (!config) return Fail(config.error());
  auto mixer = PoseMixer::Create(skeleton, *config);
  if (!mixer) return Fail(mixer.error());
  auto mapper = TouchGestureMapper::Create(skeleton, std::move(*gestures));
  if (!mapper) return Fail(mapper.error());
  std::unique_ptr<TouchMix> mix(new TouchMix(std::move(*mixer), std::move(*mapper)));
  mix->source_ = source;
  mix->rule_ = config->rule;
  if (!IsTuioUri(source) && args.Has("--surface-mm")) {
    return Fail(ErrorCode::kInvalidArgument, "--surface-mm is for a TUIO source (--touch tuio:...)");
  }
  if (!IsEvdevUri(source) && args.Has("--grab")) {
    return Fail(ErrorCode::kInvalidArgument, "--grab is for a touchscreen (--touch evdev:...)");
  }
  if (IsTuioUri(source)) {
    if (args.Has("--desc")) return Fail(ErrorCode::kInvalidArgument, "--desc is for recordings");
    auto endpoint = ParseTuioUri(source);
    if (!endpoint) return Fail(endpoint.error());
    auto surface = SurfaceOption(args);
    if (!surface) return Fail(surface.error());
    auto listener = TuioListener::Open(*endpoint, *surface);
    if (!listener) return Fail(listener.error());
    mix->axes_ = (*listener)->decoder().axes();
    mix->tuio_ = std::move(*listener);
  } else if (IsEvdevUri(source)) {
    if (args.Has("--desc")) return Fail(ErrorCode::kInvalidArgument, "--desc is for recordings");
    auto path = ParseEvdevUri(source);
    if (!path) return Fail(path.error());
    auto device = EvdevTouchDevice::Open(*path, args.Has("--grab"));
    if (!device) return Fail(device.error());
    mix->axes_ = (*device)->assembler().axes();
    mix->evdev_ = std::move(*device);
  } else {
    if (args.Has("--desc") && IsLibinputRecording(source)) {
      return Fail(ErrorCode::kInvalidArgument,
                  "--desc is for events-only evemu files; " + source + " has its description");
    }
    auto rec = LoadTouchRecording(source);
    if (!rec) return Fail(rec.error());
    if (auto desc_path = args.Get("--desc")) {
      auto desc = LoadEvemu(*desc_path);
      if (!desc) return Fail(desc.error());
      auto merged = MergeEvemu(std::move(*desc), std::move(*rec));
      if (!merged) return Fail(merged.error().InFile(*desc_path));
      rec = std::move(merged);
    } else if (!rec->has_description) {
      return Fail(ErrorCode::kInvalidArgument,
                  source + ": holds events only; give its description with --desc FILE.desc");
    }
    auto described = ThroughLibevdev(rec->device);
    if (!described) return Fail(described.error().InFile(source));
    // Assemble every frame now; they are fed by time as the puppet plays.
    MtFrameAssembler assembler(*described);
    for (const EvdevEvent& e : rec->events) {
      if (auto f = assembler.Feed(e)) mix->frames_.push_back(std::move(*f));
    }
    mix->axes_ = assembler.axes();
  }
  const TouchAxes& axes = mix->axes_;
  double w = 300.0, h = 200.0;
  if (axes.has_mm() && axes.x.maximum > axes.x.minimum && axes.y.maximum > axes.y.minimum) {
    w = (double(axes.x.maximum) - double(axes.x.minimum)) / axes.x.resolution;
    h = (double(axes.y.maximum) - double(axes.y.minimum)) / axes.y.resolution;
  }
  mix->camera_ = GestureCamera(skeleton, Pose::Rest(skeleton), w, h);
  return mix;
}

TouchMix::TouchMix(PoseMixer mixer, TouchGestureMapper mapper)
    : mixer_(std::move(mixer)), mapper_(std::move(mapper)) {}

TouchMix::~TouchMix() = default;

Result<void> TouchMix::FeedTouch(const TouchFrame& f, double t_s) {
  auto mapped = mapper_.Update(f, axes_, mixer_.pose(), camera_);
  if (!mapped) return Fail(mapped.error().InFile(source_));
  events_ += static_cast<int64_t>(mapped->events.size());
  ++used_;
  auto offered = mixer_.OfferCommand("touch", mapped->command, t_s);
  if (!offered) return Fail(offered.error());
  ApplyCameraChange(mapped->command.camera, &camera_);
  return {};
}

Result<const Pose*> TouchMix::Puppet(const Pose& pose, double t_s) {
  // The touch frames up to this puppet frame first, each on the pose as the
  // mixer has it then. A live source gives what has arrived by now.
  if (tuio_ || evdev_) {
    std::vector<TouchFrame> frames;
    if (tuio_) {
      auto got = tuio_->Poll(std::chrono::milliseconds(0));
      if (!got) return Fail(got.error());
      for (TuioFrame& f : *got) frames.push_back(std::move(f.merged));
    } else {
      auto got = evdev_->Poll(std::chrono::milliseconds(0));
      if (!got) return Fail(got.error());
      frames = std::move(*got);
    }
    for (const TouchFrame& f : frames) {
      ++seen_;
      if (auto fed = FeedTouch(f, t_s); !fed) return Fail(fed.error());
    }
  }
  while (next_ < frames_.size() &&
         static_cast<double>(frames_[next_].time_us) / 1e6 <= t_s) {
    const TouchFrame& f = frames_[next_++];
    if (auto fed = FeedTouch(f, static_cast<double>(f.time_us) / 1e6); !fed) {
      return Fail(fed.error());
    }
  }
  if (auto offered = mixer_.OfferPose("puppet", pose, t_s); !offered) return Fail(offered.error());
  return &mixer_.pose();
}

std::string TouchMix::Summary() const {
  const bool live = tuio_ || evdev_;
  std::string s = "; touch (" + source_ + "): " + std::to_string(used_) + " of " +
                  std::to_string(live ? seen_ : static_cast<int64_t>(frames_.size())) +
                  " frames used, " + std::to_string(events_) + " gesture events; mixed by " +
                  std::string(MixRuleName(rule_)) + " (";
  const auto& regions = mixer_.regions();
  for (size_t k = 0; k < regions.size(); ++k) {
    const std::string owner = mixer_.owner(regions[k]);
    s += (k ? ", " : "") + regions[k] + ": " + (owner.empty() ? "nobody" : owner);
  }
  return s + ")";
}

int RecordEvdev(const std::string& uri, const Args& args, std::ostream& out, std::ostream& err) {
  if (args.Has("--mapping")) {
    err << "posebridge record: --mapping is for HID boards, not touch devices (" << uri << ")\n";
    return kExitUsage;
  }
  auto path = ParseEvdevUri(uri);
  if (!path) {
    err << "posebridge record: " << path.error().message << '\n';
    return kExitUsage;
  }
  auto duration = args.GetDouble("--duration");
  if (!duration) {
    err << "posebridge record: " << duration.error().message << '\n';
    return kExitUsage;
  }
  if (duration->has_value() && !(**duration > 0.0)) {
    err << "posebridge record: --duration must be > 0\n";
    return kExitUsage;
  }
  auto device = EvdevTouchDevice::Open(*path, false);
  if (!device) {
    err << "posebridge record: " << device.error().ToString() << '\n';
    return kExitFailure;
  }
  EvdevTouchDevice& d = **device;
  EvemuRecording rec;
  rec.format_version = "1.3";
  rec.has_description = true;
  rec.device = d.info();
  d.SetEventTap([&](const EvdevEvent& e) { rec.events.push_back(e); });
  if (!duration->has_value()) err << "posebridge record: recording until Ctrl-C\n";
  std::optional<Error> lost;
  RunLive(*duration, [&](std::chrono::milliseconds wait) {
    auto frames = d.Poll(wait);
    if (!frames) lost = frames.error();
    return frames.has_value();  // on a loss, keep what was recorded
  });
  const std::string out_path = *args.Get("-o");
  if (auto dir = EnsureParentDir(out_path); !dir) {
    err << "posebridge record: " << dir.error().ToString() << '\n';
    return kExitFailure;
  }
  if (auto saved = SaveEvemu(out_path, rec); !saved) {
    err << "posebridge record: " << saved.error().ToString() << '\n';
    return kExitFailure;
  }
  out << "wrote " << out_path << " (" << rec.events.size() << " events, "
      << d.assembler().stats().frames << " frames)\n";
  if (lost) {
    err << "posebridge record: " << lost->ToString() << '\n';
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace pb::cli
