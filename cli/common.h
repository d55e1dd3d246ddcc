// cli/common.h: what the posebridge subcommands share.
#pragma once

#include <iosfwd>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "core/animation/key_pose_track.h"
#include "core/animation/pose.h"
#include "core/formats/anvil_annotation.h"
#include "core/formats/anvil_spec.h"
#include "core/math/transform.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb::cli {

using Json = nlohmann::ordered_json;

// Exit codes: 0 success, 1 the work failed (bad file, device), 2 usage.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// "WIDTHxHEIGHT" in pixels, each side in [min_side, max_side]; fails
// (kInvalidArgument) with a message for a --size option.
Result<std::pair<int, int>> ParseImageSize(const std::string& text, int min_side, int max_side);

// Whether `s` ends with `suffix` (lower case), ignoring the case of `s`.
bool EndsWithNoCase(std::string_view s, std::string_view suffix);

// "default" -> the default humanoid; any other name is a COLLADA file:
// FILE.dae (core/formats/collada_reader.h, every root joint, the visual
// scene's rest pose) or a FILE.zae archive (unzipped here with libzip: the
// document that manifest.xml names). The reader's notes (renamed joints,
// cut limits, ...) are appended to `notes` when it is given.
Result<Skeleton> LoadSkeleton(const std::string& name, std::vector<std::string>* notes = nullptr);

// The skeleton that key poses are read with: `explicit_name` (--skeleton)
// when given, else the one the spec's first TimestampedPose attribute names
// (a relative COLLADA path is relative to `spec_path`'s directory), else
// "default".
std::string PoseSkeletonName(const std::string& explicit_name, const AnvilSpec* spec,
                             const std::string& spec_path);

// The key poses of one annotation element, as `sample`, `export` and
// `render` read them: the annotation (positional argument), --track T,
// --element I and --skeleton S (default "default"). Fails with
// kInvalidArgument and no file for a missing option (a usage error), and
// when the element holds no key pose.
struct Loaded {
  AnvilAnnotation doc;
  pb::Skeleton skeleton;
  KeyPoseTrack keys;
  std::string track;
  int64_t element;
};
Result<Loaded> LoadKeys(const Args& args);

// One pose as a JSON Lines object, the contract of `replay` and `sample`:
// {"t":s,"frame":n,"joints":{name:[w,x,y,z]},"positions":{name:[x,y,z]}}
// joints: local rotations; positions: model-space joint positions, metres.
// `models` is scratch space of num_joints().
Json PoseLine(const Skeleton& skeleton, const Pose& pose, double t_s, int64_t frame,
              std::span<Transform> models);

// The pose of one such line, for `skeleton`: "joints" (required; a joint it
// does not name keeps its rest rotation; each [w,x,y,z] is normalised and
// must not be zero) and, when given, "positions" of the first root joint
// (the pose's root translation, within 1e6 m of the origin). Fails (kParse,
// no location: the caller knows the file and line) on anything else: not a
// JSON object, a joint the skeleton lacks, a value that is not 4 (3)
// numbers, a zero rotation.
Result<Pose> ParsePoseLine(std::string_view text, const Skeleton& skeleton);

// Writes `json` on one line.
void WriteJsonLine(std::ostream& out, const Json& json);

// "posebridge CMD: MESSAGE (see: posebridge CMD --help)" on `err`; returns
// kExitUsage.
int Usage(std::ostream& err, const char* cmd, const std::string& message);

// Creates the parent directories of an output file, as `mkdir -p` would.
Result<void> EnsureParentDir(const std::string& path);

// Set by SIGINT/SIGTERM while a stream runs; streams stop and save.
bool StopRequested();
void InstallStopHandler();

}  // namespace pb::cli
