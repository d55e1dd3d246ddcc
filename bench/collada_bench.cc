// bench/collada_bench.cc: COLLADA import and export speed (issue #4) beside
// assimp and beside pugixml's bare parse, in one process, on the same bytes
// already in memory.
//
//   pb_collada_bench [--keys=1000,10000,100000] [--data=DIR] [--min-time=S]
//                    [--min-runs=N] [--markdown=FILE] [--no-gbench]
//                    [--benchmark_...]
// (e.g. --keys=200 --min-time=0 --min-runs=1 --no-gbench for a smoke run.)
//
// 1. Inputs. Generated ones first, so the bench needs nothing outside the
//    repository: the default humanoid (17 joints) with one key pose per
//    second, each joint turning about its own axis, written by our writer
//    (core/formats/collada_writer.h) at 25 fps for as many frames as give
//    at least K keys in all (keys = sampled matrices = frames x 17 joint
//    channels), for each K of --keys. Then, when DIR/collada exists
//    (DIR defaults to ../shared/data), the largest files there that both we
//    and assimp 5.2.5 read (kRealFiles; see SOURCES.md there). They are read
//    from DIR at start-up, never copied into the repository.
// 2. Per input, from the same std::string of bytes:
//    - pugixml: xml_document::load_buffer with the options and encoding our
//      reader passes (anvil_internal::kParseOptions, encoding_utf8): the
//      floor that any pugixml-based reader stands on.
//    - pugixml + numbers: the same parse, then our readers' exact number
//      conversion of the numbers our skeleton + animations import reads,
//      each once: every
//      <float_array> in <library_animations> and every transform element in
//      <library_visual_scenes> and <library_nodes> (ConvertImportedNumbers).
//      The floor of a pugixml-based reader of that scope that converts the
//      numbers it returns.
//    - ours, skeleton: ReadColladaSkeleton(bytes).
//    - ours, skeleton + animations: ColladaDocument::Parse of a copy of the
//      bytes (the copy is timed: the document owns its text), then
//      ReadColladaSkeleton and ReadColladaAnimations of that one document.
//    - assimp import: Assimp::Importer::ReadFileFromMemory(bytes, flags 0,
//      hint "dae") with AI_CONFIG_IMPORT_NO_SKELETON_MESHES = true (assimp
//      otherwise adds a mesh to scenes without one; we build no mesh), all
//      other properties at their defaults. assimp's COLLADA loader has no
//      property to skip geometry, materials or animations, so on the real
//      files it does more work than our skeleton import; its scope is
//      closest to our skeleton + animations import, and that is the one the
//      issue's targets are judged on (both are shown).
//    - ours, export: WriteColladaAnimation of the imported skeleton
//      (BuildSkeleton of what ReadColladaSkeleton returned) and a key-pose
//      track of the imported animation sampled at 25 fps (one key per
//      sample; the rest pose alone when the file has no animation), written
//      at 25 fps over the animation's range. Sampling is not timed.
//    - assimp export: Assimp::Exporter::ExportToBlob(scene, "collada",
//      preprocessing 0) of the scene assimp imported (all of it: meshes and
//      materials too), when this libassimp has the collada exporter.
//    Each is one call timed with steady_clock; constructing the importer,
//    document or exporter and freeing what the call returned are not timed.
//    One untimed run first, then runs until at least --min-runs (default 5)
//    and --min-time seconds (default 1) in all; the median counts.
//    Freed memory stays in the process (mallopt: no mmap'd chunks, no trim)
//    for every case alike, so that a run reuses warm pages: on these VMs a
//    first touch of a fresh page costs up to ~10 us, and without this the
//    same 21 MB parse took 6 ms or 59 ms depending on where glibc put it.
// 3. The same calls as Google Benchmark cases BM_Collada/<input>/<what>
//    with manual time (the same steady_clock span), unless --no-gbench;
//    then the Markdown tables to FILE (or stdout).
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/scene.h>
#include <assimp/version.h>
#include <benchmark/benchmark.h>
#include <pugixml.hpp>

#include <malloc.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "bench/report.h"
#include "bench/stats.h"
#include "core/animation/key_pose_track.h"
#include "core/animation/pose.h"
#include "core/formats/collada_animation.h"
#include "core/formats/collada_document.h"
#include "core/formats/collada_reader.h"
#include "core/formats/collada_writer.h"
// The parse options our COLLADA readers hand to pugixml, so that the bare
// parse measured here is exactly the one inside our import.
#include "core/formats/internal/anvil_xml.h"
#include "core/formats/internal/collada_common.h"
#include "core/io/file.h"
#include "core/math/quat.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"

