#include "cli/common.h"

#include <atomic>
#include <csignal>
#include <filesystem>
#include <ostream>

#include "core/kinematics/forward_kinematics.h"
#include "core/skeleton/default_humanoid.h"

namespace pb::cli {
namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) { g_stop.store(true); }

}  // namespace

Result<Skeleton> LoadSkeleton(const std::string& name) {
  if (name == kDefaultSkeletonName) return DefaultHumanoid();
  return Fail(ErrorCode::kUnsupported,
              "skeleton '" + name +
                  "': only the built-in 'default' humanoid is available; reading "
                  "skeletons from COLLADA files is not supported yet");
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
