// The annotation subcommands: sample, export.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <ostream>

#include "cli/cli.h"
#include "cli/common.h"
#include "core/animation/interpolation.h"
#include "core/formats/anvil_annotation.h"
#include "core/formats/anvil_spec.h"
#include "core/formats/bvh_writer.h"
#include "core/formats/collada_writer.h"
#include "core/formats/eaf_writer.h"

namespace pb::cli {
namespace {

constexpr const char* kSampleHelp = R"(usage: posebridge sample A.anvil --track T --element I [--fps F]
         [--interpolation slerp|nlerp|spline] [--skeleton S] --jsonl

Interpolates the key poses stored in element I of track T and prints one
JSON object per video frame, the same lines as 'posebridge replay --jsonl':
  {"t":s,"frame":n,"joints":{name:[w,x,y,z]},"positions":{name:[x,y,z]}}
Frames n = floor(first key * fps) .. ceil(last key * fps), t = n / fps
(--fps, default 25). Before the first key and after the last the pose holds.

--interpolation (default slerp):
  slerp   constant angular speed between two keys; the speed jumps at keys
  nlerp   the same arcs as slerp, cheaper, speed varying within a span
  spline  a C1 cubic quaternion spline through all keys: smooth velocity
          at the keys, at rest at the first and last key; may overshoot
          a key slightly where the motion reverses
(docs/kinematics/interpolation.md)
)";

constexpr const char* kExportHelp = R"(usage: posebridge export A.anvil --track T --element I --collada OUT.dae
         [--collada-form matrix|maya] [--collada-version 1.4.1|1.5]
         [--fps F] [--skeleton S]
       posebridge export A.anvil --track T --element I --bvh OUT.bvh
         [--fps F] [--skeleton S]
       posebridge export A.anvil --eaf OUT.eaf [--spec SPEC.xml] [--skeleton S]

--collada  the skeleton and the interpolated animation of element I of track
           T as COLLADA (1.4.1 unless --collada-version says 1.5), sampled at
           --fps (default 25), LINEAR keys.
--collada-form (default matrix):
  matrix   one 4x4 matrix per joint and sample (<matrix sid="transform">),
           the form Blender and assimp read back exactly
  maya     Maya's joint stack: translate, jointOrientZ/Y/X (the rest
           rotation), then animated rotateZ/Y/X angles in degrees, rotate
           order xyz; continuous over time (past +-180 degrees, nearest
           the previous frame at gimbal lock); a translate channel for the
           root when it moves (docs/formats/collada-export.md)
--collada-version (default 1.4.1):
  1.4.1    what Blender, Maya and assimp read
  1.5      COLLADA 1.5 with the skeleton's chains and joint limits as a
           kinematics model too, which posebridge reads back; Blender 3.4
           and assimp read its joints and animation as they read 1.4.1
--bvh      the same as Biovision BVH (Blender, MotionBuilder, ...): metres,
           Y up, root position + ZXY Euler degrees per joint, one line per
           frame at --fps (docs/formats/bvh-export.md).
--eaf      the whole annotation, every track and set, as ELAN EAF 3.0
           (docs/formats/eaf-export.md), read with its coding scheme: --spec,
           else the annotation's <specification src> (relative to the
           annotation file); without one the export infers what it can and
           says so. Key poses are read with --skeleton (default: the one the
           spec's pose attribute names). What EAF cannot express is reported
           as warnings on stderr.
Outputs can be combined in one call; each file is replaced atomically.
)";

Result<double> Fps(const Args& args) {
  auto fps = args.GetDouble("--fps");
  if (!fps) return Fail(fps.error());
  const double v = fps->value_or(25.0);
  if (!(v > 0.0)) return Fail(ErrorCode::kInvalidArgument, "--fps must be > 0");
  return v;
}

