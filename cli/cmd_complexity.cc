// The `complexity` subcommand: pose complexity K = T + R of annotated key
// poses (core/animation/pose_complexity.h).
#include <cstdio>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "cli/common.h"
#include "core/animation/interpolation.h"
#include "core/animation/pose_complexity.h"
#include "core/formats/anvil_annotation.h"

namespace pb::cli {
namespace {

constexpr const char* kComplexityHelp = R"(usage: posebridge complexity A.anvil --track T [--element I]
         [--interpolation slerp|nlerp|spline] [--from-rest] [--skeleton S] [--json]

Scores how much the key poses of each element of track T (or of element I
only) move the body, with the measure of the original ANVIL pose-annotation
evaluation, K = T + R:
  T = mean end-effector path length (m) x number of effectors moved
  R = mean joint rotation angle (rad) x number of joints changed
Effectors are the skeleton's chain end effectors (hands, feet); the means
run over all effectors and over all movable joints (every joint but the
root); paths and angles are measured along the interpolated motion from the
first key to the last (--interpolation, default slerp), sampled every 5 ms.
An effector counts as moved beyond 1 cm of path, a joint as changed beyond
1 degree of turn. K adds metres and radians as plain numbers.
--from-rest starts the motion at the skeleton's rest pose, so a one-key
element is scored as the effort of posing it from rest (the original
per-pose measure). Elements without key poses are listed as skipped.
(docs/kinematics/interpolation.md, "Pose complexity")
)";

int Usage(std::ostream& err, const std::string& m) {
  err << "posebridge complexity: " << m << " (see: posebridge complexity --help)\n";
  return kExitUsage;
}

struct Scored {
  int64_t index = 0;
  size_t keys = 0;
  std::optional<double> start_s, end_s;
  PoseComplexity c;
};

struct Skipped {
  int64_t index = 0;
  std::string reason;
};

Json ElementJson(const Scored& s) {
  Json j;
  j["index"] = s.index;
  j["keys"] = s.keys;
  if (s.start_s) j["start_s"] = *s.start_s;
  if (s.end_s) j["end_s"] = *s.end_s;
  j["K"] = s.c.k;
  j["T_m"] = s.c.t_m;
  j["R_rad"] = s.c.r_rad;
  j["mean_effector_path_m"] = s.c.mean_effector_path_m;
  j["effectors"] = s.c.effectors;
  j["effectors_moved"] = s.c.effectors_moved;
  j["mean_joint_angle_rad"] = s.c.mean_joint_angle_rad;
  j["movable_joints"] = s.c.movable_joints;
  j["joints_changed"] = s.c.joints_changed;
  Json paths = Json::object();
  for (const EffectorPath& p : s.c.effector_paths) paths[p.chain] = p.path_m;
  j["effector_paths_m"] = std::move(paths);
  Json angles = Json::object();
  for (const JointTurn& t : s.c.joint_turns) angles[t.name] = t.angle_rad;
  j["joint_angles_rad"] = std::move(angles);
  return j;
}

}  // namespace

