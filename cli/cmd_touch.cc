// `posebridge replay` of multitouch recordings (evemu files, libinput
// record YAML): touch frames.
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <ostream>
#include <thread>

#include "cli/cli.h"
#include "cli/common.h"
#include "devices/touch_gestures.h"
#include "protocols/evdev/evemu_recording.h"
#include "protocols/evdev/libinput_recording.h"
#include "protocols/evdev/mt_frame_assembler.h"

namespace pb::cli {
namespace {

Json ContactJson(const TouchContact& c, const TouchAxes& axes) {
  Json j{{"id", c.id}};
  if (c.slot >= 0) j["slot"] = c.slot;
  j["x"] = c.x;
  j["y"] = c.y;
  if (axes.has_mm()) {
    j["x_mm"] = std::round(axes.XMm(c.x) * 1000.0) / 1000.0;
    j["y_mm"] = std::round(axes.YMm(c.y) * 1000.0) / 1000.0;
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
  MtFrameAssembler assembler(rec->device);
  std::optional<GestureReplay> g;
  if (gestures) {
    const std::string config_path = args.GetOr("--gestures", "");
    auto config = config_path.empty() ? Result<TouchGestureConfig>(DefaultTouchGestureConfig())
                                      : LoadTouchGestureConfig(config_path);
    if (!config) {
      err << "posebridge replay: " << config.error().ToString() << '\n';
      return kExitFailure;
    }
    auto skel = LoadSkeleton(args.GetOr("--skeleton", "default"));
    if (!skel) {
      err << "posebridge replay: " << skel.error().ToString() << '\n';
      return kExitFailure;
    }
    g.emplace(GestureReplay{std::move(*skel), {}, {}, std::nullopt, {}, 0, 0});
    auto mapper = TouchGestureMapper::Create(g->skeleton, std::move(*config));
    if (!mapper) {
      err << "posebridge replay: " << mapper.error().ToString() << '\n';
      return kExitFailure;
    }
    g->mapper.emplace(std::move(*mapper));
    g->pose = Pose::Rest(g->skeleton);
    g->models.resize(static_cast<size_t>(g->skeleton.num_joints()));
    const TouchAxes& axes = assembler.axes();
    double w = 300.0, h = 200.0;
    if (axes.has_mm() && axes.x.maximum > axes.x.minimum && axes.y.maximum > axes.y.minimum) {
      // In double: a hostile header's INT32_MIN..INT32_MAX would overflow.
      w = (double(axes.x.maximum) - double(axes.x.minimum)) / axes.x.resolution;
      h = (double(axes.y.maximum) - double(axes.y.minimum)) / axes.y.resolution;
    }
    g->camera = GestureCamera(g->skeleton, g->pose, w, h);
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
    if (g) {
      auto mapped = g->mapper->Update(*frame, assembler.axes(), g->pose, g->camera);
      if (!mapped) {
        err << "posebridge replay: " << path << ": frame " << frame->index << ": "
            << mapped.error().ToString() << '\n';
        return kExitFailure;
      }
      auto applied = ApplyPoseCommand(g->skeleton, g->pose, mapped->command, &g->camera);
      if (!applied) {
        err << "posebridge replay: " << path << ": frame " << frame->index << ": "
            << applied.error().ToString() << '\n';
        return kExitFailure;
      }
      g->pose = std::move(applied->pose);
      g->events += static_cast<int64_t>(mapped->events.size());
      if (!mapped->command.ik_targets.empty()) ++g->poses;
      if (!jsonl) continue;
      for (const GestureEvent& ge : mapped->events) {
        WriteJsonLine(out, GestureEventJson(ge, last_t, frame->index));
      }
      if (!mapped->command.ik_targets.empty()) {
        WriteJsonLine(out, PoseLine(g->skeleton, g->pose, last_t, frame->index, g->models));
      }
      if (!mapped->command.camera.empty()) {
        WriteJsonLine(out, CameraJson(g->camera, last_t, frame->index));
      }
      continue;
    }
    if (!jsonl) continue;
    Json contacts = Json::array();
    for (const TouchContact& c : frame->contacts) contacts.push_back(ContactJson(c, assembler.axes()));
    Json j{{"t", last_t}, {"frame", frame->index}, {"contacts", contacts},
           {"began", frame->began}, {"ended", frame->ended}, {"btn_touch", frame->btn_touch}};
    if (frame->tool_fingers > 0) j["tool_fingers"] = frame->tool_fingers;
    if (frame->resynced) j["resynced"] = true;
    WriteJsonLine(out, j);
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
    if (g) out << "; gestures: " << g->events << " events, " << g->poses << " poses";
    out << '\n';
  }
  return kExitOk;
}

}  // namespace pb::cli