// The coding scheme for --eaf: --spec, else the annotation's own
// <specification src> next to the annotation file; nullopt (with a note in
// `notes`) when there is none to read. Fails only on an unreadable --spec.
// `spec_path` receives the path it was read from.
Result<std::optional<AnvilSpec>> LoadSpecFor(const Args& args, const AnvilAnnotation& doc,
                                             const std::string& anvil_path,
                                             std::vector<std::string>* notes,
                                             std::filesystem::path* spec_path) {
  if (auto given = args.Get("--spec")) {
    Result<AnvilSpec> spec = AnvilSpec::Load(*given);
    if (!spec) return Fail(spec.error());
    *spec_path = *given;
    return std::optional<AnvilSpec>(std::move(*spec));
  }
  const std::string src = doc.specification_src();
  if (src.empty()) {
    notes->push_back("the annotation names no specification; exporting without one "
                     "(give it with --spec)");
    return std::optional<AnvilSpec>();
  }
  std::filesystem::path path(src);
  if (path.is_relative()) path = std::filesystem::path(anvil_path).parent_path() / path;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    notes->push_back("the specification '" + src + "' that the annotation names is not at " +
                     path.string() + "; exporting without it (give it with --spec)");
    return std::optional<AnvilSpec>();
  }
  Result<AnvilSpec> spec = AnvilSpec::Load(path.string());
  if (!spec) {
    notes->push_back("cannot read the specification: " + spec.error().ToString() +
                     "; exporting without it");
    return std::optional<AnvilSpec>();
  }
  *spec_path = path;
  return std::optional<AnvilSpec>(std::move(*spec));
}

// --eaf: the whole annotation.
int ExportEaf(const Args& args, const AnvilAnnotation& doc, std::ostream& out,
              std::ostream& err) {
  const std::string anvil_path = args.positional()[0];
  std::vector<std::string> notes;
  std::filesystem::path spec_path;
  Result<std::optional<AnvilSpec>> spec = LoadSpecFor(args, doc, anvil_path, &notes, &spec_path);
  if (!spec) {
    err << "posebridge export: " << spec.error().ToString() << '\n';
    return kExitFailure;
  }
  // The skeleton for key poses: --skeleton, else the one the spec's first
  // pose attribute names (a relative COLLADA path is relative to the spec),
  // else the default humanoid.
  const std::string skeleton_name = PoseSkeletonName(
      args.GetOr("--skeleton", ""), spec->has_value() ? &**spec : nullptr, spec_path.string());
  std::optional<Skeleton> skeleton;
  if (auto s = LoadSkeleton(skeleton_name); s) {
    skeleton.emplace(std::move(*s));
  } else if (args.Has("--skeleton")) {
    err << "posebridge export: " << s.error().ToString() << '\n';
    return kExitFailure;
  } else {
    notes.push_back("cannot load the skeleton '" + skeleton_name +
                    "' for the key poses: " + s.error().message);
  }
  EafExportOptions options;
  options.skeleton = skeleton ? &*skeleton : nullptr;
  options.date = std::chrono::floor<std::chrono::seconds>(std::chrono::system_clock::now());
  std::error_code ec;
  const std::filesystem::path absolute =
      std::filesystem::absolute(std::filesystem::path(anvil_path), ec);
  if (!ec) options.annotation_dir = absolute.parent_path().string();
  const std::string path = *args.Get("--eaf");
  if (!ec) {
    const std::filesystem::path eaf_absolute = std::filesystem::absolute(path, ec);
    if (!ec) options.eaf_dir = eaf_absolute.parent_path().string();
  }
  if (auto d = EnsureParentDir(path); !d) {
    err << "posebridge export: " << d.error().ToString() << '\n';
    return kExitFailure;
  }
  Result<EafExport> saved = SaveEaf(path, doc, spec->has_value() ? &**spec : nullptr, options);
  if (!saved) {
    err << "posebridge export: " << saved.error().ToString() << '\n';
    return kExitFailure;
  }
  for (const std::string& n : notes) err << "posebridge export: note: " << n << '\n';
  for (const std::string& w : saved->warnings) {
    err << "posebridge export: warning: " << w << '\n';
  }
  out << "wrote " << path << " (ELAN EAF 3.0: " << saved->tiers << " tiers, "
      << saved->annotations << " annotations, " << saved->ref_links << " reference links";
  if (!saved->warnings.empty()) {
    out << "; " << saved->warnings.size()
        << (saved->warnings.size() == 1 ? " warning" : " warnings") << " on stderr";
  }
  out << ")\n";
  return kExitOk;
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
  auto interpolation = ParseInterpolation(args->GetOr("--interpolation", "slerp"));
  if (!interpolation) return Usage(err, "sample", interpolation.error().message);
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
  auto sampler = PoseSampler::Create(loaded->skeleton, loaded->keys, *interpolation);
  if (!sampler) {
    err << "posebridge sample: " << sampler.error().ToString() << '\n';
    return kExitFailure;
  }
  Pose pose;
  for (int64_t n = first; n <= last; ++n) {
    const double t = static_cast<double>(n) / *fps;
    if (auto s = sampler->Sample(t, &pose); !s) {
      err << "posebridge sample: " << s.error().ToString() << '\n';
      return kExitFailure;
    }
    WriteJsonLine(out, PoseLine(loaded->skeleton, pose, t, n, models));
  }
  return kExitOk;
}

