// The render subcommand: one pose as a PNG image, drawn offscreen (OSMesa).
#include <algorithm>
#include <cmath>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>

#include "cli/cli.h"
#include "cli/common.h"
#include "core/animation/interpolation.h"
#include "core/io/file.h"

#ifdef PB_HAVE_RENDER
#include "core/formats/collada_geometry.h"
#include "gui/figure_meshes.h"
#include "gui/image.h"
#include "gui/osmesa_context.h"
#include "gui/skeleton_renderer.h"
#endif

namespace pb::cli {
namespace {

constexpr const char* kRenderHelp =
    R"(usage: posebridge render A.anvil --track T --element I --time S
         [--interpolation slerp|nlerp|spline] [--skeleton S] [--no-meshes]
         [--view front|side|top] [--size WxH] -o OUT.png
       posebridge render --pose FILE [--line N] [--skeleton S] [--no-meshes]
         [--view front|side|top] [--size WxH] -o OUT.png

Draws one pose of the skeleton as a stick figure (a sphere per joint, a
cylinder per bone; left side blue, right side orange) and writes it as a
PNG image, rendered offscreen with OSMesa: no display is needed.

The pose is either
  --time S     element I of track T interpolated at S seconds (video time;
               before the first key and after the last the pose holds), as
               'posebridge sample' does, or
  --pose FILE  a pose line as 'posebridge replay --jsonl' and 'sample
               --jsonl' print them ({"joints":{name:[w,x,y,z]},
               "positions":{...}}): the file's first line, or line N with
               --line N. Joints it does not name keep their rest rotation;
               the root joint's position, when given, places the figure.
--skeleton     the skeleton (default: the default humanoid); a COLLADA file's
               meshes are drawn on it, posed with it (rigid on their joints,
               or skinned), unless --no-meshes
--view         front (default; the eye on +Z), side (from the figure's
               left, +X) or top (from above); orthographic, framed to hold
               the pose and the rest pose (poses within the rest pose's box
               share its scale; one that reaches out widens the frame)
--size         image size in pixels, default 800x600, each side 1 to 8192
-o             the PNG file, replaced atomically
)";

#ifdef PB_HAVE_RENDER

Error LineError(const std::string& file, int64_t line, std::string message) {
  return Error{ErrorCode::kParse, std::move(message), file, line, 0, -1, {}};
}

// Line `wanted` (1-based) of a JSON Lines pose file, as a pose of `skeleton`.
Result<Pose> ReadPoseLine(const std::string& file, int64_t wanted, const Skeleton& skeleton) {
  auto bytes = ReadFile(file);
  if (!bytes) return Fail(bytes.error());
  std::istringstream in(*bytes);
  std::string text;
  int64_t line = 0;
  while (line < wanted && std::getline(in, text)) ++line;
  if (line < wanted) {
    return Fail(LineError(file, 0,
                          "the file has " + std::to_string(line) + " line(s); --line " +
                              std::to_string(wanted) + " is past its end"));
  }
  auto pose = ParsePoseLine(text, skeleton);
  if (!pose) return Fail(LineError(file, line, pose.error().message));
  return pose;
}

#endif  // PB_HAVE_RENDER

}  // namespace

int CmdRender(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--track", "--element", "--time", "--interpolation", "--skeleton", "--pose",
                   "--line", "--view", "--size", "-o"},
                  {"--no-meshes", "--help"},
                  1};
  auto args = Args::Parse("render", argv, spec);
  if (!args) return Usage(err, "render", args.error().message);
  if (args->Has("--help")) {
    out << kRenderHelp;
    return kExitOk;
  }
#ifndef PB_HAVE_RENDER
  err << "posebridge render: this posebridge was built without OSMesa and libpng, so it "
         "renders nothing (install libosmesa6-dev libpng-dev and rebuild)\n";
  return kExitFailure;
