// The annotation subcommands: sample, export.
#include <cmath>
#include <ostream>

#include "cli/cli.h"
#include "cli/common.h"
#include "core/formats/anvil_annotation.h"
#include "core/formats/collada_writer.h"

namespace pb::cli {
namespace {

constexpr const char* kSampleHelp = R"(usage: posebridge sample A.anvil --track T --element I [--fps F]
         [--interpolation slerp] [--skeleton S] --jsonl

Interpolates the key poses stored in element I of track T and prints one
JSON object per video frame, the same lines as 'posebridge replay --jsonl':
  {"t":s,"frame":n,"joints":{name:[w,x,y,z]},"positions":{name:[x,y,z]}}
Frames n = floor(first key * fps) .. ceil(last key * fps), t = n / fps
(--fps, default 25). Before the first key and after the last the pose holds.
)";

constexpr const char* kExportHelp = R"(usage: posebridge export A.anvil --track T --element I --collada OUT.dae
         [--fps F] [--skeleton S]

Exports the skeleton and the interpolated animation of element I of track T
as COLLADA 1.4.1, sampled at --fps (default 25), in the form Blender and
assimp read back exactly. The file is replaced atomically.
)";

struct Loaded {
  AnvilAnnotation doc;
  pb::Skeleton skeleton;
  KeyPoseTrack keys;
  std::string track;
  int64_t element;
};

// Parses the options `sample` and `export` share and reads the key poses.
Result<Loaded> LoadKeys(const Args& args) {
  if (args.positional().empty()) {
    return Fail(ErrorCode::kInvalidArgument, "name an annotation file");
  }
  if (!args.Has("--track") || !args.Has("--element")) {
    return Fail(ErrorCode::kInvalidArgument, "needs --track T and --element I");
  }
  auto element = args.GetInt("--element");
  if (!element) return Fail(element.error());
  auto skel = LoadSkeleton(args.GetOr("--skeleton", "default"));
  if (!skel) return Fail(skel.error());
  auto doc = AnvilAnnotation::Load(args.positional()[0]);
  if (!doc) return Fail(doc.error());
  const std::string track = *args.Get("--track");
  auto keys = doc->ReadKeyPoses(*skel, track, **element);
  if (!keys) return Fail(keys.error().file.empty() ? keys.error().InFile(args.positional()[0])
                                                   : keys.error());
  if (keys->empty()) {
    return Fail(Error{ErrorCode::kInvalidArgument,
                      "track '" + track + "' element " + std::to_string(**element) +
                          " holds no key pose",
                      args.positional()[0], 0, 0, -1, {}});
  }
  return Loaded{std::move(*doc), std::move(*skel), std::move(*keys), track, **element};
}

Result<double> Fps(const Args& args) {
  auto fps = args.GetDouble("--fps");
  if (!fps) return Fail(fps.error());
  const double v = fps->value_or(25.0);
  if (!(v > 0.0)) return Fail(ErrorCode::kInvalidArgument, "--fps must be > 0");
  return v;
}

int Usage(std::ostream& err, const char* cmd, const std::string& m) {
  err << "posebridge " << cmd << ": " << m << " (see: posebridge " << cmd << " --help)\n";
  return kExitUsage;
}

}  // namespace

int CmdSample(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--track", "--element", "--fps", "--interpolation", "--skeleton"},
                  {"--jsonl", "--help"},
                  1};
  auto args = Args::Parse("sample", argv, spec);
  if (!args) return Usage(err, "sample", args.error().message);
  if (args->Has("--help")) {
    out << kSampleHelp;
    return kExitOk;
  }
  if (!args->Has("--jsonl")) return Usage(err, "sample", "the output form is --jsonl");
  const std::string interp = args->GetOr("--interpolation", "slerp");
  if (interp != "slerp") {
    err << "posebridge sample: interpolation '" << interp
        << "' is not supported yet (available: slerp)\n";
    return kExitFailure;
  }
  auto fps = Fps(*args);
  if (!fps) return Usage(err, "sample", fps.error().message);
  auto loaded = LoadKeys(*args);
  if (!loaded) {
    err << "posebridge sample: " << loaded.error().ToString() << '\n';
    return loaded.error().code == ErrorCode::kInvalidArgument && loaded.error().file.empty()
               ? kExitUsage
               : kExitFailure;
  }
  const auto keys = loaded->keys.keys();
  const auto first = static_cast<int64_t>(std::floor(keys.front().time_s * *fps));
  const auto last = static_cast<int64_t>(std::ceil(keys.back().time_s * *fps));
  std::vector<Transform> models(static_cast<size_t>(loaded->skeleton.num_joints()));
  for (int64_t n = first; n <= last; ++n) {
    const double t = static_cast<double>(n) / *fps;
    auto pose = loaded->keys.Sample(loaded->skeleton, t);
    if (!pose) {
      err << "posebridge sample: " << pose.error().ToString() << '\n';
      return kExitFailure;
    }
    WriteJsonLine(out, PoseLine(loaded->skeleton, *pose, t, n, models));
  }
  return kExitOk;
}

int CmdExport(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{{"--track", "--element", "--fps", "--skeleton", "--collada", "--eaf", "--bvh"},
                  {"--help"},
                  1};
  auto args = Args::Parse("export", argv, spec);
  if (!args) return Usage(err, "export", args.error().message);
  if (args->Has("--help")) {
    out << kExportHelp;
    return kExitOk;
  }
  if (args->Has("--eaf") || args->Has("--bvh")) {
    err << "posebridge export: " << (args->Has("--eaf") ? "ELAN (--eaf)" : "BVH (--bvh)")
        << " export is not supported yet; --collada is\n";
    return kExitFailure;
  }
  if (!args->Has("--collada")) return Usage(err, "export", "needs --collada OUT.dae");
  auto fps = Fps(*args);
  if (!fps) return Usage(err, "export", fps.error().message);
  auto loaded = LoadKeys(*args);
  if (!loaded) {
    err << "posebridge export: " << loaded.error().ToString() << '\n';
    return kExitFailure;
  }
  ColladaExportOptions opts;
  opts.fps = *fps;
  opts.source_comment = args->positional()[0] + " track '" + loaded->track + "' element " +
                        std::to_string(loaded->element);
  const std::string path = *args->Get("--collada");
  if (auto d = EnsureParentDir(path); !d) {
    err << "posebridge export: " << d.error().ToString() << '\n';
    return kExitFailure;
  }
  if (auto s = SaveColladaAnimation(path, loaded->skeleton, loaded->keys, opts); !s) {
    err << "posebridge export: " << s.error().ToString() << '\n';
    return kExitFailure;
  }
  out << "wrote " << path << " (" << loaded->keys.size() << " key poses, sampled at " << *fps
      << " fps)\n";
  return kExitOk;
}

}  // namespace pb::cli
