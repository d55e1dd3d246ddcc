#include "cli/common.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <csignal>
#include <filesystem>
#include <ostream>
#include <string_view>

#include "core/formats/collada_reader.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"

#ifdef PB_HAVE_LIBZIP
#include <zip.h>
#endif

namespace pb::cli {
namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) { g_stop.store(true); }

}  // namespace

Result<std::pair<int, int>> ParseImageSize(const std::string& text, int min_side, int max_side) {
  const size_t x = text.find('x');
  const auto bad = [&text] {
    return Fail(ErrorCode::kInvalidArgument,
                "--size wants WIDTHxHEIGHT in pixels, e.g. 800x600, not '" + text + "'");
  };
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) return bad();
  int w = 0, h = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    if (i == x) continue;
    if (text[i] < '0' || text[i] > '9') return bad();
    int& side = i < x ? w : h;
    // Past the limit, the side stays past it (and never overflows).
    side = std::min(10 * side + (text[i] - '0'), max_side + 1);
  }
  if (w < min_side || h < min_side || w > max_side || h > max_side) {
    return Fail(ErrorCode::kInvalidArgument, "--size " + text + ": each side must be " +
                                                 std::to_string(min_side) + " to " +
                                                 std::to_string(max_side) + " pixels");
  }
  return std::make_pair(w, h);
}

bool EndsWithNoCase(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i) {
    const char a = s[s.size() - suffix.size() + i];
    if (std::tolower(static_cast<unsigned char>(a)) != suffix[i]) return false;
  }
  return true;
}

namespace {

// A .zae is a zip archive whose manifest.xml names the root document:
// <dae_root>./name.dae</dae_root>. Without a manifest, its only .dae.
// Entries above this size are refused rather than allocated.
constexpr uint64_t kMaxZaeEntryBytes = uint64_t{1} << 30;

Error FileError(ErrorCode code, std::string message, const std::string& file) {
  return Error{code, std::move(message), file, 0, 0, -1, {}};
}

#ifdef PB_HAVE_LIBZIP
Result<std::string> ReadZipEntry(zip_t* zip, const std::string& entry,
                                 const std::string& archive) {
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(zip, entry.c_str(), 0, &st) != 0 || (st.valid & ZIP_STAT_SIZE) == 0) {
    return Fail(FileError(ErrorCode::kNotFound, "the archive has no entry '" + entry + "'",
                          archive));
  }
  if (st.size > kMaxZaeEntryBytes) {
    return Fail(FileError(ErrorCode::kUnsupported,
                          "entry '" + entry + "' is larger than 1 GiB", archive));
  }
  zip_file_t* file = zip_fopen(zip, entry.c_str(), 0);
  if (file == nullptr) {
    return Fail(FileError(ErrorCode::kCorrupt,
                          "cannot open entry '" + entry + "': " + zip_strerror(zip), archive));
  }
  std::string bytes(static_cast<size_t>(st.size), '\0');
  const zip_int64_t got = zip_fread(file, bytes.data(), st.size);
  zip_fclose(file);
  if (got < 0 || static_cast<zip_uint64_t>(got) != st.size) {
    return Fail(FileError(ErrorCode::kCorrupt, "cannot read entry '" + entry + "'", archive));
  }
  return bytes;
}

