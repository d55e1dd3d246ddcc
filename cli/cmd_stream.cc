// The streaming subcommands: replay, record, capture.
#include <algorithm>
#include <type_traits>
#include <cmath>
#include <filesystem>
#include <ostream>

#include "cli/cli.h"
#include "cli/common.h"
#include "core/animation/key_pose_track.h"
#include "core/formats/anvil_annotation.h"
#include "core/formats/anvil_spec.h"
#include "core/formats/collada_writer.h"
#include "devices/calibration.h"
#include "devices/calibration_session.h"
#include "devices/device_uri.h"
#include "devices/filtered_device.h"
#include "devices/puppet_mapper.h"
#include "devices/steady_clock.h"
#include "protocols/hid/hid_recording.h"
#include "protocols/mapping/mapping_file.h"
#include "cli/touch_mix.h"
#include "devices/evdev_touch_device.h"
#include "devices/tuio_listener.h"
#include "simulators/open_device.h"

namespace pb::cli {
namespace {

constexpr const char* kReplayHelp = R"(usage: posebridge replay FILE|URI [--skeleton S] [--speed X | --fast] [--jsonl]
       posebridge replay TOUCH.evemu|TOUCH.yml [--desc DEVICE.desc] [--speed X | --fast] [--jsonl]
                         [--gestures[=CONFIG.json] [--skeleton S]]
       posebridge replay tuio:[udp://HOST:PORT] [--duration S] [--surface-mm W,H] [--jsonl]
                         [--gestures[=CONFIG.json] [--skeleton S]]
       posebridge replay PUPPET|URI --touch TOUCH.evemu|tuio:...|evdev:... [--mix ownership|last-writer|priority]
                         [--owner REGION=SOURCE,...] [--priority SOURCE=N,...] [--jsonl]
       posebridge replay evdev:/dev/input/eventN [--grab] [--duration S] [--jsonl]
                         [--gestures[=CONFIG.json] [--skeleton S]]

Plays a recorded puppet session (a hid-recorder .hid file, or any device
URI) through the decoder and forward kinematics. With --jsonl, prints one
JSON object per pose:
  {"t":s,"frame":n,"joints":{name:[w,x,y,z]},"positions":{name:[x,y,z]}}
t is seconds since the session start, frame counts poses from 0, joints are
local joint rotations and positions model-space joint positions in metres.
Without --jsonl, prints a summary with every fault the decoder detected.
Replays run in real time (--speed 1) unless --speed or --fast says
otherwise. --faults injects faults into a replay, e.g.
  --faults drop=0.01,dup=0.01,reorder=0.01,truncate=0.01,garbage=0.01,jump=2.5,disconnect=3,seed=7
(probabilities per report; jump and disconnect are times in seconds;
reconnect=T plugs the device back in at T, after a disconnect;
detach=T:JOINT and attach=T:JOINT pull a modular puppet's segment out at T,
with every joint below it, and plug it back in: the joints stay at rest
while they are out).
An unplugged live puppet is waited for and reopened by its serial number
when it returns; a replay comes back only with reconnect=T.

A board that is not a posebridge puppet (a joystick-class DIY encoder
board) plays through --mapping FILE (docs/devices/mapping-file.md).
Filtering: a per-DOF One Euro filter smooths the angles of live hardware
and of mapped boards (live or replayed); replays of posebridge-profile
recordings and the simulator are unfiltered, so they give back the recorded
angles exactly. --no-filter turns it off, --filter on; --filter-min-cutoff
HZ (default 1), --filter-beta B (Hz per rad/s, default 4) and
--filter-d-cutoff HZ (default 1) set it (and imply --filter).

Calibration (docs/devices/calibration.md): a live puppet gets the
calibration file that 'posebridge calibrate' stored for its serial, when
there is one. Recordings are raw; --calibration FILE calibrates a replay (or
any device), and --no-calibration turns the stored one off.

Touch recordings (evemu files: .evemu, .events, .event, docs/formats/evemu.md;
libinput record files: .yml, .yaml, docs/formats/libinput-record.md) replay
as multitouch frames instead. An events-only evemu file needs its device
description: --desc DEVICE.desc. Of a libinput recording with several
devices, the first multitouch one plays. With --jsonl, one JSON object per
frame (SYN_REPORT):
  {"t":s,"frame":n,"contacts":[{"id":i,"slot":s,"x":u,"y":u,"x_mm":mm,
   "y_mm":mm,"pressure":p}],"began":[ids],"ended":[ids],"btn_touch":b}
x and y are device units; x_mm, y_mm only when the device gives a
resolution; pressure and touch size only when it has them. Without
--jsonl, prints the frame and contact counts.

--gestures turns the fingers into poses (docs/devices/touch-gestures.md):
a hand under a finger is dragged (IK), pinched in depth or rolled, an elbow
swivels, empty space orbits, pans and zooms the view. CONFIG is the gesture
mapping (default: the built-in one, examples/touch-gestures.json); the
skeleton is --skeleton S (default: the default humanoid, in its rest pose),
shown from the front on a screen the size of the device (its resolution
gives the millimetres). With --jsonl, one line per gesture event
  {"t":s,"frame":n,"gesture":kind,"phase":p,"fingers":[ids],"handle":joint,
   "chain":c,"value":v,"x_mm":mm,"y_mm":mm}
then, for a frame that moved an arm, the pose line above (frame is the touch
frame's index), and for a frame that moved the view
  {"t":s,"frame":n,"camera":{"target":[x,y,z],"yaw_deg":a,"pitch_deg":a,
   "distance_m":d}}

A TUIO 1.1 source (docs/protocols/tuio.md) is live: tuio: listens on
udp://127.0.0.1:3333, tuio:udp://HOST:PORT elsewhere (0.0.0.0: every
interface; only loopback unless you say so). It runs until --duration
seconds have passed or Ctrl-C. Frames are the 2Dcur cursors, one line per
TUIO frame as above plus "source" (the tracker's name@address, or its
address); x and y are micrometres across the surface when --surface-mm
W,H gives its size (then also x_mm, y_mm), else 0..1048576, with x_norm and
y_norm 0..1 either way. --gestures works as for recordings, on a screen of
that size (default 300 x 200 mm). Bad datagrams and messages are warned
about on stderr and counted in the summary; listening goes on.

Several sources at once (docs/devices/several-sources.md): --touch
TOUCH.evemu [--desc D.desc] [--gestures=CONFIG] mixes a touch recording's
gestures into a puppet replay, frame by frame by time (both start at 0);
--touch tuio:... [--surface-mm W,H] or evdev:... [--grab] mixes a live
touch source into a live puppet or a paced replay, as its frames arrive.
--mix ownership (default: the arms follow the touch, the rest the puppet;
--owner l_arm=touch,body=puppet,... sets it), --mix last-writer (a region
follows whoever last moved it; a still puppet takes nothing back), or --mix
priority (--priority touch=1,puppet=0: the higher source active on a
region holds it). The pose lines are the mixed pose.

A live touchscreen or touchpad is evdev:/dev/input/eventN (read through
libevdev; 'posebridge devices' lists them). It prints the same lines as a
recording, until --duration or Ctrl-C; --grab takes it exclusively, so the
desktop does not act on the fingers too. After a SYN_DROPPED (the kernel's
buffer overflowed) the state is resynced through libevdev and that frame
carries "resynced":true.
)";

constexpr const char* kRecordHelp = R"(usage: posebridge record --device URI -o FILE.hid [--duration S]
       posebridge record --device evdev:/dev/input/eventN -o FILE.evemu [--duration S]

Writes every raw report of a device, with its report descriptor, to a
hid-recorder file that hid-tools' hid-replay also reads. Recording a replay
or the simulator copies its reports as fast as possible; recording hardware
runs until --duration seconds have passed or Ctrl-C. A board that is not a
posebridge puppet needs --mapping FILE to be opened; its reports are
recorded raw, unmapped and unfiltered.

A touchscreen (evdev:/dev/input/eventN) is recorded as an evemu 1.3 file
(docs/formats/evemu.md) that evemu-play and 'posebridge replay' read: its
description, then its events. After a SYN_DROPPED the file holds the
resync events libevdev computed, not the drop, so the replay gives the
same contacts. What was recorded is saved even when the device goes away.
)";

constexpr const char* kCaptureHelp = R"(usage: posebridge capture [--device URI | --replay FILE] -o OUT.anvil
         [--annotation IN.anvil | --video VIDEO] [--track T] [--element I]
         [--on-button | --at T1,T2,...] [--video-offset S] [--fps F]
         [--collada OUT.dae [--collada-form matrix|maya] [--collada-version 1.4.1|1.5]]
         [--skeleton S]
         [--speed X | --fast] [--duration S] [--json]

Captures key poses from a puppet into an ANVIL annotation: one key pose per
press of the puppet's capture button (--on-button, the default), or at the
given media times (--at). With --on-button, the puppet's undo button takes
back the last key of this session (the annotation is saved again at once;
keys that were in it before are never undone). A key's media time is the device time plus
--video-offset (default 0); its frame is round(time * fps) (--fps, default
25). Keys go into element I of track T (default track 'gesture'; default
element: a new one after the track's last index, spanning the keys).

Without --annotation a new annotation is made, with a spec (OUT.spec.xml)
that declares the track's TimestampedPose attribute and names --video as its
master video. --collada also writes
the interpolated animation, as one matrix per joint and frame, or with
--collada-form maya as Maya's translate / jointOrientZ/Y/X / rotateZ/Y/X
joint stack with animated angles, and with --collada-version 1.5 as COLLADA
1.5 that also carries the chains and joint limits (see 'posebridge export
--help'). Without --device or --replay, the built-in
virtual puppet session (sim:virtual-puppet) is used. Replays and the
simulator run as fast as possible unless --speed is given.

The annotation is saved (atomically) after every key, so that a crash or
a power cut loses no captured key. An unplugged puppet is waited for, and
reopened by its serial number when it returns; capture goes on. Ctrl-C ends
the capture, as does a device lost for another reason; --collada is written
at the end.

--mapping FILE reads a joystick-class DIY board through a mapping file;
--no-filter, --filter and --filter-min-cutoff/--filter-beta/--filter-d-cutoff
control the One Euro filter as for 'posebridge replay' (on by default for
hardware and mapped boards); --calibration FILE and --no-calibration as for
'posebridge replay' too.
)";

constexpr const char* kCalibrateHelp = R"(usage: posebridge calibrate --device URI [-o FILE.cal] [--speed X | --fast]

Calibrates a puppet's sensors, guided, one capture-button press per step
(docs/devices/calibration.md):
  1. hold the puppet still in the neutral pose (standing, arms down);
  2. for each DOF in turn, bend it alone by at least 10 degrees toward the
     wide side of its range (toward + when the range is symmetric): this
     finds its sign;
  3. move every joint through its whole range: this checks the ranges and
     turns on multi-turn unwrapping where a joint went past half a turn.
The undo button goes back a step. Prompts go to stderr, results to stdout.
The calibration is written when every step is done, atomically: an
interrupted calibration leaves the old file as it was.

A live puppet's calibration goes to the store, where capture and replay
find it by the device's serial number:
  $POSEBRIDGE_CALIBRATION_DIR, else $XDG_CONFIG_HOME/posebridge/calibration,
  else ~/.config/posebridge/calibration, as VVVV-PPPP-SERIAL.cal.
-o FILE writes elsewhere; recordings and simulators need it. Try it on the
simulated puppet with hand-glued sensors:
  posebridge calibrate --device sim:calibration-puppet -o puppet.cal
  posebridge replay sim:calibration-puppet --calibration puppet.cal --fast
)";

struct StreamOptions {
  std::string uri;
  ReplayOptions replay;
  bool is_hardware = false;
};

Result<StreamOptions> PickStream(const Args& args, const std::string& uri, bool fast_default) {
  StreamOptions s;
  s.uri = uri;
  auto parsed = ParseDeviceUri(uri);
  if (!parsed) return Fail(parsed.error());
  s.is_hardware = parsed->scheme == DeviceUri::Scheme::kHid ||
                  parsed->scheme == DeviceUri::Scheme::kHidraw;
  auto speed = args.GetDouble("--speed");
  if (!speed) return Fail(speed.error());
  if (args.Has("--fast") && speed->has_value()) {
    return Fail(ErrorCode::kInvalidArgument, "--fast and --speed exclude each other");
  }
  if (speed->has_value() && !(**speed > 0.0)) {
    return Fail(ErrorCode::kInvalidArgument, "--speed must be > 0");
  }
  s.replay.speed = speed->value_or(1.0);
  s.replay.fast = args.Has("--fast") || (fast_default && !speed->has_value());
  if (auto f = args.Get("--faults")) {
    if (s.is_hardware) {
      return Fail(ErrorCode::kInvalidArgument, "--faults applies to replays, not hardware");
    }
    auto plan = ParseFaultPlan(*f);
    if (!plan) return Fail(plan.error());
    s.replay.faults = *plan;
  }
  return s;
}

// --no-filter | --filter, --filter-min-cutoff HZ, --filter-beta B,
// --filter-d-cutoff HZ (any of the three implies --filter).
Result<FilterOptions> PickFilter(const Args& args) {
  FilterOptions f;
  bool tuned = false;
  for (auto [name, field] : {std::pair{"--filter-min-cutoff", &f.params.min_cutoff_hz},
                             std::pair{"--filter-beta", &f.params.beta},
                             std::pair{"--filter-d-cutoff", &f.params.d_cutoff_hz}}) {
    auto v = args.GetDouble(name);
    if (!v) return Fail(v.error());
    if (v->has_value()) {
      *field = **v;
      tuned = true;
    }
  }
  if (args.Has("--no-filter") && (args.Has("--filter") || tuned)) {
    return Fail(ErrorCode::kInvalidArgument, "--no-filter excludes --filter and --filter-*");
  }
  if (auto ok = ValidateOneEuroParams(f.params); !ok) return Fail(ok.error());
  if (args.Has("--no-filter")) f.mode = FilterMode::kOff;
  if (args.Has("--filter") || tuned) f.mode = FilterMode::kOn;
  return f;
}

// --calibration FILE | --no-calibration; otherwise the store's file for a
// live device (simulators/open_device.h).
Result<CalibrationChoice> PickCalibration(const Args& args) {
  CalibrationChoice c;
  if (args.Has("--no-calibration") && args.Has("--calibration")) {
    return Fail(ErrorCode::kInvalidArgument, "--no-calibration excludes --calibration");
  }
  if (auto f = args.Get("--calibration")) {
    c.mode = CalibrationChoice::Mode::kFile;
    c.file = *f;
  }
  if (args.Has("--no-calibration")) c.mode = CalibrationChoice::Mode::kOff;
  return c;
}

// The options of OpenDevice for a command: losses and returns of the device
// are told on `err`.
OpenOptions MakeOpenOptions(const StreamOptions& stream, const DeviceMapping* mapping,
                            FilterOptions filter, CalibrationChoice calibration, const char* cmd,
                            std::ostream& err) {
  OpenOptions o;
  o.replay = stream.replay;
  o.mapping = mapping;
  o.filter = std::move(filter);
  o.calibration = std::move(calibration);
  o.reconnect_options.notify = [&err, cmd](const std::string& message) {
    err << "posebridge " << cmd << ": " << message << '\n';
  };
  return o;
}

// --mapping FILE, with its joints checked against `skeleton` (when given).
Result<std::optional<DeviceMapping>> LoadMappingOption(const Args& args,
                                                       const pb::Skeleton* skeleton) {
  auto path = args.Get("--mapping");
  if (!path) return std::optional<DeviceMapping>();
  auto m = LoadMappingFile(*path);
  if (!m) return Fail(m.error());
  if (skeleton) {
    if (auto ok = CheckMappingJoints(*m, *skeleton); !ok) return Fail(ok.error());
  }
  return std::optional<DeviceMapping>(std::move(*m));
}

int Report(std::ostream& err, const char* cmd, const Error& e, int code = kExitFailure) {
  err << "posebridge " << cmd << ": " << e.ToString() << '\n';
  return code;
}

// Drives a device to its end, calling on_frame(frame, pose) for every pose
// (an on_frame that returns bool stops the stream by returning false).
// Returns the reason the stream ended: EndOfStream, a stop request, the
// duration, or the device's loss (as an error).
template <typename OnFrame>
Result<void> Pump(InputDevice& dev, const pb::Skeleton& skeleton, std::optional<double> duration_s,
                  OnFrame&& on_frame) {
  std::optional<PuppetMapper> mapper;
  uint32_t mapped_generation = 0;
  Pose pose;
  while (!StopRequested()) {
    auto ev = dev.Next(std::chrono::milliseconds(50));
    if (!ev) return Fail(ev.error());
    if (!ev->has_value()) continue;
    if (std::holds_alternative<EndOfStream>(**ev)) return {};
    if (auto* lost = std::get_if<DeviceLost>(&**ev)) return Fail(lost->error);
    const JointFrame& f = std::get<JointFrame>(**ev);
    if (duration_s && f.t_s > *duration_s) return {};
    if (!mapper || mapped_generation != f.layout_generation) {
      const PuppetLayout* layout = dev.joint_layout();
      if (!layout) continue;
      auto m = PuppetMapper::Create(skeleton, *layout);
      if (!m) return Fail(m.error());
      mapper = std::move(*m);
      mapped_generation = f.layout_generation;
    }
    if (!mapper->Apply(f.frame, &pose)) continue;
    if constexpr (std::is_same_v<decltype(on_frame(f, pose)), bool>) {
      if (!on_frame(f, pose)) return {};  // the consumer is done
    } else {
      on_frame(f, pose);
    }
  }
  return {};
}

std::string FaultSummary(const DeviceStats& s) {
  const PuppetDecoderStats& d = s.decoder;
  const uint64_t faults = d.malformed_reports + d.unknown_reports + d.out_of_range +
                          d.incomplete_frames + d.before_directory + d.duplicate_reports +
                          d.stale_reports + d.counter_jumps;
  std::string away =
      s.disconnects == 0
          ? std::string()
          : "; unplugged " + std::to_string(s.disconnects) + "x, back " +
                std::to_string(s.reconnects) + "x";
  if (d.joints_detached + d.joints_attached != 0) {
    away += "; segments: " + std::to_string(d.joints_detached) + " joints detached, " +
            std::to_string(d.joints_attached) + " attached";
  }
  if (faults == 0) return "no faults" + away;
  return std::to_string(d.malformed_reports) + " malformed, " +
         std::to_string(d.unknown_reports) + " unknown, " + std::to_string(d.out_of_range) +
         " out-of-range, " + std::to_string(d.duplicate_reports) + " duplicate, " +
         std::to_string(d.stale_reports) + " stale reports; " +
         std::to_string(d.incomplete_frames) + " incomplete frames, " +
         std::to_string(d.counter_jumps) + " counter jumps, " +
         std::to_string(d.frames_missing) + " frames missing; " +
         std::to_string(d.before_directory) + " frames before the joint directory" + away;
}

}  // namespace