namespace pb::bench {
namespace {

using Steady = std::chrono::steady_clock;

constexpr double kFps = 25.0;
constexpr double kKeySpacing_s = 1.0;
// The targets: our import at least 5x assimp's speed, and at most
// 2x pugixml's bare parse time.
constexpr double kTargetAssimpMultiple = 5.0;
constexpr double kTargetPugixmlRatio = 2.0;

// The largest files of ../shared/data/collada that both we and assimp 5.2.5
// read, largest first. Left out (SOURCES.md): collada-dom/1.5/Seymour.dae
// and assimp/library_animation_clips.dae (assimp fails),
// cts/skin_4_influence_softimage75.dae (assimp segfaults, which would take
// this process down), assimp/anims_with_full_rotations_between_keys.DAE and
// openrave/pumaarm.dae (no joints: our skeleton reader says kUnsupported).
constexpr std::array<const char*, 4> kRealFiles = {
    "collada-dom/1.4/Seymour.dae",
    "cts/skin_search_sid_first_maya80.dae",
    "cts/JointsInLN_maya80.dae",
    "cts/skin_joints_maya85_zup.dae",
};

double Seconds(Steady::duration d) { return std::chrono::duration<double>(d).count(); }

[[noreturn]] void Die(const std::string& what) {
  std::cerr << "pb_collada_bench: " << what << "\n";
  std::abort();
}

// ---------------------------------------------------------------------------
// Command line

struct Options {
  std::vector<int64_t> keys = {1000, 10000, 100000};
  std::string data = PB_BENCH_SHARED_DATA;
  double min_time_s = 1.0;
  int min_runs = 5;
  std::string markdown;  // empty: stdout
  bool gbench = true;
};

bool ParseOptions(int argc, char** argv, Options* options) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&](std::string_view flag) -> std::optional<std::string> {
      if (arg.substr(0, flag.size()) == flag && arg.size() > flag.size() &&
          arg[flag.size()] == '=') {
        return std::string(arg.substr(flag.size() + 1));
      }
      return std::nullopt;
    };
    if (auto k = value("--keys")) {
      options->keys.clear();
      std::istringstream in(*k);
      std::string item;
      while (std::getline(in, item, ',')) {
        const int64_t n = std::atoll(item.c_str());
        if (n < 1) {
          std::cerr << "pb_collada_bench: --keys needs positive counts, e.g. --keys=1000,10000\n";
          return false;
        }
        options->keys.push_back(n);
      }
    } else if (auto d = value("--data")) {
      options->data = *d;
    } else if (auto t = value("--min-time")) {
      options->min_time_s = std::atof(t->c_str());
      if (!(options->min_time_s >= 0.0)) {
        std::cerr << "pb_collada_bench: --min-time needs seconds >= 0\n";
        return false;
      }
    } else if (auto r = value("--min-runs")) {
      options->min_runs = std::atoi(r->c_str());
      if (options->min_runs < 1) {
        std::cerr << "pb_collada_bench: --min-runs needs a positive count\n";
        return false;
      }
    } else if (auto m = value("--markdown")) {
      options->markdown = *m;
    } else if (arg == "--no-gbench") {
      options->gbench = false;
    } else {
      std::cerr << "pb_collada_bench: unknown argument '" << arg << "'\n";
      return false;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------
// Inputs

// What is measured, in table order.
enum Op {
  kPugixml,
  kPugixmlNumbers,
  kOursSkeleton,
  kOursAll,
  kAssimpImport,
  kOursExport,
  kAssimpExport,
  kOps
};
constexpr std::array<const char*, kOps> kOpIds = {
    "pugixml_parse", "pugixml_parse_numbers", "ours_skeleton", "ours_skeleton_animations",
    "assimp_import", "ours_export",           "assimp_export"};

struct Timing {
  bool measured = false;
  double median_s = 0.0;
  int runs = 0;
};

struct Input {
  std::string name;  // for the tables
  std::string id;    // for Google Benchmark names
  std::string bytes;
  // Filled by Prepare():
  std::string skipped;  // why the input is not measured; empty when it is
  ColladaSkeleton collada;
  std::optional<Skeleton> skeleton;
  KeyPoseTrack track;
  ColladaExportOptions export_options;
  size_t our_joints = 0, our_channels = 0, our_keys = 0;
  size_t floor_numbers = 0;  // what the floor converts (ConvertImportedNumbers)
  size_t assimp_nodes = 0, assimp_meshes = 0, assimp_channels = 0, assimp_keys = 0;
  std::unique_ptr<Assimp::Importer> importer;  // owns `scene`
  const aiScene* scene = nullptr;
  size_t our_export_bytes = 0, assimp_export_bytes = 0;
  std::array<Timing, kOps> timings;
  std::array<std::optional<double>, kOps> gbench_s;
};

// The default humanoid turning every joint about its own axis, one key
// pose per second over `duration_s` (the last key at or after it).
KeyPoseTrack HumanoidTrack(const Skeleton& skeleton, double duration_s) {
  KeyPoseTrack track;
  const auto keys = static_cast<int64_t>(std::ceil(duration_s / kKeySpacing_s));
  for (int64_t k = 0; k <= keys; ++k) {
    KeyPose key;
    key.time_s = static_cast<double>(k) * kKeySpacing_s;
    key.frame = std::llround(key.time_s * kFps);
    key.pose = Pose::Rest(skeleton);
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      const double jd = static_cast<double>(j);
      const Vec3 axis = Vec3(std::sin(jd), std::cos(0.7 * jd), 0.5).normalized();
      const double angle_rad = 0.6 * std::sin(0.9 * key.time_s + 0.4 * jd);
      key.pose.local_rotations[static_cast<size_t>(j)] = AxisAngle(axis, angle_rad);
    }
    key.pose.root_translation_m =
        Vec3(0.1 * std::sin(key.time_s), 1.0, 0.2 * std::cos(0.5 * key.time_s));
    if (auto inserted = track.Insert(skeleton, std::move(key)); !inserted) {
      Die("KeyPoseTrack::Insert: " + inserted.error().ToString());
    }
  }
  return track;
}

// A document from our writer with at least `keys` keys in all.
Input GeneratedInput(int64_t keys) {
  const Skeleton humanoid = DefaultHumanoid();
  const int64_t joints = humanoid.num_joints();
  const int64_t frames = std::max<int64_t>(2, (keys + joints - 1) / joints);
  ColladaExportOptions options;
  options.fps = kFps;
  options.start_s = 0.0;
  options.end_s = static_cast<double>(frames - 1) / kFps;
  options.source_comment = "pb_collada_bench: generated";
  const KeyPoseTrack track = HumanoidTrack(humanoid, *options.end_s);
  Result<std::string> text = WriteColladaAnimation(humanoid, track, options);
  if (!text) Die("WriteColladaAnimation: " + text.error().ToString());
  Input in;
  in.name = "generated, " + WithThousands(static_cast<uint64_t>(frames)) + " frames × " +
            std::to_string(joints) + " joints";
  in.id = "generated_" + std::to_string(keys);
  in.bytes = std::move(text).value();
  return in;
}

size_t ConvertImportedNumbers(const pugi::xml_document& doc);

// pugixml's parse of the bytes as our readers parse them (their options,
// UTF-8): the baseline case and the floor's first step.
pugi::xml_parse_result ParseAsOurReaders(const Input& in, pugi::xml_document* doc) {
  return doc->load_buffer(in.bytes.data(), in.bytes.size(), anvil_internal::kParseOptions,
                          pugi::encoding_utf8);
}

// Reads each input once (untimed), checks that every reader takes it and
// keeps what the export cases need.
void Prepare(Input* in, bool assimp_exports) {
  const std::string& bytes = in->bytes;
  Result<ColladaSkeleton> collada = ReadColladaSkeleton(bytes, in->name);
  if (!collada) {
    in->skipped = "our skeleton reader: " + collada.error().ToString();
    return;
  }
  Result<ColladaAnimations> animations = ReadColladaAnimations(bytes, in->name);
  if (!animations) {
    in->skipped = "our animation reader: " + animations.error().ToString();
    return;
  }
  Result<Skeleton> skeleton = BuildSkeleton(collada->skeleton);
  if (!skeleton) {
    in->skipped = "BuildSkeleton: " + skeleton.error().ToString();
    return;
  }
  in->our_joints = collada->joints.size();
  in->our_channels = animations->channels.size();
  for (const ColladaChannel& c : animations->channels) in->our_keys += c.times_s.size();
  {
    pugi::xml_document doc;
    if (!ParseAsOurReaders(*in, &doc)) {
      in->skipped = "pugixml does not parse it";
      return;
    }
    in->floor_numbers = ConvertImportedNumbers(doc);
  }

  // The export's track: the imported animation sampled at kFps, one key per
  // sample (the rest pose alone without animation).
  ColladaSampleOptions sample;
  sample.fps = kFps;
  Result<ColladaSampledPoses> sampled =
      SampleColladaAnimation(*collada, *skeleton, *animations, sample);
  if (!sampled) {
    in->skipped = "SampleColladaAnimation: " + sampled.error().ToString();
    return;
  }
  for (size_t i = 0; i < sampled->poses.size(); ++i) {
    KeyPose key;
    key.time_s = sampled->times_s[i];
    key.frame = std::llround(key.time_s * kFps);
    key.pose = std::move(sampled->poses[i]);
    if (auto inserted = in->track.Insert(*skeleton, std::move(key)); !inserted) {
      in->skipped = "KeyPoseTrack::Insert: " + inserted.error().ToString();
      return;
    }
  }
  if (in->track.empty()) {
    KeyPose rest{0.0, 0, Pose::Rest(*skeleton)};
    if (auto inserted = in->track.Insert(*skeleton, std::move(rest)); !inserted) {
      in->skipped = "KeyPoseTrack::Insert: " + inserted.error().ToString();
      return;
    }
  }
  in->export_options.fps = kFps;
  in->collada = std::move(collada).value();
  in->skeleton.emplace(std::move(skeleton).value());
  Result<std::string> exported =
      WriteColladaAnimation(*in->skeleton, in->track, in->export_options);
  if (!exported) {
    in->skipped = "WriteColladaAnimation: " + exported.error().ToString();
    return;
  }
  in->our_export_bytes = exported->size();

  in->importer = std::make_unique<Assimp::Importer>();
  in->importer->SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);
  in->scene = in->importer->ReadFileFromMemory(bytes.data(), bytes.size(), 0, "dae");
  if (in->scene == nullptr || in->scene->mRootNode == nullptr) {
    in->skipped = std::string("assimp: ") + in->importer->GetErrorString();
    return;
  }
  const auto count_nodes = [](auto&& self, const aiNode* n) -> size_t {
    size_t c = 1;
    for (unsigned i = 0; i < n->mNumChildren; ++i) c += self(self, n->mChildren[i]);
    return c;
  };
  in->assimp_nodes = count_nodes(count_nodes, in->scene->mRootNode);
  in->assimp_meshes = in->scene->mNumMeshes;
  for (unsigned a = 0; a < in->scene->mNumAnimations; ++a) {
    const aiAnimation* anim = in->scene->mAnimations[a];
    in->assimp_channels += anim->mNumChannels;
    for (unsigned c = 0; c < anim->mNumChannels; ++c) {
      // assimp splits a key into position, rotation and scale keys; count
      // the largest of the three, which is the key times it kept.
      const aiNodeAnim* ch = anim->mChannels[c];
      in->assimp_keys += std::max({ch->mNumPositionKeys, ch->mNumRotationKeys, ch->mNumScalingKeys});
    }
  }
  if (assimp_exports) {
    Assimp::Exporter exporter;
    const aiExportDataBlob* blob = exporter.ExportToBlob(in->scene, "collada", 0);
    if (blob == nullptr) {
      in->skipped = std::string("assimp export: ") + exporter.GetErrorString();
      return;
    }
    for (const aiExportDataBlob* b = blob; b != nullptr; b = b->next) {
      in->assimp_export_bytes += b->size;
    }
  }
}

