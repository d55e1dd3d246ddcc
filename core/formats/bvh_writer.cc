#include "core/formats/bvh_writer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <set>
#include <string_view>
#include <utility>
#include <vector>

#include "core/io/file.h"

namespace pb {
namespace {

// Frame-number rounding slack: start_s * fps that lands 1e-9 above an integer
// through floating-point noise (0.28 * 25 = 7.000000000000001) still starts at
// that frame rather than the next one (the rule of the COLLADA export).
constexpr double kFrameEpsilon = 1e-9;
// Channel values closer to 0 than this (degrees or length units) are written
// as 0: rounding noise such as 1.2e-14 degrees, not data.
constexpr double kSnapToZero = 1e-10;
constexpr double kPi = std::numbers::pi;
constexpr double kDegPerRad = 180.0 / kPi;

// Shortest fixed-notation text that reads back as the same double (BVH
// readers do not all take exponents).
void AppendNumber(std::string& out, double value) {
  if (std::abs(value) < kSnapToZero) value = 0.0;  // also turns -0 into 0
  char buffer[512];
  auto r = std::to_chars(buffer, buffer + sizeof(buffer), value,
                         std::chars_format::fixed);
  if (r.ec != std::errc()) {
    r = std::to_chars(buffer, buffer + sizeof(buffer), value);
  }
  out.append(buffer, r.ec == std::errc() ? r.ptr : buffer);
}

void AppendVector(std::string& out, const Vec3& v) {
  AppendNumber(out, v.x());
  out += ' ';
  AppendNumber(out, v.y());
  out += ' ';
  AppendNumber(out, v.z());
}

// Rotation angles, radians: R = Rz(z) * Rx(x) * Ry(y).
struct EulerZxy {
  double z = 0.0, x = 0.0, y = 0.0;
};

double Unwrap(double angle, double near) {
  return angle + 2.0 * kPi * std::round((near - angle) / (2.0 * kPi));
}

double Distance2(const EulerZxy& a, const EulerZxy& b) {
  return (a.z - b.z) * (a.z - b.z) + (a.x - b.x) * (a.x - b.x) +
         (a.y - b.y) * (a.y - b.y);
}

// The ZXY angles of unit `q`. The middle angle comes from a well-conditioned
// atan2; y from the third row (or, in gimbal lock, the previous frame's y);
// z from what remains once y and x are taken out, so R is reproduced to
// rounding even next to the lock. With `prev`, the triple (or its twin
// (z + pi, pi - x, y + pi)) nearest the previous one, each angle unwrapped.
EulerZxy ToEulerZxy(const Quat& q, const EulerZxy* prev) {
  const Eigen::Matrix3d m = q.toRotationMatrix();
  const double cos_x = std::hypot(m(2, 0), m(2, 2));
  EulerZxy e;
  e.x = std::atan2(m(2, 1), cos_x);
  e.y = cos_x > 1e-12 ? std::atan2(-m(2, 0), m(2, 2))
                      : (prev != nullptr ? prev->y : 0.0);
  const Eigen::Matrix3d rest =
      m * Eigen::AngleAxisd(-e.y, Vec3::UnitY()).toRotationMatrix() *
      Eigen::AngleAxisd(-e.x, Vec3::UnitX()).toRotationMatrix();
  e.z = std::atan2(rest(1, 0), rest(0, 0));
  if (prev == nullptr) return e;
  EulerZxy twin{e.z + kPi, kPi - e.x, e.y + kPi};
  for (EulerZxy* c : {&e, &twin}) {
    c->z = Unwrap(c->z, prev->z);
    c->x = Unwrap(c->x, prev->x);
    c->y = Unwrap(c->y, prev->y);
  }
  return Distance2(twin, *prev) < Distance2(e, *prev) ? twin : e;
}

// A single BVH token: whitespace and braces become '_'; unique.
std::string BvhName(std::string_view name, std::set<std::string>& used) {
  std::string base;
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    base += (u <= ' ' || c == '{' || c == '}' || u == 0x7F) ? '_' : c;
  }
  if (base.empty()) base = "joint";
  std::string out = base;
  for (int n = 2; !used.insert(out).second; ++n) {
    out = base + "_" + std::to_string(n);
  }
  return out;
}

Vec3 EndSiteOffset(const Skeleton& skeleton, int joint) {
  for (const Chain& c : skeleton.chains()) {
    if (!c.joints.empty() && c.joints.back() == joint &&
        !c.effector_offset_m.isZero(0.0)) {
      return c.effector_offset_m;
    }
  }
  const Vec3& own =
      skeleton.rest_locals()[static_cast<size_t>(joint)].translation_m;
  if (skeleton.parent(joint) != Skeleton::kNoParent && !own.isZero(0.0)) {
    return 0.25 * own;
  }
  return Vec3(0.0, 0.05, 0.0);
}

}  // namespace

