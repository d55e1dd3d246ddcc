#include "cli/cli.h"

#include <cctype>
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>

#include "cli/common.h"
#include "core/formats/collada_geometry.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "devices/evdev_touch_device.h"
#include "devices/tuio_listener.h"
#ifdef PB_WITH_HIDAPI
#include "devices/hidapi_puppet_device.h"
#endif

namespace pb::cli {
namespace {

constexpr const char* kVersion = "0.1.0";

constexpr const char* kUsage = R"(usage: posebridge COMMAND [OPTIONS]

Pose a 3D skeleton for ANVIL annotations with a tangible puppet.

commands:
  capture    record key poses from a puppet (or a replay) into an ANVIL file
  replay     play a puppet session, a touch recording or a live TUIO source;
             --jsonl prints one pose (or touch frame) a line
  record     write a device's reports to a hid-recorder file
  calibrate  find a puppet's sensor offsets, signs and ranges, guided
  sample     interpolate an annotation's key poses; --jsonl prints poses
  complexity score how much an annotation's key poses move (K = T + R)
  export     export key poses as COLLADA or BVH, or an annotation as ELAN EAF
  import     read an ELAN EAF document into an ANVIL annotation
  render     draw one pose as a PNG image (offscreen, no display needed)
  skeleton   show a skeleton's joints and chains
  ik         place a chain's end effector on a target (inverse kinematics)
  devices    list puppets, touchscreens, simulators and (--tuio) TUIO sources

Run 'posebridge COMMAND --help' for a command's options.
Device URIs: hid:VID:PID[:SERIAL], hidraw:/dev/hidrawN, replay:FILE, sim:virtual-puppet,
             sim:calibration-puppet, tuio:[udp://HOST:PORT],
             evdev:/dev/input/eventN (touch, for replay)
)";

constexpr const char* kSkeletonHelp = R"(usage: posebridge skeleton default|FILE.dae|FILE.zae [--json]

Prints the joints (name, parent, rest local transform, rest model position)
and the kinematic chains of a skeleton. Lengths in metres, rotations as
w,x,y,z quaternions, Y up. For a .dae file also the meshes it places
(rigid on a joint or skinned; docs/formats/collada-geometry.md) with their
vertex and triangle counts.
)";

constexpr const char* kDevicesHelp = R"(usage: posebridge devices [--json] [--tuio[=URI] [--listen S]]

Lists the HID devices this machine sees (marking those that speak the
posebridge puppet profile), the multitouch screens and touchpads under
/dev/input (evdev:... URIs; nodes it may not read are named in a note), and
the built-in simulators.

--tuio also listens for TUIO 1.1 trackers for S seconds (default 1) on URI
(default tuio:udp://127.0.0.1:3333; docs/protocols/tuio.md) and lists each
source it heard, with its frames and cursors. A TUIO tracker only shows up
while it sends.
)";

}  // namespace

// A joint limit for --json: type, then its axes and ranges in degrees.
Json LimitJson(const JointLimit& l) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  auto vec = [](const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); };
  switch (l.type) {
    case JointType::kFree: return {{"type", "free"}};
    case JointType::kHinge:
      return {{"type", "hinge"}, {"axis", vec(l.hinge_axis)}, {"min_deg", l.min_rad * kDeg},
              {"max_deg", l.max_rad * kDeg}};
    case JointType::kBall:
      return {{"type", "ball"},
              {"twist_axis", vec(l.twist_axis)},
              {"swing_axis_a", vec(l.swing_axis_a)},
              {"swing_a_deg", {-l.swing_a_neg_rad * kDeg, l.swing_a_pos_rad * kDeg}},
              {"swing_b_deg", {-l.swing_b_neg_rad * kDeg, l.swing_b_pos_rad * kDeg}},
              {"twist_deg", {l.twist_min_rad * kDeg, l.twist_max_rad * kDeg}}};
  }
  return {{"type", "free"}};
}