// ---------------------------------------------------------------------------
// The measured calls: each returns the seconds of its one call.

double TimePugixml(const Input& in) {
  pugi::xml_document doc;
  const Steady::time_point t0 = Steady::now();
  const pugi::xml_parse_result parsed = ParseAsOurReaders(in, &doc);
  const Steady::time_point t1 = Steady::now();
  if (!parsed) Die(in.name + ": pugixml: " + parsed.description());
  return Seconds(t1 - t0);
}

// The numbers our skeleton + animations import converts, each once, by the
// readers' own exact conversion (collada_internal::ReadNumberList: plain
// decimals of up to 19 digits directly, the rest by std::from_chars) into
// one reused list:
// every <float_array> in <library_animations> and every transform element
// (translate, rotate, scale, matrix, lookat, skew) in <library_visual_scenes>
// and <library_nodes>. Geometry, skin weights and INV_BIND_MATRIX arrays are
// left out, so the floor is if anything low. Returns how many were read.
size_t ConvertImportedNumbers(const pugi::xml_document& doc) {
  size_t numbers = 0;
  collada_internal::NumberList list;
  const auto convert = [&](std::string_view text) {
    list.values.clear();
    list.bad.clear();
    collada_internal::ReadNumberList(text, &list);
    numbers += list.values.size();
  };
  // Each library's elements in document order (no XPath: the floor stays a
  // floor).
  for (pugi::xml_node library : doc.document_element().children()) {
    const std::string_view name = library.name();
    const bool animations = name == "library_animations";
    if (!animations && name != "library_visual_scenes" && name != "library_nodes") continue;
    for (pugi::xml_node n = library.first_child(); n;) {
      if (animations ? std::strcmp(n.name(), "float_array") == 0
                     : collada_internal::TransformValueCount(n.name()) != 0) {
        convert(n.child_value());
      } else if (n.first_child()) {
        n = n.first_child();
        continue;
      }
      while (n && n != library && !n.next_sibling()) n = n.parent();
      n = n && n != library ? n.next_sibling() : pugi::xml_node();
    }
  }
  return numbers;
}