#else
  if (!args->Has("-o")) return Usage(err, "render", "needs -o OUT.png");
  const bool from_pose = args->Has("--pose");
  if (from_pose == !args->positional().empty()) {
    return Usage(err, "render", "give either an annotation (with --time) or --pose FILE");
  }
  if (from_pose && (args->Has("--track") || args->Has("--element") || args->Has("--time") ||
                    args->Has("--interpolation"))) {
    return Usage(err, "render", "--pose takes no --track, --element, --time or --interpolation");
  }
  if (!from_pose && args->Has("--line")) return Usage(err, "render", "--line goes with --pose");
  if (!from_pose && !args->Has("--time")) return Usage(err, "render", "needs --time S");
  gui::RenderOptions options;
  auto view = gui::ParseView(args->GetOr("--view", "front"));
  if (!view) return Usage(err, "render", "--view: " + view.error().message);
  options.view = *view;
  if (auto size = args->Get("--size")) {
    auto wh = ParseImageSize(*size, 1, gui::OsMesaContext::kMaxSide);
    if (!wh) return Usage(err, "render", wh.error().message);
    options.width = wh->first;
    options.height = wh->second;
  }

  std::optional<Skeleton> skeleton;  // a Skeleton comes only from BuildSkeleton
  Pose pose;
  if (from_pose) {
    auto line = args->GetInt("--line");
    if (!line) return Usage(err, "render", line.error().message);
    const int64_t wanted = line->value_or(1);
    if (wanted < 1) return Usage(err, "render", "--line counts from 1");
    auto skel = LoadSkeleton(args->GetOr("--skeleton", "default"));
    if (!skel) {
      err << "posebridge render: " << skel.error().ToString() << '\n';
      return kExitFailure;
    }
    skeleton.emplace(std::move(*skel));
    auto read = ReadPoseLine(*args->Get("--pose"), wanted, *skeleton);
    if (!read) {
      err << "posebridge render: " << read.error().ToString() << '\n';
      return kExitFailure;
    }
    pose = std::move(*read);
  } else {
    auto time = args->GetDouble("--time");
    if (!time) return Usage(err, "render", time.error().message);
    if (!std::isfinite(**time)) return Usage(err, "render", "--time must be finite");
    auto interpolation = ParseInterpolation(args->GetOr("--interpolation", "slerp"));
    if (!interpolation) return Usage(err, "render", interpolation.error().message);
    auto loaded = LoadKeys(*args);
    if (!loaded) {
      err << "posebridge render: " << loaded.error().ToString() << '\n';
      return loaded.error().code == ErrorCode::kInvalidArgument && loaded.error().file.empty()
                 ? kExitUsage
                 : kExitFailure;
    }
    auto sampler = PoseSampler::Create(loaded->skeleton, loaded->keys, *interpolation);
    if (!sampler) {
      err << "posebridge render: " << sampler.error().ToString() << '\n';
      return kExitFailure;
    }
    if (auto s = sampler->Sample(**time, &pose); !s) {
      err << "posebridge render: " << s.error().ToString() << '\n';
      return kExitFailure;
    }
    skeleton.emplace(std::move(loaded->skeleton));
  }

  // A COLLADA skeleton's meshes. The skeleton itself read, a problem with
  // its meshes only costs the meshes, with a note.
  std::optional<gui::FigureMeshes> meshes;
  const std::string skeleton_name = args->GetOr("--skeleton", "default");
  if (!args->Has("--no-meshes") && skeleton_name != "default" &&
      !EndsWithNoCase(skeleton_name, ".zae")) {
    ColladaSkeleton collada;
    auto geometry = LoadColladaGeometry(skeleton_name, {}, {}, &collada);
    if (!geometry) {
      err << "posebridge render: " << geometry.error().ToString()
          << "; drawing the skeleton without meshes (--no-meshes skips them)\n";
    } else if (!geometry->meshes.empty()) {
      meshes.emplace(gui::BindFigureMeshes(std::move(*geometry), collada, *skeleton));
      options.meshes = &*meshes;
    }
  }
  auto rendering = gui::RenderPose(*skeleton, pose, options);
  if (!rendering) {
    err << "posebridge render: " << rendering.error().ToString() << '\n';
    return kExitFailure;
  }
  const std::string path = *args->Get("-o");
  if (auto dir = EnsureParentDir(path); !dir) {
    err << "posebridge render: " << dir.error().ToString() << '\n';
    return kExitFailure;
  }
  if (auto saved = gui::SavePng(path, rendering->image); !saved) {
    err << "posebridge render: " << saved.error().ToString() << '\n';
    return kExitFailure;
  }
  return kExitOk;
#endif
}

}  // namespace pb::cli