int CmdExport(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec spec{
      {"--track", "--element", "--fps", "--skeleton", "--collada", "--collada-form",
       "--collada-version", "--eaf",
       "--bvh", "--spec"},
      {"--help"},
      1};
  auto args = Args::Parse("export", argv, spec);
  if (!args) return Usage(err, "export", args.error().message);
  if (args->Has("--help")) {
    out << kExportHelp;
    return kExitOk;
  }
  const bool collada = args->Has("--collada");
  const bool bvh = args->Has("--bvh");
  const bool eaf = args->Has("--eaf");
  if (!collada && !bvh && !eaf) {
    return Usage(err, "export", "needs --collada OUT.dae, --bvh OUT.bvh or --eaf OUT.eaf");
  }
  if (args->Has("--spec") && !eaf) return Usage(err, "export", "--spec goes with --eaf");
  if (args->Has("--collada-form") && !collada) {
    return Usage(err, "export", "--collada-form goes with --collada");
  }
  auto form = ParseColladaTransformForm(args->GetOr("--collada-form", "matrix"));
  if (!form) return Usage(err, "export", "--collada-form: " + form.error().message);
  if (args->Has("--collada-version") && !collada) {
    return Usage(err, "export", "--collada-version goes with --collada");
  }
  auto version = ParseColladaVersion(args->GetOr("--collada-version", "1.4.1"));
  if (!version) return Usage(err, "export", "--collada-version: " + version.error().message);
  auto fps = Fps(*args);
  if (!fps) return Usage(err, "export", fps.error().message);
  if (args->positional().empty()) return Usage(err, "export", "name an annotation file");

  std::optional<Loaded> loaded;
  if (collada || bvh) {
    auto keys = LoadKeys(*args);
    if (!keys) {
      err << "posebridge export: " << keys.error().ToString() << '\n';
      return keys.error().code == ErrorCode::kInvalidArgument && keys.error().file.empty()
                 ? kExitUsage
                 : kExitFailure;
    }
    loaded.emplace(std::move(*keys));
  }
  if (collada) {
    ColladaExportOptions opts;
    opts.fps = *fps;
    opts.transform_form = *form;
    opts.version = *version;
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
        << " fps";
    if (*form != ColladaTransformForm::kMatrix) {
      out << ", " << ColladaTransformFormName(*form) << " form";
    }
    if (*version != ColladaVersion::k141) {
      out << ", COLLADA " << ColladaVersionName(*version) << " with "
          << loaded->skeleton.chains().size() << " chains as a kinematics model";
    }
    out << ")\n";
  }
  if (bvh) {
    BvhExportOptions opts;
    opts.fps = *fps;
    const std::string path = *args->Get("--bvh");
    if (auto d = EnsureParentDir(path); !d) {
      err << "posebridge export: " << d.error().ToString() << '\n';
      return kExitFailure;
    }
    if (auto s = SaveBvhAnimation(path, loaded->skeleton, loaded->keys, opts); !s) {
      err << "posebridge export: " << s.error().ToString() << '\n';
      return kExitFailure;
    }
    const BvhFrameRange frames = *BvhFrames(loaded->keys, opts);  // saved: valid
    out << "wrote " << path << " (BVH: " << loaded->keys.size() << " key poses, "
        << frames.num_frames << " frames at " << *fps << " fps; file frame 0 is media time "
        << static_cast<double>(frames.first_frame) / *fps << " s)\n";
  }
  if (eaf) {
    if (!collada && !bvh && (args->Has("--track") || args->Has("--element"))) {
      err << "posebridge export: note: --eaf exports every track; --track and --element "
             "apply to --collada and --bvh\n";
    }
    if (loaded) return ExportEaf(*args, loaded->doc, out, err);
    auto doc = AnvilAnnotation::Load(args->positional()[0]);
    if (!doc) {
      err << "posebridge export: " << doc.error().ToString() << '\n';
      return kExitFailure;
    }
    return ExportEaf(*args, *doc, out, err);
  }
  return kExitOk;
}

}  // namespace pb::cli