double TimePugixmlNumbers(const Input& in) {
  pugi::xml_document doc;
  const Steady::time_point t0 = Steady::now();
  const pugi::xml_parse_result parsed = ParseAsOurReaders(in, &doc);
  const size_t numbers = parsed ? ConvertImportedNumbers(doc) : 0;
  const Steady::time_point t1 = Steady::now();
  if (!parsed) Die(in.name + ": pugixml: " + parsed.description());
  if (numbers != in.floor_numbers) Die(in.name + ": the floor read another count of numbers");
  return Seconds(t1 - t0);
}

double TimeOursSkeleton(const Input& in) {
  const Steady::time_point t0 = Steady::now();
  Result<ColladaSkeleton> s = ReadColladaSkeleton(in.bytes, in.name);
  const Steady::time_point t1 = Steady::now();
  if (!s || s->joints.size() != in.our_joints) Die(in.name + ": our skeleton import changed");
  return Seconds(t1 - t0);
}

double TimeOursAll(const Input& in) {
  const Steady::time_point t0 = Steady::now();
  Result<ColladaDocument> doc = ColladaDocument::Parse(in.bytes, in.name);
  if (!doc) Die(in.name + ": ColladaDocument::Parse: " + doc.error().ToString());
  Result<ColladaSkeleton> s = ReadColladaSkeleton(*doc);
  Result<ColladaAnimations> a = ReadColladaAnimations(*doc);
  const Steady::time_point t1 = Steady::now();
  if (!s || !a || a->channels.size() != in.our_channels) {
    Die(in.name + ": our skeleton + animation import changed");
  }
  return Seconds(t1 - t0);
}