// The same for the text listing, e.g. "hinge (0 0 1) -160..160 deg".
std::string LimitText(const JointLimit& l) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  char text[160];
  switch (l.type) {
    case JointType::kFree: return "free";
    case JointType::kHinge:
      std::snprintf(text, sizeof text, "hinge (%.3g %.3g %.3g) %.4g..%.4g deg", l.hinge_axis.x(),
                    l.hinge_axis.y(), l.hinge_axis.z(), l.min_rad * kDeg, l.max_rad * kDeg);
      return text;
    case JointType::kBall:
      std::snprintf(text, sizeof text, "ball, swing %.4g..%.4g / %.4g..%.4g, twist %.4g..%.4g deg",
                    -l.swing_a_neg_rad * kDeg, l.swing_a_pos_rad * kDeg, -l.swing_b_neg_rad * kDeg,
                    l.swing_b_pos_rad * kDeg, l.twist_min_rad * kDeg, l.twist_max_rad * kDeg);
      return text;
  }
  return "free";
}

int CmdSkeleton(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{}, {"--json", "--help"}, 1};
  auto args = Args::Parse("skeleton", argv, spec);
  if (!args) {
    err << "posebridge skeleton: " << args.error().ToString() << '\n';
    return kExitUsage;
  }
  if (args->Has("--help")) {
    out << kSkeletonHelp;
    return kExitOk;
  }
  if (args->positional().empty()) {
    err << "posebridge skeleton: name a skeleton, e.g. 'posebridge skeleton default'\n";
    return kExitUsage;
  }
  const std::string name = args->positional()[0];
  std::vector<std::string> notes;
  auto skel = LoadSkeleton(name, &notes);
  if (!skel) {
    err << "posebridge skeleton: " << skel.error().ToString() << '\n';
    return kExitFailure;
  }
  for (const std::string& n : notes) err << "posebridge skeleton: note: " << n << '\n';
  const pb::Skeleton& s = *skel;
  std::vector<Transform> models(static_cast<size_t>(s.num_joints()));
  (void)LocalToModel(s, Pose::Rest(s), models);
  // The meshes of a .dae (a .zae is not unzipped a second time here).
  std::string lower = name;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool dae = lower.size() > 4 && lower.compare(lower.size() - 4, 4, ".dae") == 0;
  std::optional<Result<ColladaGeometry>> geometry;
  if (dae) geometry = LoadColladaGeometry(name);
  int64_t rigid = 0, skinned = 0, vertices = 0, triangles = 0;
  if (geometry && *geometry) {
    for (const ColladaMesh& m : (*geometry)->meshes) {
      ++(m.kind == ColladaMeshKind::kRigid ? rigid : skinned);
      vertices += static_cast<int64_t>(m.positions.size());
      triangles += static_cast<int64_t>(m.triangles.size() / 3);
    }
  }
  if (args->Has("--json")) {
    Json j;
    j["name"] = name;
    j["units"] = {{"length", "m"}, {"up_axis", "Y"}};
    Json joints = Json::array();
    for (int i = 0; i < s.num_joints(); ++i) {
      const auto u = static_cast<size_t>(i);
      const Transform& r = s.rest_locals()[u];
      Json jj;
      jj["name"] = s.name(i);
      jj["parent"] = s.parent(i) < 0 ? Json(nullptr) : Json(s.name(s.parent(i)));
      jj["rest_local"] = {
          {"translation", {r.translation_m.x(), r.translation_m.y(), r.translation_m.z()}},
          {"rotation", {r.rotation.w(), r.rotation.x(), r.rotation.y(), r.rotation.z()}}};
      const Vec3& p = models[u].translation_m;
      jj["rest_model_position"] = {p.x(), p.y(), p.z()};
      jj["limit"] = LimitJson(s.limits()[u]);
      joints.push_back(std::move(jj));
    }
    j["joints"] = std::move(joints);
    Json chains = Json::array();
    for (const Chain& c : s.chains()) {
      Json names = Json::array();
      for (int jt : c.joints) names.push_back(s.name(jt));
      chains.push_back({{"name", c.name}, {"joints", std::move(names)}});
    }
    j["chains"] = std::move(chains);
    if (geometry && *geometry) {
      j["meshes"] = {{"count", rigid + skinned},
                     {"rigid", rigid},
                     {"skinned", skinned},
                     {"vertices", vertices},
                     {"triangles", triangles}};
    } else if (geometry) {
      j["meshes"] = nullptr;
      j["meshes_error"] = geometry->error().ToString();
    }
    out << j.dump(2) << '\n';
    return kExitOk;
  }
  out << "skeleton '" << name << "': " << s.num_joints() << " joints (metres, Y up)\n";
  char line[160];
  for (int i = 0; i < s.num_joints(); ++i) {
    const Vec3& p = models[static_cast<size_t>(i)].translation_m;
    std::snprintf(line, sizeof line, "  %-12s parent %-12s rest position %7.3f %7.3f %7.3f  ",
                  s.name(i).c_str(), s.parent(i) < 0 ? "-" : s.name(s.parent(i)).c_str(),
                  p.x(), p.y(), p.z());
    out << line << LimitText(s.limits()[static_cast<size_t>(i)]) << '\n';
  }
  for (const Chain& c : s.chains()) {
    out << "  chain " << c.name << ":";
    for (int jt : c.joints) out << ' ' << s.name(jt);
    out << '\n';
  }
  if (geometry && *geometry) {
    out << "meshes: " << rigid + skinned << " (" << rigid << " rigid, " << skinned
        << " skinned), " << vertices << " vertices, " << triangles << " triangles\n";
  } else if (geometry) {
    out << "meshes: not read: " << geometry->error().ToString() << '\n';
  }
  return kExitOk;
}