int CmdComplexity(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--track", "--element", "--interpolation", "--skeleton"},
                  {"--json", "--from-rest", "--help"},
                  1};
  auto args = Args::Parse("complexity", argv, spec);
  if (!args) return Usage(err, args.error().message);
  if (args->Has("--help")) {
    out << kComplexityHelp;
    return kExitOk;
  }
  if (args->positional().empty()) return Usage(err, "name an annotation file");
  if (!args->Has("--track")) return Usage(err, "needs --track T");
  auto element = args->GetInt("--element");
  if (!element) return Usage(err, element.error().message);
  auto interpolation = ParseInterpolation(args->GetOr("--interpolation", "slerp"));
  if (!interpolation) return Usage(err, interpolation.error().message);
  ComplexityOptions options;
  options.interpolation = *interpolation;
  options.from_rest = args->Has("--from-rest");

  auto fail = [&](const Error& e) {
    err << "posebridge complexity: " << e.ToString() << '\n';
    return kExitFailure;
  };
  const std::string path = args->positional()[0];
  const std::string skeleton_name = args->GetOr("--skeleton", "default");
  auto skel = LoadSkeleton(skeleton_name);
  if (!skel) return fail(skel.error());
  auto doc = AnvilAnnotation::Load(path);
  if (!doc) return fail(doc.error());
  const std::string track = *args->Get("--track");
  const std::vector<AnvilTrackInfo> tracks = doc->Tracks();
  const AnvilTrackInfo* info = nullptr;
  for (const AnvilTrackInfo& t : tracks) {
    if (t.name == track) info = &t;
  }
  if (info == nullptr) {
    return fail(Error{ErrorCode::kNotFound, "no track '" + track + "'", path, 0, 0, -1, {}});
  }

  std::vector<Scored> scored;
  std::vector<Skipped> skipped;
  for (const AnvilElementInfo& e : info->elements) {
    if (*element && e.index != **element) continue;
    auto keys = doc->ReadKeyPoses(*skel, track, e.index);
    if (!keys && keys.error().code == ErrorCode::kNotFound && !*element) {
      skipped.push_back({e.index, "no pose attribute"});
      continue;
    }
    if (!keys) return fail(keys.error().file.empty() ? keys.error().InFile(path) : keys.error());
    if (keys->empty()) {
      if (*element) {
        return fail(Error{ErrorCode::kInvalidArgument,
                          "track '" + track + "' element " + std::to_string(e.index) +
                              " holds no key pose",
                          path, 0, 0, -1, {}});
      }
      skipped.push_back({e.index, "no key pose"});
      continue;
    }
    auto c = MeasureComplexity(*skel, *keys, options);
    if (!c) return fail(c.error().InFile(path));
    scored.push_back({e.index, keys->size(), e.start_s ? e.start_s : e.time_s, e.end_s,
                      std::move(*c)});
  }
  if (*element && scored.empty()) {
    return fail(Error{ErrorCode::kNotFound,
                      "track '" + track + "' has no element " + std::to_string(**element), path,
                      0, 0, -1, {}});
  }

  if (args->Has("--json")) {
    Json j;
    j["file"] = path;
    j["track"] = track;
    j["skeleton"] = skeleton_name;
    j["interpolation"] = std::string(InterpolationName(options.interpolation));
    j["from_rest"] = options.from_rest;
    j["effector_threshold_m"] = options.effector_threshold_m;
    j["joint_threshold_rad"] = options.joint_threshold_rad;
    Json elements = Json::array();
    for (const Scored& s : scored) elements.push_back(ElementJson(s));
    j["elements"] = std::move(elements);
    Json skips = Json::array();
    for (const Skipped& s : skipped) skips.push_back({{"index", s.index}, {"reason", s.reason}});
    j["skipped"] = std::move(skips);
    out << j.dump(2) << '\n';
    return kExitOk;
  }
  out << path << " track '" << track << "' (" << InterpolationName(options.interpolation)
      << (options.from_rest ? ", from rest" : "") << ", skeleton " << skeleton_name << ")\n";
  out << "element  keys         K     T (m)   R (rad)  effectors moved  joints changed\n";
  char line[160];
  for (const Scored& s : scored) {
    std::snprintf(line, sizeof line, "%7lld  %4zu  %8.4f  %8.4f  %8.4f  %8d of %-4d  %6d of %d\n",
                  static_cast<long long>(s.index), s.keys, s.c.k, s.c.t_m, s.c.r_rad,
                  s.c.effectors_moved, s.c.effectors, s.c.joints_changed, s.c.movable_joints);
    out << line;
  }
  for (const Skipped& s : skipped) {
    out << "  element " << s.index << " skipped: " << s.reason << '\n';
  }
  return kExitOk;
}

}  // namespace pb::cli