double TimeAssimpImport(const Input& in) {
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);
  const Steady::time_point t0 = Steady::now();
  const aiScene* scene = importer.ReadFileFromMemory(in.bytes.data(), in.bytes.size(), 0, "dae");
  const Steady::time_point t1 = Steady::now();
  if (scene == nullptr) Die(in.name + ": assimp: " + importer.GetErrorString());
  return Seconds(t1 - t0);
}

double TimeOursExport(const Input& in) {
  const Steady::time_point t0 = Steady::now();
  Result<std::string> text = WriteColladaAnimation(*in.skeleton, in.track, in.export_options);
  const Steady::time_point t1 = Steady::now();
  if (!text || text->size() != in.our_export_bytes) Die(in.name + ": our export changed");
  return Seconds(t1 - t0);
}

double TimeAssimpExport(const Input& in) {
  Assimp::Exporter exporter;
  const Steady::time_point t0 = Steady::now();
  const aiExportDataBlob* blob = exporter.ExportToBlob(in.scene, "collada", 0);
  const Steady::time_point t1 = Steady::now();
  if (blob == nullptr) Die(in.name + ": assimp export: " + exporter.GetErrorString());
  return Seconds(t1 - t0);
}

double TimeOnce(Op op, const Input& in) {
  switch (op) {
    case kPugixml: return TimePugixml(in);
    case kPugixmlNumbers: return TimePugixmlNumbers(in);
    case kOursSkeleton: return TimeOursSkeleton(in);
    case kOursAll: return TimeOursAll(in);
    case kAssimpImport: return TimeAssimpImport(in);
    case kOursExport: return TimeOursExport(in);
    case kAssimpExport: return TimeAssimpExport(in);
    case kOps: break;
  }
  Die("no such case");
}

Timing Measure(Op op, const Input& in, const Options& options) {
  TimeOnce(op, in);  // untimed: warms caches and the allocator
  std::vector<double> times_s;
  double total_s = 0.0;
  while (static_cast<int>(times_s.size()) < options.min_runs || total_s < options.min_time_s) {
    times_s.push_back(TimeOnce(op, in));
    total_s += times_s.back();
  }
  Timing t;
  t.measured = true;
  t.runs = static_cast<int>(times_s.size());
  t.median_s = Summarize(std::move(times_s)).median_s;
  return t;
}

// ---------------------------------------------------------------------------
// Google Benchmark

void RegisterBenchmarks(const std::vector<Input>& inputs, bool assimp_exports) {
  for (const Input& in : inputs) {
    if (!in.skipped.empty()) continue;
    for (int o = 0; o < kOps; ++o) {
      const Op op = static_cast<Op>(o);
      if (op == kAssimpExport && !assimp_exports) continue;
      const std::string name = "BM_Collada/" + in.id + "/" + kOpIds[static_cast<size_t>(o)];
      const auto bytes = static_cast<int64_t>(op == kOursExport     ? in.our_export_bytes
                                              : op == kAssimpExport ? in.assimp_export_bytes
                                                                    : in.bytes.size());
      benchmark::RegisterBenchmark(name.c_str(), [&in, op, bytes](benchmark::State& state) {
        for (auto _ : state) state.SetIterationTime(TimeOnce(op, in));
        state.SetBytesProcessed(state.iterations() * bytes);
      })->UseManualTime()->Unit(benchmark::kMillisecond);
    }
  }
}

// ---------------------------------------------------------------------------
// Report

// Milliseconds with three significant-ish digits.
std::string Ms(double s) {
  const double ms = s * 1e3;
  return Fixed(ms, ms < 1.0 ? 3 : ms < 100.0 ? 2 : 1);
}

std::string MbPerS(size_t bytes, double s) {
  return s > 0.0 ? Fixed(static_cast<double>(bytes) / s / 1e6, 0) : std::string("—");
}

struct Report {
  std::string cpu, load_before, load_after, data_dir;
  std::vector<std::string> missing_files;
  bool assimp_exports = false;
  Options options;
};