// The TUIO sources heard on `uri` within `seconds`, as device entries.
Result<std::vector<Json>> ListTuioSources(const std::string& uri, double seconds) {
  auto endpoint = ParseTuioUri(uri);
  if (!endpoint) return Fail(endpoint.error());
  auto listener = TuioListener::Open(*endpoint);
  if (!listener) return Fail(listener.error());
  std::map<std::string, std::pair<int64_t, std::set<int64_t>>> heard;  // frames, contacts
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(seconds));
  while (std::chrono::steady_clock::now() < end) {
    auto frames = (*listener)->Poll(std::chrono::milliseconds(20));
    if (!frames) return Fail(frames.error());
    for (const TuioFrame& f : *frames) {
      auto& [count, contacts] = heard[f.source];
      ++count;
      contacts.insert(f.frame.began.begin(), f.frame.began.end());
    }
  }
  std::vector<Json> list;
  for (const std::string& source : (*listener)->decoder().sources()) {
    const auto& [count, contacts] = heard[source];
    list.push_back({{"uri", "tuio:" + (*listener)->address()},
                    {"kind", "tuio"},
                    {"name", source},
                    {"frames", count},
                    {"cursors", contacts.size()},
                    {"simulated", false}});
  }
  return list;
}

int CmdDevices(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--tuio", "--listen"}, {"--json", "--help"}, 0};
  std::vector<std::string> argv2 = argv;
  for (std::string& a : argv2) {
    if (a == "--tuio") a = "--tuio=";  // bare: the default endpoint
  }
  auto args = Args::Parse("devices", argv2, spec);
  if (!args) {
    err << "posebridge devices: " << args.error().ToString() << '\n';
    return kExitUsage;
  }
  if (args->Has("--help")) {
    out << kDevicesHelp;
    return kExitOk;
  }
  Json list = Json::array();
  list.push_back({{"uri", "sim:virtual-puppet"},
                  {"kind", "puppet"},
                  {"name", "posebridge virtual puppet (built-in wave session)"},
                  {"simulated", true}});
  list.push_back({{"uri", "sim:calibration-puppet"},
                  {"kind", "puppet"},
                  {"name", "posebridge virtual puppet (uncalibrated sensors, guided calibration)"},
                  {"simulated", true}});
  std::string hid_note;
#ifdef PB_WITH_HIDAPI
  auto hid = ListHidDevices();
  if (!hid) {
    hid_note = hid.error().ToString();
  } else {
    for (const HidDeviceListing& d : *hid) {
      list.push_back({{"uri", d.uri},
                      {"kind", d.is_puppet ? "puppet" : "hid"},
                      {"name", d.name},
                      {"path", d.path},
                      {"serial", d.serial},
                      {"simulated", false}});
    }
  }
#else
  hid_note = "built without hidapi: real puppets are not listed";
#endif
  std::string evdev_note;
  auto touch = ListEvdevTouchDevices();
  if (!touch) {
    evdev_note = touch.error().ToString();
  } else {
    for (const EvdevListing& t : touch->devices) {
      list.push_back({{"uri", t.uri},
                      {"kind", t.direct ? "touchscreen" : "touchpad"},
                      {"name", t.name},
                      {"simulated", false}});
    }
    for (const std::string& why : touch->unreadable) {
      evdev_note += (evdev_note.empty() ? "" : "; ") + why;
    }
  }
  std::string tuio_note;
  auto listen = args->GetDouble("--listen");
  if (!listen) {
    err << "posebridge devices: " << listen.error().message << '\n';
    return kExitUsage;
  }
  if (listen->has_value() && !args->Has("--tuio")) {
    err << "posebridge devices: --listen is for --tuio\n";
    return kExitUsage;
  }
  if (listen->has_value() && !(**listen > 0.0 && **listen <= 3600.0)) {
    err << "posebridge devices: --listen wants seconds above 0 and at most 3600\n";
    return kExitUsage;
  }
  if (args->Has("--tuio")) {
    std::string uri = args->GetOr("--tuio", "");
    if (uri.empty()) uri = "tuio:";
    if (!IsTuioUri(uri)) {
      err << "posebridge devices: --tuio=" << uri << ": not a tuio: URI\n";
      return kExitUsage;
    }
    const double seconds = listen->value_or(1.0);
    auto sources = ListTuioSources(uri, seconds);
    if (!sources) {
      err << "posebridge devices: " << sources.error().ToString() << '\n';
      return kExitFailure;
    }
    for (Json& j : *sources) list.push_back(std::move(j));
    if (sources->empty()) {
      std::ostringstream note;
      note << "no TUIO source heard on " << uri << " in " << seconds << " s";
      tuio_note = note.str();
    }
  }
  if (args->Has("--json")) {
    Json j{{"devices", list}};
    if (!hid_note.empty()) j["note"] = hid_note;
    if (!tuio_note.empty()) j["tuio_note"] = tuio_note;
    if (!evdev_note.empty()) j["evdev_note"] = evdev_note;
    out << j.dump(2) << '\n';
    return kExitOk;
  }
  for (const Json& d : list) {
    out << d["uri"].get<std::string>() << "\t" << d["kind"].get<std::string>() << "\t"
        << d["name"].get<std::string>() << '\n';
  }
  if (!hid_note.empty()) out << "note: " << hid_note << '\n';
  if (!tuio_note.empty()) out << "note: " << tuio_note << '\n';
  if (!evdev_note.empty()) out << "note: " << evdev_note << '\n';
  return kExitOk;
}