Result<ColladaSkeleton> LoadZae(const std::string& path) {
  int code = 0;
  zip_t* zip = zip_open(path.c_str(), ZIP_RDONLY, &code);
  if (zip == nullptr) {
    zip_error_t error;
    zip_error_init_with_code(&error, code);
    const std::string why = zip_error_strerror(&error);
    zip_error_fini(&error);
    return Fail(FileError(code == ZIP_ER_NOENT ? ErrorCode::kNotFound : ErrorCode::kParse,
                          "not a readable .zae (zip) archive: " + why, path));
  }
  struct Closer {
    zip_t* z;
    ~Closer() { zip_discard(z); }
  } closer{zip};
  std::string entry;
  if (zip_name_locate(zip, "manifest.xml", 0) >= 0) {
    auto manifest = ReadZipEntry(zip, "manifest.xml", path);
    if (!manifest) return Fail(manifest.error());
    const size_t open = manifest->find("<dae_root>");
    const size_t close = manifest->find("</dae_root>");
    if (open == std::string::npos || close == std::string::npos || close < open) {
      return Fail(FileError(ErrorCode::kParse, "manifest.xml has no <dae_root>", path));
    }
    entry = manifest->substr(open + 10, close - open - 10);
    const size_t first = entry.find_first_not_of(" \t\r\n");
    const size_t last = entry.find_last_not_of(" \t\r\n");
    entry = first == std::string::npos ? "" : entry.substr(first, last - first + 1);
    if (const size_t hash = entry.find('#'); hash != std::string::npos) entry.resize(hash);
    while (entry.rfind("./", 0) == 0) entry.erase(0, 2);
  } else {
    const zip_int64_t n = zip_get_num_entries(zip, 0);
    for (zip_int64_t i = 0; i < n; ++i) {
      const char* name = zip_get_name(zip, static_cast<zip_uint64_t>(i), 0);
      if (name != nullptr && EndsWithNoCase(name, ".dae")) {
        if (!entry.empty()) {
          return Fail(FileError(ErrorCode::kParse,
                                "no manifest.xml and more than one .dae in the archive", path));
        }
        entry = name;
      }
    }
  }
  if (entry.empty()) {
    return Fail(FileError(ErrorCode::kParse, "the archive names no .dae document", path));
  }
  auto bytes = ReadZipEntry(zip, entry, path);
  if (!bytes) return Fail(bytes.error());
  return ReadColladaSkeleton(*bytes, path + "!/" + entry);
}
#else
Result<ColladaSkeleton> LoadZae(const std::string& path) {
  return Fail(FileError(ErrorCode::kUnsupported,
                        "this posebridge was built without libzip, so it reads no .zae "
                        "archive; unzip it and pass the .dae that manifest.xml names",
                        path));
}
#endif

}  // namespace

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

namespace {

// Farther than this from the origin, a root position is a mistake (a lab,
// not a planet), and floats would draw it as noise.
constexpr double kMaxPoseLineDistanceM = 1e6;

tl::unexpected<Error> PoseLineError(std::string message) {
  return Fail(ErrorCode::kParse, std::move(message));
}

}  // namespace

Result<Pose> ParsePoseLine(std::string_view text, const Skeleton& skeleton) {
  const Json json = Json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded() || !json.is_object()) {
    return PoseLineError("not a JSON object (a pose line as 'replay --jsonl' prints)");
  }
  const auto joints = json.find("joints");
  if (joints == json.end() || !joints->is_object()) {
    return PoseLineError("the line has no \"joints\" object");
  }
  Pose pose = Pose::Rest(skeleton);
  for (const auto& [name, value] : joints->items()) {
    const std::optional<int> joint = skeleton.FindJoint(name);
    if (!joint) {
      return PoseLineError("joint '" + name + "' is not in the skeleton");
    }
    if (!value.is_array() || value.size() != 4 ||
        !std::all_of(value.begin(), value.end(), [](const Json& v) { return v.is_number(); })) {
      return PoseLineError("joint '" + name + "': want [w,x,y,z], four numbers");
    }
    Quat q(value[0].get<double>(), value[1].get<double>(), value[2].get<double>(),
           value[3].get<double>());  // Eigen's (w, x, y, z) constructor
    // Scaled by the largest component first, so that neither 1e200 nor
    // 1e-170 over- or underflows the norm.
    const double largest = q.coeffs().cwiseAbs().maxCoeff();
    if (!(largest > 0.0)) return PoseLineError("joint '" + name + "': a zero rotation");
    q.coeffs() /= largest;
    q.normalize();
    pose.local_rotations[static_cast<size_t>(*joint)] = q;
  }
  if (const auto positions = json.find("positions"); positions != json.end()) {
    if (!positions->is_object()) {
      return PoseLineError("\"positions\" is not an object");
    }
    if (const auto root = positions->find(skeleton.name(0)); root != positions->end()) {
      if (!root->is_array() || root->size() != 3 ||
          !std::all_of(root->begin(), root->end(), [](const Json& v) { return v.is_number(); })) {
        return PoseLineError("position of '" + skeleton.name(0) + "': want [x,y,z] in metres");
      }
      const Vec3 p((*root)[0].get<double>(), (*root)[1].get<double>(), (*root)[2].get<double>());
      if (!(p.cwiseAbs().maxCoeff() <= kMaxPoseLineDistanceM)) {
        return PoseLineError("position of '" + skeleton.name(0) + "' is beyond " +
                             std::to_string(static_cast<int64_t>(kMaxPoseLineDistanceM)) +
                             " m of the origin");
      }
      pose.root_translation_m = p;
    }
  }
  return pose;
}

