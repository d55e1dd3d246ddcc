#include "core/animation/pose_complexity.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "core/animation/interpolation.h"
#include "core/kinematics/forward_kinematics.h"

namespace pb {
namespace {

// More steps than this per span would take minutes; spans that long are cut
// into this many.
constexpr double kMaxStepsPerSpan = 1e6;

// Sums the effector paths and joint turns over a run of poses.
class Accumulator {
 public:
  explicit Accumulator(const Skeleton& skeleton)
      : skeleton_(skeleton),
        models_(static_cast<size_t>(skeleton.num_joints())),
        path_m_(skeleton.chains().size(), 0.0),
        angle_rad_(static_cast<size_t>(skeleton.num_joints()), 0.0),
        effectors_(skeleton.chains().size(), Vec3::Zero()) {}

  void Add(const Pose& pose) {
    const bool ok = LocalToModel(skeleton_, pose, models_);
    (void)ok;  // the poses come from tracks that fit the skeleton
    const auto chains = skeleton_.chains();
    for (size_t c = 0; c < chains.size(); ++c) {
      const Vec3 p = models_[static_cast<size_t>(chains[c].joints.back())].Apply(
          chains[c].effector_offset_m);
      if (samples_ > 0) path_m_[c] += (p - effectors_[c]).norm();
      effectors_[c] = p;
    }
    if (samples_ > 0) {
      for (size_t j = 0; j < angle_rad_.size(); ++j) {
        angle_rad_[j] += AngleBetween(last_.local_rotations[j], pose.local_rotations[j]);
      }
    }
    last_.local_rotations = pose.local_rotations;  // no allocation after the first
    ++samples_;
  }

  int samples() const { return samples_; }
  const std::vector<double>& path_m() const { return path_m_; }
  const std::vector<double>& angle_rad() const { return angle_rad_; }