int Run(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  if (argv.empty() || argv[0] == "--help" || argv[0] == "-h" || argv[0] == "help") {
    if (argv.size() >= 2) return Run({argv[1], "--help"}, out, err);
    out << kUsage;
    return argv.empty() ? kExitUsage : kExitOk;
  }
  if (argv[0] == "--version") {
    out << "posebridge " << kVersion << '\n';
    return kExitOk;
  }
  const std::string cmd = argv[0];
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (cmd == "skeleton") return CmdSkeleton(rest, out, err);
  if (cmd == "devices") return CmdDevices(rest, out, err);
  if (cmd == "replay") return CmdReplay(rest, out, err);
  if (cmd == "record") return CmdRecord(rest, out, err);
  if (cmd == "capture") return CmdCapture(rest, out, err);
  if (cmd == "sample") return CmdSample(rest, out, err);
  if (cmd == "export") return CmdExport(rest, out, err);
  if (cmd == "import") return CmdImport(rest, out, err);
  if (cmd == "complexity") return CmdComplexity(rest, out, err);
  if (cmd == "ik") return CmdIk(rest, out, err);
  if (cmd == "calibrate") return CmdCalibrate(rest, out, err);
  if (cmd == "render") return CmdRender(rest, out, err);
  err << "posebridge: unknown command '" << cmd << "' (see: posebridge --help)\n";
  return kExitUsage;
}

}  // namespace pb::cli