void WriteMarkdown(const Report& r, const std::vector<Input>& inputs, std::ostream& out) {
  const auto verdict = [](bool met) { return met ? "met" : "**NOT met**"; };
  const std::string assimp_version = std::to_string(aiGetVersionMajor()) + "." +
                                     std::to_string(aiGetVersionMinor()) + "." +
                                     std::to_string(aiGetVersionPatch());
  const std::string pugixml_version = std::to_string(PUGIXML_VERSION / 1000) + "." +
                                      std::to_string(PUGIXML_VERSION % 1000 / 10);
  out << "Machine: " << r.cpu << ", " << std::thread::hardware_concurrency()
      << " hardware threads (nproc); load average (1 / 5 / 15 min) " << r.load_before
      << " before and " << r.load_after << " after the run. Build: " PB_BENCH_BUILD_INFO
      << ", assimp " << assimp_version << " (by aiGetVersion*(); Debian 12's libassimp-dev "
         "5.2.5 reports 5.2.4), pugixml " << pugixml_version << ".\n\n";

  out << "### COLLADA import and export beside assimp " << assimp_version
      << " and pugixml's bare parse, on the same bytes in memory\n\n"
      << "Inputs: the default humanoid (17 joints) animated by our writer at 25 fps, one "
         "float4x4 channel per joint, so keys = frames × 17; then the largest files of "
      << r.data_dir << " that both we and assimp read";
  if (!r.missing_files.empty()) {
    out << " (not found, so not measured:";
    for (const std::string& f : r.missing_files) out << " " << f;
    out << ")";
  }
  out << ". Each case is one call timed with steady_clock on bytes already in memory: "
         "pugixml is `xml_document::load_buffer` with our readers' parse options "
         "(`parse_default | parse_declaration | parse_comments | parse_pi | parse_doctype`, "
         "encoding_utf8); *pugixml + numbers* is that parse, then our readers' exact number "
         "conversion (plain decimals of up to 19 digits directly, the rest by `std::from_chars`) of the "
         "numbers our skeleton + animations import reads, each once, into a vector: every "
         "`<float_array>` of `<library_animations>` and every transform element of "
         "`<library_visual_scenes>` and `<library_nodes>` (not geometry, skin weights or bind "
         "matrices): the floor of a pugixml-based reader of that scope that converts the "
         "numbers it returns; *skeleton* is `ReadColladaSkeleton`; "
         "*skeleton + animations* is `ColladaDocument::Parse` of a copy of the bytes (timed), "
         "then `ReadColladaSkeleton` and `ReadColladaAnimations` of that one document; "
         "assimp is `Importer::ReadFileFromMemory(bytes, 0, \"dae\")`, postprocessing flags 0, "
         "property `AI_CONFIG_IMPORT_NO_SKELETON_MESHES` = true (else assimp adds a mesh to "
         "scenes without one), everything else default. assimp always reads geometry, "
         "materials and animations (no property turns them off), so its scope is closest to "
         "our skeleton + animations import, on which the targets are judged. One untimed run, "
         "then at least "
      << r.options.min_runs << " runs and " << Fixed(r.options.min_time_s, 1)
      << " s per case; medians. Freed memory stays in the process for every case alike "
         "(`mallopt`: no mmap'd chunks, no trimming), so runs reuse warm pages. MB/s is input "
         "bytes per second.\n\n";

  out << "| input | bytes | our joints / channels / keys | assimp nodes / meshes / channels / "
         "keys | pugixml parse, ms (MB/s) | pugixml + numbers: count, ms (MB/s) | ours: skeleton, ms "
         "(MB/s) | ours: skeleton + animations, ms (MB/s) | assimp import, ms (MB/s) |\n"
      << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Input& in : inputs) {
    out << "| " << in.name << " | " << WithThousands(in.bytes.size()) << " | ";
    if (!in.skipped.empty()) {
      out << "skipped: " << in.skipped << " | | | | | | |\n";
      continue;
    }
    out << in.our_joints << " / " << in.our_channels << " / " << WithThousands(in.our_keys)
        << " | " << in.assimp_nodes << " / " << in.assimp_meshes << " / " << in.assimp_channels
        << " / " << WithThousands(in.assimp_keys);
    for (Op op : {kPugixml, kPugixmlNumbers, kOursSkeleton, kOursAll, kAssimpImport}) {
      const Timing& t = in.timings[op];
      out << " | " << (op == kPugixmlNumbers ? WithThousands(in.floor_numbers) + ": " : "")
          << Ms(t.median_s) << " (" << MbPerS(in.bytes.size(), t.median_s) << ")";
    }
    out << " |\n";
  }

  out << "\nRatios of the medians. Speed multiple: assimp's time ÷ ours (issue target ≥ "
      << Fixed(kTargetAssimpMultiple, 0) << "×). Against pugixml: our time ÷ pugixml's (target ≤ "
      << Fixed(kTargetPugixmlRatio, 0) << "×); the floor column is pugixml + numbers ÷ "
         "pugixml, what converting the numbers alone adds. The Google Benchmark columns are "
         "its means of the same calls (manual time), pugixml / pugixml + numbers / skeleton / "
         "skeleton + animations / assimp, ms.\n\n"
      << "| input | skeleton: × assimp speed | skeleton + animations: × assimp speed (≥ 5×) | "
         "skeleton ÷ pugixml | floor: pugixml + numbers ÷ pugixml | skeleton + animations ÷ "
         "pugixml (≤ 2×) | Google Benchmark mean, ms |\n"
      << "|---|---:|---:|---:|---:|---:|---:|\n";
  int measured = 0, met_multiple_all = 0, met_pugixml_all = 0, met_multiple_skel = 0,
      met_pugixml_skel = 0, floor_above_target = 0, floor_below_multiple = 0;
  double worst_multiple_all = 1e300, worst_multiple_skel = 1e300, worst_pugixml_all = 0.0,
         worst_pugixml_skel = 0.0;
  std::string worst_multiple_all_at, worst_pugixml_all_at, worst_multiple_skel_at,
      worst_pugixml_skel_at;
  for (const Input& in : inputs) {
    if (!in.skipped.empty()) continue;
    const double pugi = in.timings[kPugixml].median_s;
    const double skel = in.timings[kOursSkeleton].median_s;
    const double all = in.timings[kOursAll].median_s;
    const double assimp = in.timings[kAssimpImport].median_s;
    const double m_skel = assimp / skel, m_all = assimp / all;
    const double p_skel = skel / pugi, p_all = all / pugi;
    const double p_floor = in.timings[kPugixmlNumbers].median_s / pugi;
    ++measured;
    floor_above_target += p_floor > kTargetPugixmlRatio;
    floor_below_multiple += assimp / in.timings[kPugixmlNumbers].median_s < kTargetAssimpMultiple;
    met_multiple_skel += m_skel >= kTargetAssimpMultiple;
    met_multiple_all += m_all >= kTargetAssimpMultiple;
    met_pugixml_skel += p_skel <= kTargetPugixmlRatio;
    met_pugixml_all += p_all <= kTargetPugixmlRatio;
    const auto keep = [&in](bool worse, double value, double* worst, std::string* at) {
      if (!worse) return;
      *worst = value;
      *at = in.name;
    };
    keep(m_all < worst_multiple_all, m_all, &worst_multiple_all, &worst_multiple_all_at);
    keep(m_skel < worst_multiple_skel, m_skel, &worst_multiple_skel, &worst_multiple_skel_at);
    keep(p_all > worst_pugixml_all, p_all, &worst_pugixml_all, &worst_pugixml_all_at);
    keep(p_skel > worst_pugixml_skel, p_skel, &worst_pugixml_skel, &worst_pugixml_skel_at);
    out << "| " << in.name << " | " << Fixed(m_skel, 1) << "× | " << Fixed(m_all, 1) << "× "
        << verdict(m_all >= kTargetAssimpMultiple) << " | " << Fixed(p_skel, 2) << "× | "
        << Fixed(p_floor, 2) << "× | " << Fixed(p_all, 2) << "× "
        << verdict(p_all <= kTargetPugixmlRatio) << " | ";
    bool first = true;
    for (Op op : {kPugixml, kPugixmlNumbers, kOursSkeleton, kOursAll, kAssimpImport}) {
      out << (first ? "" : " / ")
          << (in.gbench_s[op] ? Ms(*in.gbench_s[op]) : std::string("—"));
      first = false;
    }
    out << " |\n";
  }

  out << "\nExport. Ours: `WriteColladaAnimation` of the imported skeleton with the imported "
         "animation sampled at 25 fps as key poses (the rest pose alone for a file without "
         "animation), written at 25 fps: joints and matrix channels only. assimp: "
         "`Exporter::ExportToBlob(scene, \"collada\", 0)` of the whole scene it imported "
         "(meshes, materials, node hierarchy, its animations as they came in). So on the real "
         "files the two write different amounts; the output sizes are shown. MB/s is output "
         "bytes per second.\n\n";
  if (r.assimp_exports) {
    out << "| input | ours: bytes out | ours, ms (MB/s) | assimp: bytes out | assimp, ms (MB/s) | "
           "× assimp speed | Google Benchmark mean, ours / assimp, ms |\n"
        << "|---|---:|---:|---:|---:|---:|---:|\n";
  } else {
    out << "This libassimp has no collada exporter: only ours is measured.\n\n"
        << "| input | ours: bytes out | ours, ms (MB/s) | Google Benchmark mean, ms |\n"
        << "|---|---:|---:|---:|\n";
  }
  for (const Input& in : inputs) {
    if (!in.skipped.empty()) continue;
    const double ours = in.timings[kOursExport].median_s;
    out << "| " << in.name << " | " << WithThousands(in.our_export_bytes) << " | " << Ms(ours)
        << " (" << MbPerS(in.our_export_bytes, ours) << ")";
    if (r.assimp_exports) {
      const double theirs = in.timings[kAssimpExport].median_s;
      out << " | " << WithThousands(in.assimp_export_bytes) << " | " << Ms(theirs) << " ("
          << MbPerS(in.assimp_export_bytes, theirs) << ") | " << Fixed(theirs / ours, 1)
          << "× | "
          << (in.gbench_s[kOursExport] ? Ms(*in.gbench_s[kOursExport]) : std::string("—"))
          << " / "
          << (in.gbench_s[kAssimpExport] ? Ms(*in.gbench_s[kAssimpExport]) : std::string("—"))
          << " |\n";
    } else {
      out << " | "
          << (in.gbench_s[kOursExport] ? Ms(*in.gbench_s[kOursExport]) : std::string("—"))
          << " |\n";
    }
  }

  const auto count = [&](int met) {
    return std::to_string(met) + " of " + std::to_string(measured) + " inputs";
  };
  out << "\nIssue targets (judged on the skeleton + animations import):\n\n";
  if (measured == 0) {
    out << "- no input was measured.\n";
    return;
  }
  out << "- import ≥ 5× assimp's speed: met on " << count(met_multiple_all) << ", lowest "
      << Fixed(worst_multiple_all, 1) << "× (" << worst_multiple_all_at << "); "
      << verdict(met_multiple_all == measured) << ". The skeleton import alone: "
      << count(met_multiple_skel) << ", lowest " << Fixed(worst_multiple_skel, 1) << "× ("
      << worst_multiple_skel_at << "). On " << count(floor_below_multiple)
      << ", even the floor (pugixml + numbers) is less than 5× faster than assimp.\n"
      << "- import within 2× of pugixml's bare parse: met on " << count(met_pugixml_all)
      << ", highest " << Fixed(worst_pugixml_all, 2) << "× (" << worst_pugixml_all_at << "); "
      << verdict(met_pugixml_all == measured) << ". The skeleton import alone: "
      << count(met_pugixml_skel) << ", highest " << Fixed(worst_pugixml_skel, 2) << "× ("
      << worst_pugixml_skel_at << "). On " << count(floor_above_target)
      << ", converting the numbers alone (the floor column) already takes pugixml's parse "
         "past 2×.\n";
}