 private:
  const Skeleton& skeleton_;
  std::vector<Transform> models_;
  std::vector<double> path_m_;     // per chain
  std::vector<double> angle_rad_;  // per joint
  std::vector<Vec3> effectors_;    // per chain, at the last sample
  Pose last_;
  int samples_ = 0;
};

Result<void> CheckOptions(const ComplexityOptions& o) {
  if (!(o.effector_threshold_m >= 0.0) || !std::isfinite(o.effector_threshold_m)) {
    return Fail(ErrorCode::kInvalidArgument,
                "pose complexity: effector_threshold_m must be a finite number >= 0");
  }
  if (!(o.joint_threshold_rad >= 0.0) || !std::isfinite(o.joint_threshold_rad)) {
    return Fail(ErrorCode::kInvalidArgument,
                "pose complexity: joint_threshold_rad must be a finite number >= 0");
  }
  if (!(o.max_step_s > 0.0) || !std::isfinite(o.max_step_s)) {
    return Fail(ErrorCode::kInvalidArgument,
                "pose complexity: max_step_s must be a finite number > 0");
  }
  if (o.min_steps_per_span < 1) {
    return Fail(ErrorCode::kInvalidArgument, "pose complexity: min_steps_per_span must be >= 1");
  }
  return {};
}

// Samples the track's motion from its first key to its last into `acc`.
Result<void> Walk(const Skeleton& skeleton, const KeyPoseTrack& track,
                  Interpolation interpolation, const ComplexityOptions& options,
                  Accumulator* acc) {
  auto sampler = PoseSampler::Create(skeleton, track, interpolation);
  if (!sampler) return Fail(sampler.error());
  const auto keys = track.keys();
  Pose pose;
  acc->Add(keys.front().pose);
  for (size_t s = 0; s + 1 < keys.size(); ++s) {
    const double t0 = keys[s].time_s, h = keys[s + 1].time_s - t0;
    const double wanted = std::ceil(h / options.max_step_s);
    const auto steps = static_cast<int64_t>(
        std::clamp(wanted, static_cast<double>(options.min_steps_per_span), kMaxStepsPerSpan));
    for (int64_t k = 1; k < steps; ++k) {
      const double t = t0 + h * static_cast<double>(k) / static_cast<double>(steps);
      if (auto r = sampler->Sample(t, &pose); !r) return Fail(r.error());
      acc->Add(pose);
    }
    acc->Add(keys[s + 1].pose);
  }
  return {};
}

bool AllowsRotation(const JointLimit& l) {
  switch (l.type) {
    case JointType::kFree: return true;
    case JointType::kHinge: return l.max_rad > l.min_rad;
    case JointType::kBall:
      return l.swing_a_pos_rad > 0.0 || l.swing_a_neg_rad > 0.0 || l.swing_b_pos_rad > 0.0 ||
             l.swing_b_neg_rad > 0.0 || l.twist_max_rad > l.twist_min_rad;
  }
  return true;
}

PoseComplexity Finish(const Skeleton& skeleton, const Accumulator& acc,
                      const ComplexityOptions& options) {
  PoseComplexity c;
  c.samples = acc.samples();
  const auto chains = skeleton.chains();
  double path_sum = 0.0;
  for (size_t i = 0; i < chains.size(); ++i) {
    const double path = acc.path_m()[i];
    const bool moved = path > options.effector_threshold_m;
    c.effector_paths.push_back({chains[i].name, path, moved});
    path_sum += path;
    c.effectors_moved += moved ? 1 : 0;
  }
  c.effectors = static_cast<int>(chains.size());
  double angle_sum = 0.0;
  for (int j : MovableJoints(skeleton)) {
    const double angle = acc.angle_rad()[static_cast<size_t>(j)];
    const bool changed = angle > options.joint_threshold_rad;
    c.joint_turns.push_back({j, skeleton.name(j), angle, changed});
    angle_sum += angle;
    c.joints_changed += changed ? 1 : 0;
  }
  c.movable_joints = static_cast<int>(c.joint_turns.size());
  c.mean_effector_path_m = c.effectors > 0 ? path_sum / c.effectors : 0.0;
  c.mean_joint_angle_rad = c.movable_joints > 0 ? angle_sum / c.movable_joints : 0.0;
  c.t_m = c.mean_effector_path_m * c.effectors_moved;
  c.r_rad = c.mean_joint_angle_rad * c.joints_changed;
  c.k = c.t_m + c.r_rad;
  return c;
}

// A two-key track: `from` at 0 s, `to` at 1 s.
Result<KeyPoseTrack> TwoKeys(const Skeleton& skeleton, const Pose& from, const Pose& to) {
  KeyPoseTrack track;
  if (auto r = track.Insert(skeleton, KeyPose{0.0, 0, from}); !r) return Fail(r.error());
  if (auto r = track.Insert(skeleton, KeyPose{1.0, 0, to}); !r) return Fail(r.error());
  return track;
}

}  // namespace

std::vector<int> MovableJoints(const Skeleton& skeleton) {
  std::vector<int> joints;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (skeleton.parent(j) == Skeleton::kNoParent) continue;
    if (!AllowsRotation(skeleton.limits()[static_cast<size_t>(j)])) continue;
    joints.push_back(j);
  }
  return joints;
}

Result<PoseComplexity> MeasureComplexity(const Skeleton& skeleton, const KeyPoseTrack& track,
                                         const ComplexityOptions& options) {
  if (auto r = CheckOptions(options); !r) return Fail(r.error());
  if (auto r = track.CheckFits(skeleton); !r) return Fail(r.error());
  Accumulator acc(skeleton);
  if (options.from_rest) {
    auto lead_in = TwoKeys(skeleton, Pose::Rest(skeleton), track.keys().front().pose);
    if (!lead_in) return Fail(lead_in.error());
    if (auto r = Walk(skeleton, *lead_in, Interpolation::kSlerp, options, &acc); !r) {
      return Fail(r.error());
    }
  }
  if (auto r = Walk(skeleton, track, options.interpolation, options, &acc); !r) {
    return Fail(r.error());
  }
  return Finish(skeleton, acc, options);
}

Result<PoseComplexity> MeasurePoseChange(const Skeleton& skeleton, const Pose& from,
                                         const Pose& to, const ComplexityOptions& options) {
  if (auto r = CheckOptions(options); !r) return Fail(r.error());
  auto track = TwoKeys(skeleton, from, to);
  if (!track) return Fail(track.error());
  Accumulator acc(skeleton);
  if (auto r = Walk(skeleton, *track, Interpolation::kSlerp, options, &acc); !r) {
    return Fail(r.error());
  }
  return Finish(skeleton, acc, options);
}

}  // namespace pb