int Usage(std::ostream& err, const char* cmd, const std::string& message) {
  err << "posebridge " << cmd << ": " << message << " (see: posebridge " << cmd << " --help)\n";
  return kExitUsage;
}

std::string PoseSkeletonName(const std::string& explicit_name, const AnvilSpec* spec,
                             const std::string& spec_path) {
  if (!explicit_name.empty()) return explicit_name;
  if (spec == nullptr) return std::string(kDefaultSkeletonName);
  for (const AnvilTrackSpec& t : spec->tracks()) {
    for (const AnvilAttributeSpec& a : t.attributes) {
      if (a.valuetype != kTimestampedPoseValueType || a.skeleton.empty()) continue;
      if (a.skeleton == kDefaultSkeletonName || !std::filesystem::path(a.skeleton).is_relative()) {
        return a.skeleton;
      }
      return (std::filesystem::path(spec_path).parent_path() / a.skeleton).string();
    }
  }
  return std::string(kDefaultSkeletonName);
}

Result<Skeleton> LoadSkeleton(const std::string& name, std::vector<std::string>* notes) {
  if (name == kDefaultSkeletonName) return DefaultHumanoid();
  Result<ColladaSkeleton> collada = EndsWithNoCase(name, ".zae")
                                        ? LoadZae(name)
                                        : LoadColladaSkeleton(name);
  if (!collada && collada.error().code == ErrorCode::kUnsupported &&
      !EndsWithNoCase(name, ".zae") &&
      collada.error().message.find("zip archive") != std::string::npos) {
    collada = LoadZae(name);  // a .zae by another name
  }
  if (!collada) return Fail(collada.error());
  if (notes != nullptr) {
    notes->insert(notes->end(), collada->notes.begin(), collada->notes.end());
  }
  auto skeleton = BuildSkeleton(collada->skeleton);
  if (!skeleton) return Fail(skeleton.error().InFile(name));
  return skeleton;
}

Json PoseLine(const Skeleton& skeleton, const Pose& pose, double t_s, int64_t frame,
              std::span<Transform> models) {
  Json line;
  line["t"] = t_s;
  line["frame"] = frame;
  Json joints = Json::object();
  Json positions = Json::object();
  const bool fk = LocalToModel(skeleton, pose, models);
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const auto u = static_cast<size_t>(j);
    const Quat& q = pose.local_rotations[u];
    joints[skeleton.name(j)] = {q.w(), q.x(), q.y(), q.z()};
    if (fk) {
      const Vec3& p = models[u].translation_m;
      positions[skeleton.name(j)] = {p.x(), p.y(), p.z()};
    }
  }
  line["joints"] = std::move(joints);
  line["positions"] = std::move(positions);
  return line;
}

void WriteJsonLine(std::ostream& out, const Json& json) {
  out << json.dump() << '\n';
}

Result<void> EnsureParentDir(const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) return {};
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return Fail(Error{ErrorCode::kIo, "cannot create directory " + dir.string() + ": " + ec.message(),
                      path, 0, 0, -1, {}});
  }
  return {};
}

bool StopRequested() { return g_stop.load(); }

void InstallStopHandler() {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

}  // namespace pb::cli