int Main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);  // takes the --benchmark_* flags
  // Warm pages for every case alike (see the header).
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  Options options;
  if (!ParseOptions(argc, argv, &options)) return 2;

  Report report;
  report.options = options;
  report.cpu = FirstLine("/proc/cpuinfo", "model name");
  report.load_before = LoadAverage();
  report.data_dir = "../shared/data/collada";

  // The collada exporter is optional in libassimp.
  {
    Assimp::Exporter exporter;
    for (size_t i = 0; i < exporter.GetExportFormatCount(); ++i) {
      if (std::string_view(exporter.GetExportFormatDescription(i)->id) == "collada") {
        report.assimp_exports = true;
      }
    }
  }

  std::vector<Input> inputs;
  for (const int64_t k : options.keys) {
    std::cerr << "generating a document with " << k << " keys\n";
    inputs.push_back(GeneratedInput(k));
  }
  const std::filesystem::path dir = std::filesystem::path(options.data) / "collada";
  if (std::filesystem::is_directory(dir)) {
    for (const char* f : kRealFiles) {
      Result<std::string> bytes = ReadFile((dir / f).string());
      if (!bytes) {
        report.missing_files.push_back(f);
        continue;
      }
      Input in;
      in.name = f;
      in.id = std::filesystem::path(f).stem().string();
      in.bytes = std::move(bytes).value();
      inputs.push_back(std::move(in));
    }
  } else {
    std::cerr << "pb_collada_bench: " << dir.string()
              << " not found: measuring the generated inputs only\n";
    report.data_dir += " (absent here)";
  }

  for (Input& in : inputs) {
    Prepare(&in, report.assimp_exports);
    if (!in.skipped.empty()) {
      std::cerr << in.name << ": skipped: " << in.skipped << "\n";
      continue;
    }
    for (int o = 0; o < kOps; ++o) {
      const Op op = static_cast<Op>(o);
      if (op == kAssimpExport && !report.assimp_exports) continue;
      in.timings[static_cast<size_t>(o)] = Measure(op, in, options);
      std::cerr << in.name << ": " << kOpIds[static_cast<size_t>(o)] << " "
                << Ms(in.timings[static_cast<size_t>(o)].median_s) << " ms median of "
                << in.timings[static_cast<size_t>(o)].runs << "\n";
    }
  }

  if (options.gbench) {
    RegisterBenchmarks(inputs, report.assimp_exports);
    RecordingReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    for (Input& in : inputs) {
      for (size_t o = 0; o < kOps; ++o) {
        const auto it = reporter.times.find("BM_Collada/" + in.id + "/" + kOpIds[o] +
                                              "/manual_time");
        if (it != reporter.times.end()) in.gbench_s[o] = it->second.real_ns * 1e-9;
      }
    }
  }
  benchmark::Shutdown();

  report.load_after = LoadAverage();
  return WriteMarkdownTo(options.markdown, "pb_collada_bench",
                         [&](std::ostream& out) { WriteMarkdown(report, inputs, out); });
}

}  // namespace
}  // namespace pb::bench

int main(int argc, char** argv) { return pb::bench::Main(argc, argv); }