int CmdReplay(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--skeleton", "--speed", "--faults", "--mapping", "--filter-min-cutoff",
                   "--filter-beta", "--filter-d-cutoff", "--desc", "--calibration", "--gestures",
                   "--duration", "--surface-mm", "--touch", "--mix", "--owner", "--priority"},
                  {"--fast", "--jsonl", "--help", "--filter", "--no-filter", "--no-calibration", "--grab"},
                  1};
  // --gestures[=CONFIG]: a bare --gestures is the built-in mapping.
  std::vector<std::string> argv2 = argv;
  for (std::string& a : argv2) {
    if (a == "--gestures") a = "--gestures=";
  }
  auto args = Args::Parse("replay", argv2, spec);
  if (!args) return Report(err, "replay", args.error(), kExitUsage);
  if (args->Has("--help")) {
    out << kReplayHelp;
    return kExitOk;
  }
  if (args->positional().empty()) {
    err << "posebridge replay: name a recording or device URI (see: posebridge replay --help)\n";
    return kExitUsage;
  }
  if (IsTuioUri(args->positional()[0])) {
    return ListenTuio(args->positional()[0], *args, out, err);
  }
  if (IsEvdevUri(args->positional()[0])) {
    return ReadEvdev(args->positional()[0], *args, out, err);
  }
  if (args->Has("--duration")) {
    err << "posebridge replay: --duration is for live touch input (replay tuio:... or "
           "evdev:...); a puppet replay ends with its recording, a live puppet with Ctrl-C\n";
    return kExitUsage;
  }
  if ((args->Has("--surface-mm") || args->Has("--grab")) && !args->Has("--touch")) {
    err << "posebridge replay: --surface-mm and --grab are for live touch input "
           "(tuio:..., evdev:...)\n";
    return kExitUsage;
  }
  if (IsTouchRecording(args->positional()[0])) {
    for (const char* opt : {"--touch", "--mix", "--owner", "--priority"}) {
      if (args->Has(opt)) {
        err << "posebridge replay: " << opt << " mixes touch into a puppet replay; "
            << args->positional()[0] << " is a touch recording\n";
        return kExitUsage;
      }
    }
    return ReplayTouch(args->positional()[0], *args, out, err);
  }
  const bool mixing = args->Has("--touch");
  if (args->Has("--desc") && !mixing) {
    err << "posebridge replay: --desc is for evemu touch recordings (.evemu, .events)\n";
    return kExitUsage;
  }
  if (args->Has("--gestures") && !mixing) {
    err << "posebridge replay: --gestures is for touch recordings (.evemu, .events, .yml)\n";
    return kExitUsage;
  }
  for (const char* opt : {"--mix", "--owner", "--priority"}) {
    if (args->Has(opt) && !mixing) {
      err << "posebridge replay: " << opt << " is for mixing a touch recording in (--touch FILE)\n";
      return kExitUsage;
    }
  }
  auto stream = PickStream(*args, args->positional()[0], false);
  if (!stream) return Report(err, "replay", stream.error(), kExitUsage);
  auto filter = PickFilter(*args);
  if (!filter) return Report(err, "replay", filter.error(), kExitUsage);
  auto calibration = PickCalibration(*args);
  if (!calibration) return Report(err, "replay", calibration.error(), kExitUsage);
  auto skel = LoadSkeleton(args->GetOr("--skeleton", "default"));
  if (!skel) return Report(err, "replay", skel.error());
  auto mapping = LoadMappingOption(*args, &*skel);
  if (!mapping) return Report(err, "replay", mapping.error());
  std::unique_ptr<TouchMix> mix;
  if (mixing) {
    auto created = TouchMix::Create(*args->Get("--touch"), *args, *skel);
    if (!created) {
      const bool usage = created.error().code == ErrorCode::kInvalidArgument &&
                         created.error().file.empty() &&
                         created.error().message.rfind("--", 0) == 0;
      return Report(err, "replay", created.error(), usage ? kExitUsage : kExitFailure);
    }
    mix = std::move(*created);
  }
  SteadyClock clock;
  InstallStopHandler();
  auto dev = OpenDevice(stream->uri, clock,
                        MakeOpenOptions(*stream, mapping->has_value() ? &**mapping : nullptr,
                                        *filter, *calibration, "replay", err));
  if (!dev) return Report(err, "replay", dev.error());
  const bool jsonl = args->Has("--jsonl");
  std::vector<Transform> models(static_cast<size_t>(skel->num_joints()));
  uint64_t poses = 0, presses = 0;
  double last_t = 0.0;
  std::optional<Error> mix_error;
  auto ended = Pump(**dev, *skel, std::nullopt, [&](const JointFrame& f, const Pose& puppet_pose) {
    const Pose* pose = &puppet_pose;
    if (mix) {
      auto mixed = mix->Puppet(puppet_pose, f.t_s);
      if (!mixed) {
        mix_error = mixed.error();
        return false;
      }
      pose = *mixed;
    }
    if (jsonl) WriteJsonLine(out, PoseLine(*skel, *pose, f.t_s, static_cast<int64_t>(poses), models));
    ++poses;
    if (f.buttons_pressed & puppet::kButtonCapture) ++presses;
    last_t = f.t_s;
    return true;
  });
  out.flush();
  if (mix_error) return Report(err, "replay", *mix_error);
  if (!ended) return Report(err, "replay", ended.error());
  if (!jsonl) {
    out << (*dev)->info().name << " (" << stream->uri << "): " << poses << " poses over "
        << last_t << " s, " << presses << " capture presses, "
        << FaultSummary((*dev)->stats())
        << ((*dev)->info().calibration.empty() ? ""
                                               : ", calibrated by " + (*dev)->info().calibration)
        << (dynamic_cast<const FilteredDevice*>(dev->get()) ? ", One Euro filter on" : "")
        << (mix ? mix->Summary() : "") << '\n';
  }
  return kExitOk;
}