Result<BvhFrameRange> BvhFrames(const KeyPoseTrack& keys,
                                const BvhExportOptions& options) {
  if (keys.empty()) {
    return Fail(ErrorCode::kInvalidArgument,
                "BVH export: the key-pose track has no key pose");
  }
  if (!std::isfinite(options.fps) || options.fps <= 0.0) {
    return Fail(ErrorCode::kInvalidArgument,
                "BVH export: fps must be finite and > 0, got " +
                    std::to_string(options.fps));
  }
  const double start_s = options.start_s.value_or(keys.keys().front().time_s);
  const double end_s = options.end_s.value_or(keys.keys().back().time_s);
  if (!std::isfinite(start_s) || !std::isfinite(end_s)) {
    return Fail(ErrorCode::kInvalidArgument,
                "BVH export: start and end times must be finite");
  }
  if (end_s < start_s) {
    return Fail(ErrorCode::kInvalidArgument,
                "BVH export: end time " + std::to_string(end_s) +
                    " s lies before start time " + std::to_string(start_s) +
                    " s");
  }
  const double first_frame = std::floor(start_s * options.fps + kFrameEpsilon);
  const double last_frame =
      std::max(first_frame, std::ceil(end_s * options.fps - kFrameEpsilon));
  // Frame numbers stay exact integers in a double (and fit int64_t).
  constexpr double kMaxFrame = 9007199254740992.0;  // 2^53
  if (!(std::abs(first_frame) <= kMaxFrame &&
        std::abs(last_frame) <= kMaxFrame)) {
    return Fail(ErrorCode::kInvalidArgument,
                "BVH export: the time range lies too far from 0 s for whole "
                "frame numbers at this fps");
  }
  return BvhFrameRange{static_cast<int64_t>(first_frame),
                       static_cast<size_t>(last_frame - first_frame + 1.0)};
}

