// The import subcommand: an ELAN EAF document into an ANVIL annotation.
#include <filesystem>
#include <optional>
#include <ostream>

#include "cli/cli.h"
#include "cli/common.h"
#include "core/formats/anvil_spec.h"
#include "core/formats/eaf_import.h"
#include "core/formats/eaf_reader.h"

namespace pb::cli {
namespace {

constexpr const char* kImportHelp =
    R"(usage: posebridge import IN.eaf --anvil OUT.anvil [--spec SPEC.xml]
         [--write-spec SPEC.xml] [--skeleton S]

Reads an ELAN EAF document (EAF 2.7 to 3.0, docs/formats/eaf-import.md) and
writes it as an ANVIL annotation: each tier a track, each annotation an
element, controlled vocabularies as value sets, reference links as
MultiLinks and sets, and the key-pose tiers that 'posebridge export --eaf'
writes as key poses again.

--spec        map the tiers onto this ANVIL coding scheme (the one the EAF
              was exported with): each tier becomes the spec's track of its
              name, with the spec's type and attributes. OUT.anvil names it.
--write-spec  without --spec, where the coding scheme inferred from the tiers
              is written (default: OUT-spec.xml next to OUT.anvil).
--skeleton    the skeleton key poses are read with (default: the one the
              spec's pose attribute names, else the default humanoid).
What does not map is left out, with a warning on stderr. Each file is
replaced atomically, the spec before the annotation.
)";

// `target` as a path relative to `from_dir`, for <specification src>.
std::string RelativeTo(const std::filesystem::path& target, const std::filesystem::path& from_dir) {
  std::error_code ec;
  const std::filesystem::path a = std::filesystem::absolute(target, ec);
  if (ec) return target.string();
  const std::filesystem::path b = std::filesystem::absolute(from_dir.empty() ? "." : from_dir, ec);
  if (ec) return target.string();
  const std::filesystem::path r = a.lexically_normal().lexically_relative(b.lexically_normal());
  return r.empty() ? target.string() : r.generic_string();
}

// The <video src> for OUT.anvil: the EAF's first media file, as ELAN finds
// it (MEDIA_URL, else RELATIVE_MEDIA_URL against the EAF's directory; the
// first that exists, else the relative one), relative to OUT.anvil's
// directory. A URL that is not a file: URL is kept as it is.
std::string VideoFor(const EafDocument& eaf, const std::filesystem::path& eaf_dir,
                     const std::filesystem::path& anvil_dir) {
  if (eaf.media.empty()) return "";
  const EafMedia& m = eaf.media.front();
  const std::filesystem::path absolute = FileUrlPath(m.url);
  std::filesystem::path relative;
  if (!m.relative_url.empty()) {
    std::string r = PercentDecode(m.relative_url);
    if (r.starts_with("./")) r.erase(0, 2);
    relative = std::filesystem::path(r).is_relative() ? eaf_dir / r : std::filesystem::path(r);
  }
  std::error_code ec;
  for (const std::filesystem::path& p : {absolute, relative}) {
    if (!p.empty() && std::filesystem::exists(p, ec)) return RelativeTo(p, anvil_dir);
  }
  if (!relative.empty()) return RelativeTo(relative, anvil_dir);
  if (!absolute.empty()) return absolute.string();
  return m.url;
}

}  // namespace

int CmdImport(const std::vector<std::string>& argv, std::ostream& out, std::ostream& err) {
  OptionSpec options_spec{{"--anvil", "--spec", "--write-spec", "--skeleton"}, {"--help"}, 1};
  auto args = Args::Parse("import", argv, options_spec);
  if (!args) return Usage(err, "import", args.error().message);
  if (args->Has("--help")) {
    out << kImportHelp;
    return kExitOk;
  }
  if (args->positional().empty()) return Usage(err, "import", "name an EAF file");
  if (!args->Has("--anvil")) return Usage(err, "import", "needs --anvil OUT.anvil");
  if (args->Has("--spec") && args->Has("--write-spec")) {
    return Usage(err, "import", "--spec and --write-spec exclude each other");
  }
  const std::string eaf_path = args->positional()[0];
  const std::string anvil_path = *args->Get("--anvil");
  const std::filesystem::path anvil_dir = std::filesystem::path(anvil_path).parent_path();

  Result<EafDocument> eaf = LoadEaf(eaf_path);
  if (!eaf) {
    err << "posebridge import: " << eaf.error().ToString() << '\n';
    return kExitFailure;
  }
  std::optional<AnvilSpec> given;
  std::string spec_path;
  if (auto s = args->Get("--spec")) {
    Result<AnvilSpec> spec = AnvilSpec::Load(*s);
    if (!spec) {
      err << "posebridge import: " << spec.error().ToString() << '\n';
      return kExitFailure;
    }
    for (const std::string& w : spec->warnings()) err << "posebridge import: note: " << w << '\n';
    given.emplace(std::move(*spec));
    spec_path = *s;
  } else {
    std::filesystem::path p = args->GetOr("--write-spec", "");
    if (p.empty()) {
      p = anvil_dir / (std::filesystem::path(anvil_path).stem().string() + "-spec.xml");
    }
    spec_path = p.string();
  }

  const std::string skeleton_name =
      PoseSkeletonName(args->GetOr("--skeleton", ""), given ? &*given : nullptr, spec_path);
  // A skeleton that does not load fails the import when --skeleton named
  // it; the spec's is only needed for key poses (left out, with a warning).
  std::optional<Skeleton> skeleton;
  if (auto s = LoadSkeleton(skeleton_name); s) {
    skeleton.emplace(std::move(*s));
  } else if (args->Has("--skeleton")) {
    err << "posebridge import: " << s.error().ToString() << '\n';
    return kExitFailure;
  } else {
    err << "posebridge import: note: cannot load the skeleton '" << skeleton_name
        << "' for the key poses: " << s.error().message << '\n';
  }

  EafImportOptions options;
  options.spec = given ? &*given : nullptr;
  options.spec_src = RelativeTo(spec_path, anvil_dir);
  options.skeleton = skeleton ? &*skeleton : nullptr;
  options.video_src = VideoFor(*eaf, std::filesystem::path(eaf_path).parent_path(), anvil_dir);
  options.skeleton_name =
      skeleton_name == "default"
          ? skeleton_name
          : RelativeTo(skeleton_name, std::filesystem::path(spec_path).parent_path());
  Result<EafImport> imported = ImportEaf(*eaf, options);
  if (!imported) {
    err << "posebridge import: " << eaf_path << ": " << imported.error().ToString() << '\n';
    return kExitFailure;
  }
  for (const std::string& n : eaf->notes) err << "posebridge import: note: " << n << '\n';
  for (const std::string& w : imported->warnings)
    err << "posebridge import: warning: " << w << '\n';

  if (imported->spec) {
    if (auto d = EnsureParentDir(spec_path); !d) {
      err << "posebridge import: " << d.error().ToString() << '\n';
      return kExitFailure;
    }
    if (auto saved = imported->spec->Save(spec_path); !saved) {
      err << "posebridge import: " << saved.error().ToString() << '\n';
      return kExitFailure;
    }
  }
  if (auto d = EnsureParentDir(anvil_path); !d) {
    err << "posebridge import: " << d.error().ToString() << '\n';
    return kExitFailure;
  }
  if (auto saved = imported->annotation.Save(anvil_path); !saved) {
    err << "posebridge import: " << saved.error().ToString() << '\n';
    return kExitFailure;
  }
  if (imported->spec) out << "wrote " << spec_path << " (the coding scheme of the tiers)\n";
  out << "wrote " << anvil_path << " (" << imported->tracks << " tracks and sets, "
      << imported->elements << " elements, " << imported->links << " links, " << imported->key_poses
      << " key poses";
  if (!imported->warnings.empty()) {
    out << "; " << imported->warnings.size()
        << (imported->warnings.size() == 1 ? " warning" : " warnings") << " on stderr";
  }
  out << ")\n";
  return kExitOk;
}

}  // namespace pb::cli