int CmdRecord(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--device", "-o", "--duration", "--mapping"}, {"--help"}, 0};
  auto args = Args::Parse("record", argv, spec);
  if (!args) return Report(err, "record", args.error(), kExitUsage);
  if (args->Has("--help")) {
    out << kRecordHelp;
    return kExitOk;
  }
  if (!args->Has("--device") || !args->Has("-o")) {
    err << "posebridge record: needs --device URI and -o FILE (see: posebridge record --help)\n";
    return kExitUsage;
  }
  if (IsEvdevUri(*args->Get("--device"))) return RecordEvdev(*args->Get("--device"), *args, out, err);
  auto duration = args->GetDouble("--duration");
  if (!duration) return Report(err, "record", duration.error(), kExitUsage);
  auto stream = PickStream(*args, *args->Get("--device"), true);
  if (!stream) return Report(err, "record", stream.error(), kExitUsage);
  if (stream->is_hardware && !duration->has_value()) {
    err << "posebridge record: recording until Ctrl-C\n";
  }
  auto mapping = LoadMappingOption(*args, nullptr);
  if (!mapping) return Report(err, "record", mapping.error());
  SteadyClock clock;
  InstallStopHandler();
  // Reports are recorded raw: no filter.
  auto dev = OpenDevice(stream->uri, clock,
                        MakeOpenOptions(*stream, mapping->has_value() ? &**mapping : nullptr,
                                        FilterOptions{FilterMode::kOff, {}},
                                        CalibrationChoice{CalibrationChoice::Mode::kOff, {}, {}},
                                        "record", err));
  if (!dev) return Report(err, "record", dev.error());
  HidRecordedDevice rec_dev;
  const DeviceInfo& info = (*dev)->info();
  rec_dev.name = info.name;
  rec_dev.phys = info.phys;
  rec_dev.vendor_id = info.vendor_id;
  rec_dev.product_id = info.product_id;
  const auto desc = (*dev)->report_descriptor();
  rec_dev.report_descriptor.assign(desc.begin(), desc.end());
  bool over = false;
  (*dev)->SetReportTap([&](double t_s, std::span<const uint8_t> report) {
    if (*duration && t_s > **duration) {
      over = true;
      return;
    }
    rec_dev.reports.push_back(
        {static_cast<int64_t>(std::llround(t_s * 1e6)), {report.begin(), report.end()}});
  });
  Error lost;
  bool was_lost = false;
  while (!StopRequested() && !over) {
    auto ev = (*dev)->Next(std::chrono::milliseconds(50));
    if (!ev) return Report(err, "record", ev.error());
    if (!ev->has_value()) continue;
    if (std::holds_alternative<EndOfStream>(**ev)) break;
    if (auto* l = std::get_if<DeviceLost>(&**ev)) {
      lost = l->error;
      was_lost = true;
      break;
    }
  }
  HidRecording rec;
  rec.devices.push_back(std::move(rec_dev));
  const std::string path = *args->Get("-o");
  if (auto d = EnsureParentDir(path); !d) return Report(err, "record", d.error());
  if (auto saved = SaveHidRecording(path, rec); !saved) return Report(err, "record", saved.error());
  out << "wrote " << path << " (" << rec.devices[0].reports.size() << " reports)\n";
  if (was_lost) return Report(err, "record", lost);
  return kExitOk;
}