Result<std::string> WriteBvhAnimation(const Skeleton& skeleton,
                                      const KeyPoseTrack& keys,
                                      const BvhExportOptions& options) {
  Result<BvhFrameRange> range = BvhFrames(keys, options);
  if (!range) return Fail(range.error());
  const double num_frames_d = static_cast<double>(range->num_frames);
  const auto num_joints = static_cast<size_t>(skeleton.num_joints());
  const auto parents = skeleton.parents();
  size_t num_roots = 0;
  for (const int p : parents) num_roots += p == Skeleton::kNoParent ? 1 : 0;
  const double channels =
      3.0 * static_cast<double>(num_joints) + 3.0 * static_cast<double>(num_roots);
  if (!(num_frames_d * channels <= kMaxBvhValues)) {
    return Fail(ErrorCode::kInvalidArgument,
                "BVH export: " + std::to_string(num_frames_d) +
                    " frames of " + std::to_string(channels) +
                    " channels exceed the limit of " +
                    std::to_string(static_cast<int64_t>(kMaxBvhValues)) +
                    " values; lower fps or shorten the range");
  }
  const int64_t first = range->first_frame;
  const size_t num_frames = range->num_frames;
  const double scale =
      options.length_unit == BvhLengthUnit::kCentimetre ? 100.0 : 1.0;

  // The hierarchy, depth first; `order` is the joints in file order, which
  // is also the order of their channels on every MOTION line.
  std::vector<std::vector<int>> children(num_joints);
  std::vector<int> roots;
  for (size_t j = 0; j < num_joints; ++j) {
    if (parents[j] == Skeleton::kNoParent) {
      roots.push_back(static_cast<int>(j));
    } else {
      children[static_cast<size_t>(parents[j])].push_back(static_cast<int>(j));
    }
  }
  std::set<std::string> used_names;
  std::vector<std::string> names(num_joints);
  for (size_t j = 0; j < num_joints; ++j) {
    names[j] = BvhName(skeleton.name(static_cast<int>(j)), used_names);
  }
  std::string out = "HIERARCHY\n";
  std::vector<int> order;
  order.reserve(num_joints);
  const auto rest = skeleton.rest_locals();
  auto indent = [&out](size_t depth) { out.append(depth, '\t'); };
  // Iterative DFS: (joint, depth, next child); closes each brace after the
  // joint's last child.
  struct Frame {
    int joint;
    size_t depth;
    size_t next_child;
  };
  for (const int root : roots) {
    std::vector<Frame> stack{{root, 0, 0}};
    while (!stack.empty()) {
      Frame& f = stack.back();
      const auto j = static_cast<size_t>(f.joint);
      if (f.next_child == 0) {  // first visit: the joint's header
        order.push_back(f.joint);
        const bool is_root = parents[j] == Skeleton::kNoParent;
        indent(f.depth);
        out += is_root ? "ROOT " : "JOINT ";
        out += names[j];
        out += '\n';
        indent(f.depth);
        out += "{\n";
        indent(f.depth + 1);
        out += "OFFSET ";
        AppendVector(out, is_root ? Vec3::Zero().eval()
                                  : (scale * rest[j].translation_m).eval());
        out += '\n';
        indent(f.depth + 1);
        out += is_root ? "CHANNELS 6 Xposition Yposition Zposition "
                         "Zrotation Xrotation Yrotation\n"
                       : "CHANNELS 3 Zrotation Xrotation Yrotation\n";
        if (children[j].empty()) {
          indent(f.depth + 1);
          out += "End Site\n";
          indent(f.depth + 1);
          out += "{\n";
          indent(f.depth + 2);
          out += "OFFSET ";
          AppendVector(out, scale * EndSiteOffset(skeleton, f.joint));
          out += '\n';
          indent(f.depth + 1);
          out += "}\n";
        }
      }
      if (f.next_child < children[j].size()) {
        const int child = children[j][f.next_child++];
        const size_t depth = f.depth + 1;
        stack.push_back({child, depth, 0});  // invalidates f
        continue;
      }
      indent(f.depth);
      out += "}\n";
      stack.pop_back();
    }
  }

  out += "MOTION\nFrames: " + std::to_string(num_frames) + "\nFrame Time: ";
  AppendNumber(out, 1.0 / options.fps);
  out += '\n';
  std::vector<EulerZxy> previous(num_joints);
  for (size_t i = 0; i < num_frames; ++i) {
    const double t =
        static_cast<double>(first + static_cast<int64_t>(i)) / options.fps;
    Result<Pose> pose = keys.Sample(skeleton, t, options.interpolation);
    if (!pose) {
      Error error = pose.error();
      error.message = "BVH export: " + error.message;
      return Fail(std::move(error));
    }
    bool first_value = true;
    auto separate = [&] {
      if (!first_value) out += ' ';
      first_value = false;
    };
    for (const int joint : order) {
      const auto j = static_cast<size_t>(joint);
      if (parents[j] == Skeleton::kNoParent) {
        const Vec3& position =
            j == 0 ? pose->root_translation_m : rest[j].translation_m;
        separate();
        AppendVector(out, scale * position);
      }
      const EulerZxy e = ToEulerZxy(pose->local_rotations[j].normalized(),
                                    i == 0 ? nullptr : &previous[j]);
      previous[j] = e;
      for (const double angle : {e.z, e.x, e.y}) {
        separate();
        AppendNumber(out, angle * kDegPerRad);
      }
    }
    out += '\n';
  }
  return out;
}

Result<void> SaveBvhAnimation(const std::string& path,
                              const Skeleton& skeleton,
                              const KeyPoseTrack& keys,
                              const BvhExportOptions& options) {
  Result<std::string> text = WriteBvhAnimation(skeleton, keys, options);
  if (!text) return Fail(text.error().InFile(path));
  return WriteFileAtomic(path, *text);
}

}  // namespace pb