int CmdCapture(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--device", "--replay", "-o", "--annotation", "--video", "--track", "--element", "--at",
                   "--video-offset", "--fps", "--collada", "--collada-form", "--collada-version",
                   "--skeleton", "--speed",
                   "--duration",
                   "--faults", "--mapping", "--filter-min-cutoff", "--filter-beta",
                   "--filter-d-cutoff", "--calibration"},
                  {"--on-button", "--fast", "--json", "--help", "--filter", "--no-filter",
                   "--no-calibration"},
                  0};
  auto args = Args::Parse("capture", argv, spec);
  if (!args) return Report(err, "capture", args.error(), kExitUsage);
  if (args->Has("--help")) {
    out << kCaptureHelp;
    return kExitOk;
  }
  auto usage = [&](const std::string& m) {
    err << "posebridge capture: " << m << " (see: posebridge capture --help)\n";
    return kExitUsage;
  };
  if (!args->Has("-o")) return usage("needs -o OUT.anvil");
  if (args->Has("--device") && args->Has("--replay")) return usage("--device and --replay exclude each other");
  if (args->Has("--at") && args->Has("--on-button")) return usage("--at and --on-button exclude each other");
  if (args->Has("--collada-form") && !args->Has("--collada")) {
    return usage("--collada-form goes with --collada");
  }
  auto collada_form = ParseColladaTransformForm(args->GetOr("--collada-form", "matrix"));
  if (!collada_form) return usage("--collada-form: " + collada_form.error().message);
  if (args->Has("--collada-version") && !args->Has("--collada")) {
    return usage("--collada-version goes with --collada");
  }
  auto collada_version = ParseColladaVersion(args->GetOr("--collada-version", "1.4.1"));
  if (!collada_version) return usage("--collada-version: " + collada_version.error().message);
  std::string uri = "sim:virtual-puppet";
  if (auto d = args->Get("--device")) uri = *d;
  if (auto r = args->Get("--replay")) uri = "replay:" + *r;
  auto stream = PickStream(*args, uri, true);
  if (!stream) return usage(stream.error().message);
  auto fps = args->GetDouble("--fps");
  auto offset = args->GetDouble("--video-offset");
  auto duration = args->GetDouble("--duration");
  auto element_arg = args->GetInt("--element");
  for (const auto* r : {&fps, &offset, &duration}) {
    if (!*r) return usage(r->error().message);
  }
  if (!element_arg) return usage(element_arg.error().message);
  const double fps_v = fps->value_or(25.0);
  if (!(fps_v > 0.0)) return usage("--fps must be > 0");
  const double offset_s = offset->value_or(0.0);
  std::vector<double> at;
  if (auto a = args->Get("--at")) {
    auto list = ParseDoubleList("--at", *a);
    if (!list) return usage(list.error().message);
    at = std::move(*list);
    std::sort(at.begin(), at.end());
  }
  const std::string track = args->GetOr("--track", "gesture");
  const std::string skeleton_name = args->GetOr("--skeleton", "default");
  auto skel = LoadSkeleton(skeleton_name);
  if (!skel) return Report(err, "capture", skel.error());

  // Load the annotation first: a bad input file must fail before a session.
  const std::string out_path = *args->Get("-o");
  std::optional<AnvilAnnotation> doc;
  std::string spec_path;
  if (auto in = args->Get("--annotation")) {
    auto loaded = AnvilAnnotation::Load(*in);
    if (!loaded) return Report(err, "capture", loaded.error());
    doc = std::move(*loaded);
  } else {
    std::filesystem::path p(out_path);
    spec_path = (p.parent_path() / (p.stem().string() + ".spec.xml")).string();
    doc = AnvilAnnotation::Create(p.stem().string() + ".spec.xml", args->GetOr("--video", ""));
  }
  // The element the keys go into: the named one, or a new one after the
  // track's last index. Chosen once, so that every save writes the same one.
  int64_t element = 0;
  bool element_exists = false;
  for (const AnvilTrackInfo& t : doc->Tracks()) {
    if (t.name != track) continue;
    for (const AnvilElementInfo& e : t.elements) {
      element = std::max(element, e.index + 1);
      if (element_arg->has_value() && e.index == **element_arg) element_exists = true;
    }
  }
  if (element_arg->has_value()) element = **element_arg;
  // Every save starts from the annotation as it was read (in its encoding).
  const std::string original = doc->Serialize();
  bool spec_written = false;
  // Writes the annotation with `captured` merged into the element (and, the
  // first time, the new spec). Returns the keys as written.
  auto save_annotation = [&](const KeyPoseTrack& captured) -> Result<KeyPoseTrack> {
    auto d = AnvilAnnotation::Parse(original, args->GetOr("--annotation", out_path));
    if (!d) return Fail(d.error());
    KeyPoseTrack merged = captured;
    const double first = merged.keys().front().time_s, last = merged.keys().back().time_s;
    if (element_exists) {
      auto existing = d->ReadKeyPoses(*skel, track, element);
      if (existing) {
        for (const KeyPose& k : existing->keys()) {
          const bool replaced = std::any_of(merged.keys().begin(), merged.keys().end(),
                                            [&](const KeyPose& n) { return n.time_s == k.time_s; });
          if (!replaced) (void)merged.Insert(*skel, k);
        }
      } else if (existing.error().code != ErrorCode::kNotFound) {
        return Fail(existing.error());
      }
    } else if (auto added = d->AddElement(track, element, first, last); !added) {
      return Fail(added.error());
    }
    if (auto w = d->WriteKeyPoses(*skel, track, element, merged); !w) return Fail(w.error());
    if (auto dir = EnsureParentDir(out_path); !dir) return Fail(dir.error());
    if (!spec_path.empty() && !spec_written) {
      if (auto sp = AnvilSpec::MakePoseSpec(track, skeleton_name).Save(spec_path); !sp) {
        return Fail(sp.error());
      }
      spec_written = true;
    }
    if (auto sv = d->Save(out_path); !sv) return Fail(sv.error());
    return merged;
  };

  auto filter = PickFilter(*args);
  if (!filter) return usage(filter.error().message);
  auto calibration = PickCalibration(*args);
  if (!calibration) return usage(calibration.error().message);
  auto mapping = LoadMappingOption(*args, &*skel);
  if (!mapping) return Report(err, "capture", mapping.error());
  SteadyClock clock;
  InstallStopHandler();
  auto dev = OpenDevice(stream->uri, clock,
                        MakeOpenOptions(*stream, mapping->has_value() ? &**mapping : nullptr,
                                        *filter, *calibration, "capture", err));
  if (!dev) return Report(err, "capture", dev.error());

  KeyPoseTrack keys;
  std::vector<std::string> problems;
  std::optional<Error> autosave_failed;
  std::vector<double> captured_order;  // this session's key times, as captured
  size_t undone = 0;
  bool saved_once = false;
  // Saved at once after every change: a crash or a power cut loses nothing.
  auto autosave = [&](const char* what) {
    Result<void> ok;
    if (!keys.empty()) {
      auto saved = save_annotation(keys);
      if (!saved) ok = Fail(saved.error());
    } else if (saved_once) {
      // Every key of the session undone: the annotation as it was read.
      auto d = AnvilAnnotation::Parse(original, args->GetOr("--annotation", out_path));
      ok = d ? d->Save(out_path) : Fail(d.error());
    }
    if (ok) {
      saved_once = saved_once || !keys.empty();
    } else if (!autosave_failed) {
      autosave_failed = ok.error();
      err << "posebridge capture: cannot save " << what << ": " << autosave_failed->ToString()
          << '\n';
    }
  };
  auto add_key = [&](double time_s, const Pose& pose) {
    KeyPose k{time_s, static_cast<int64_t>(std::llround(time_s * fps_v)), pose};
    if (auto r = keys.Insert(*skel, std::move(k)); !r) {
      problems.push_back(r.error().message);
      return;
    }
    captured_order.push_back(time_s);
    autosave("the key just captured");
  };
  auto undo_key = [&](double t) {
    char buf[96];
    if (captured_order.empty()) {
      std::snprintf(buf, sizeof buf, "undo at t=%.2f s: no key of this session to undo", t);
      err << "posebridge capture: " << buf << '\n';
      return;
    }
    const double time_s = captured_order.back();
    captured_order.pop_back();
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keys.keys()[i].time_s == time_s) {
        keys.Remove(i);
        break;
      }
    }
    ++undone;
    std::snprintf(buf, sizeof buf, "undo at t=%.2f s: took back the key at %.2f s", t, time_s);
    err << "posebridge capture: " << buf << '\n';
    autosave("after the undo");
  };
  // --at: the pose of the frame nearest to each requested time.
  size_t next_at = 0;
  std::optional<std::pair<double, Pose>> previous;
  auto ended = Pump(**dev, *skel, *duration, [&](const JointFrame& f, const Pose& pose) {
    const double t = offset_s + f.t_s;
    if (at.empty()) {
      if (f.buttons_pressed & puppet::kButtonCapture) add_key(t, pose);
      if (f.buttons_pressed & puppet::kButtonUndo) undo_key(t);
      return;
    }
    while (next_at < at.size() && at[next_at] <= t) {
      const bool use_prev = previous && (at[next_at] - previous->first) < (t - at[next_at]);
      add_key(at[next_at], use_prev ? previous->second : pose);
      ++next_at;
    }
    previous = std::make_pair(t, pose);
  });
  if (!at.empty() && previous) {
    // Times after the last frame take its pose when within half a second.
    for (; next_at < at.size() && at[next_at] <= previous->first + 0.5; ++next_at) {
      add_key(at[next_at], previous->second);
    }
  }
  if (autosave_failed) return Report(err, "capture", *autosave_failed);
  const bool lost = !ended.has_value();
  if (lost) err << "posebridge capture: " << ended.error().ToString() << '\n';
  for (const std::string& p : problems) err << "posebridge capture: " << p << '\n';
  if (!at.empty() && next_at < at.size()) {
    err << "posebridge capture: " << (at.size() - next_at)
        << " --at time(s) lie after the end of the session, from " << at[next_at] << " s\n";
  }
  if (keys.empty() && undone > 0) {
    err << "posebridge capture: every key captured was undone (" << undone << "); " << out_path
        << " holds the annotation as it was before\n";
    return kExitFailure;
  }
  if (keys.empty()) {
    err << "posebridge capture: no key pose was captured"
        << (at.empty() ? " (the capture button was never pressed)" : "")
        << "; nothing was written\n";
    return kExitFailure;
  }

  // The final save: --at keys come only now, and it is done in any case.
  auto written = save_annotation(keys);
  if (!written) return Report(err, "capture", written.error());
  keys = std::move(*written);
  if (auto d = EnsureParentDir(args->GetOr("--collada", "")); !d) {
    return Report(err, "capture", d.error());
  }
  std::optional<std::string> collada = args->Get("--collada");
  if (collada) {
    ColladaExportOptions opts;
    opts.fps = fps_v;
    opts.transform_form = *collada_form;
    opts.version = *collada_version;
    opts.source_comment = out_path + " track '" + track + "' element " + std::to_string(element);
    if (auto s = SaveColladaAnimation(*collada, *skel, keys, opts); !s) {
      return Report(err, "capture", s.error());
    }
  }

  if (args->Has("--json")) {
    Json j;
    j["device"] = stream->uri;
    j["annotation"] = out_path;
    if (!spec_path.empty()) j["spec"] = spec_path;
    if (collada) j["collada"] = *collada;
    j["track"] = track;
    j["element"] = element;
    Json times = Json::array();
    for (const KeyPose& k : keys.keys()) times.push_back({{"t", k.time_s}, {"frame", k.frame}});
    j["keys"] = std::move(times);
    j["undone"] = undone;
    j["device_faults"] = FaultSummary((*dev)->stats());
    out << j.dump(2) << '\n';
  } else {
    out << "captured " << keys.size() << " key poses from " << stream->uri << " at";
    char buf[32];
    for (const KeyPose& k : keys.keys()) {
      std::snprintf(buf, sizeof buf, " %.2f", k.time_s);
      out << buf;
    }
    out << " s (" << FaultSummary((*dev)->stats()) << ")";
    if (undone > 0) out << "; " << undone << " undone";
    out << '\n';
    out << "wrote " << out_path << " (track '" << track << "', element " << element << ")\n";
    if (!spec_path.empty()) out << "wrote " << spec_path << " (the ANVIL spec it refers to)\n";
    if (collada) {
      out << "wrote " << *collada << " (COLLADA " << ColladaVersionName(*collada_version)
          << " animation at " << fps_v << " fps)\n";
    }
  }
  return lost ? kExitFailure : kExitOk;
}

int CmdCalibrate(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--device", "-o", "--speed"}, {"--fast", "--help"}, 0};
  auto args = Args::Parse("calibrate", argv, spec);
  if (!args) return Report(err, "calibrate", args.error(), kExitUsage);
  if (args->Has("--help")) {
    out << kCalibrateHelp;
    return kExitOk;
  }
  auto usage = [&](const std::string& m) {
    err << "posebridge calibrate: " << m << " (see: posebridge calibrate --help)\n";
    return kExitUsage;
  };
  if (!args->Has("--device")) return usage("needs --device URI");
  auto stream = PickStream(*args, *args->Get("--device"), true);
  if (!stream) return usage(stream.error().message);
  std::string path;
  if (auto o = args->Get("-o")) path = *o;
  if (path.empty() && !stream->is_hardware) {
    return usage("a recording or simulator has no place in the store: give -o FILE.cal");
  }
  SteadyClock clock;
  InstallStopHandler();
  // Calibration needs the raw readings: no calibration, no filter.
  auto dev = OpenDevice(stream->uri, clock,
                        MakeOpenOptions(*stream, nullptr, FilterOptions{FilterMode::kOff, {}},
                                        CalibrationChoice{CalibrationChoice::Mode::kOff, {}, {}},
                                        "calibrate", err));
  if (!dev) return Report(err, "calibrate", dev.error());
  const DeviceInfo& info = (*dev)->info();
  if (path.empty()) {
    path = CalibrationPathFor(CalibrationStoreDir(), info.vendor_id, info.product_id, info.serial);
    if (path.empty()) {
      return usage("no calibration store: set POSEBRIDGE_CALIBRATION_DIR or HOME, or give -o");
    }
  }
  std::optional<CalibrationSession> session;
  auto prompt = [&] {
    err << "[" << session->step_index() + 1 << "/" << session->step_count() << "] "
        << session->step().prompt << '\n';
  };
  uint64_t rejected = 0;
  while (!StopRequested() && !(session && session->done())) {
    auto ev = (*dev)->Next(std::chrono::milliseconds(50));
    if (!ev) return Report(err, "calibrate", ev.error());
    if (!ev->has_value()) continue;
    if (std::holds_alternative<EndOfStream>(**ev)) break;
    if (auto* lost = std::get_if<DeviceLost>(&**ev)) {
      err << "posebridge calibrate: " << lost->error.ToString() << '\n';
      break;
    }
    const JointFrame& f = std::get<JointFrame>(**ev);
    if (!session) {
      const PuppetLayout* layout = (*dev)->joint_layout();
      if (!layout) continue;
      auto created = CalibrationSession::Create(*layout);
      if (!created) return Report(err, "calibrate", created.error());
      session = std::move(*created);
      err << "calibrating " << info.name << " (" << stream->uri << "), "
          << layout->dofs.size() << " DOFs\n";
      prompt();
    }
    auto event = session->Feed(f);
    if (!event) return Report(err, "calibrate", event.error());
    if (!event->has_value()) continue;
    using Kind = CalibrationEvent::Kind;
    if ((*event)->kind == Kind::kRejected) {
      ++rejected;
      err << "  not taken: " << (*event)->message << '\n';
    } else {
      err << "  " << (*event)->message << '\n';
      if (!session->done()) prompt();
    }
  }
  if (!session || !session->done()) {
    err << "posebridge calibrate: the calibration was not completed";
    if (session) {
      err << " (at step " << session->step_index() + 1 << " of " << session->step_count()
          << ": " << session->step().prompt << ")";
    } else {
      err << " (no frame with the joint directory came)";
    }
    err << "; nothing was written\n";
    return kExitFailure;
  }
  auto calibration = session->Finish(info);
  if (!calibration) return Report(err, "calibrate", calibration.error());
  if (auto d = EnsureParentDir(path); !d) return Report(err, "calibrate", d.error());
  const std::vector<std::string> comment = {
      "posebridge calibration of " + info.name + " (" + stream->uri + ")",
      "written by 'posebridge calibrate'; format: docs/devices/calibration.md"};
  if (auto saved = SaveCalibration(path, *calibration, comment); !saved) {
    return Report(err, "calibrate", saved.error());
  }
  int reversed = 0, unwrapped = 0;
  for (const DofCalibration& d : calibration->dofs) {
    reversed += d.sign < 0;
    unwrapped += d.unwrap;
  }
  out << "wrote " << path << " (" << calibration->dofs.size() << " DOFs: " << reversed
      << " reversed, " << unwrapped << " multi-turn; " << rejected << " step(s) retried)\n";
  for (const std::string& w : session->warnings()) out << "  check: " << w << '\n';
  return kExitOk;
}

}  // namespace pb::cli
