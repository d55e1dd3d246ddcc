#include "devices/pose_mixer.h"

#include <algorithm>

#include "core/math/quat.h"
#include "devices/touch_gestures.h"

namespace pb {
namespace {

// The root moves the body region when it travels more than this.
constexpr double kRootThresholdM = 0.001;

}  // namespace

std::optional<MixRule> ParseMixRule(std::string_view name) {
  if (name == "ownership") return MixRule::kOwnership;
  if (name == "last-writer") return MixRule::kLastWriter;
  if (name == "priority") return MixRule::kPriority;
  return std::nullopt;
}

std::string_view MixRuleName(MixRule rule) {
  switch (rule) {
    case MixRule::kOwnership: return "ownership";
    case MixRule::kLastWriter: return "last-writer";
    case MixRule::kPriority: return "priority";
  }
  return "?";
}

PoseMixer::PoseMixer(const Skeleton& skeleton, MixConfig config)
    : skeleton_(&skeleton), config_(std::move(config)), pose_(Pose::Rest(skeleton)) {}

Result<PoseMixer> PoseMixer::Create(const Skeleton& skeleton, MixConfig config) {
  PoseMixer m(skeleton, std::move(config));
  m.regions_.push_back(Region{std::string(kBodyRegion), {}, {}, {}});
  for (const Chain& c : skeleton.chains()) {
    if (c.name == kBodyRegion) {
      return Fail(ErrorCode::kInvalidArgument,
                  "the skeleton has a chain named 'body', the mixer's name for the joints in no "
                  "chain");
    }
    m.regions_.push_back(Region{c.name, {}, {}, {}});
  }
  const int n = skeleton.num_joints();
  m.region_of_joint_.assign(static_cast<size_t>(n), 0);
  for (int j = 0; j < n; ++j) {
    int region = -1;
    const auto chains = skeleton.chains();
    for (size_t c = 0; c < chains.size() && region < 0; ++c) {
      if (std::find(chains[c].joints.begin(), chains[c].joints.end(), j) != chains[c].joints.end()) {
        region = static_cast<int>(c) + 1;
      }
    }
    if (region < 0) {
      const int parent = skeleton.parent(j);  // parents come first
      region = parent == Skeleton::kNoParent ? 0 : m.region_of_joint_[static_cast<size_t>(parent)];
    }
    m.region_of_joint_[static_cast<size_t>(j)] = region;
    m.regions_[static_cast<size_t>(region)].joints.push_back(j);
  }
  for (const Region& r : m.regions_) m.region_names_.push_back(r.name);
  for (const auto& [region, source] : m.config_.owners) {
    if (std::find(m.region_names_.begin(), m.region_names_.end(), region) == m.region_names_.end()) {
      std::string known;
      for (const std::string& r : m.region_names_) known += (known.empty() ? "" : ", ") + r;
      return Fail(ErrorCode::kNotFound,
                  "owner given for '" + region + "', which is not a region (" + known + ")");
    }
  }
  m.PickOwners(0.0);
  return m;
}

const std::string& PoseMixer::region_of(int joint) const {
  return region_names_[static_cast<size_t>(region_of_joint_[static_cast<size_t>(joint)])];
}

std::string PoseMixer::owner(std::string_view region) const {
  for (const Region& r : regions_) {
    if (r.name == region) return r.owner;
  }
  return {};
}

Result<PoseMixer::Source*> PoseMixer::SourceNamed(std::string_view name, bool is_ik) {
  auto it = sources_.find(name);
  if (it == sources_.end()) {
    it = sources_.emplace(std::string(name), Source{std::string(name), is_ik, {}, {}}).first;
  }
  if (it->second.is_ik != is_ik) {
    return Fail(ErrorCode::kInvalidArgument,
                "source '" + std::string(name) + "' offered " +
                    (is_ik ? "IK targets" : "a pose") + " but is a " +
                    (it->second.is_ik ? "source of IK targets" : "pose source"));
  }
  return &it->second;
}

Result<void> PoseMixer::OfferPose(std::string_view source, const Pose& pose, double t_s) {
  if (pose.local_rotations.size() != static_cast<size_t>(skeleton_->num_joints())) {
    return Fail(ErrorCode::kInvalidArgument,
                "pose from '" + std::string(source) + "' has " +
                    std::to_string(pose.local_rotations.size()) + " joints; the skeleton has " +
                    std::to_string(skeleton_->num_joints()));
  }
  auto named = SourceNamed(source, false);
  if (!named) return Fail(named.error());
  Source& s = **named;
  for (Region& r : regions_) {
    auto [it, fresh] = r.writers.try_emplace(std::string(source));
    Writer& w = it->second;
    bool moved = fresh || w.at_write.size() != r.joints.size();
    for (size_t k = 0; k < r.joints.size() && !moved; ++k) {
      const Quat& now = pose.local_rotations[static_cast<size_t>(r.joints[k])];
      moved = AngleBetween(w.at_write[k], now) > config_.change_threshold_rad;
    }
    if (!moved && r.name == kBodyRegion) {
      moved = (pose.root_translation_m - w.root_at_write_m).norm() > kRootThresholdM;
    }
    if (!moved) continue;
    w.last_write_s = t_s;
    w.at_write.clear();
    for (int j : r.joints) w.at_write.push_back(pose.local_rotations[static_cast<size_t>(j)]);
    w.root_at_write_m = pose.root_translation_m;
  }
  s.pose = pose;
  PickOwners(t_s);
  return Rebuild();  // solves again the targets IK sources hold
}

Result<void> PoseMixer::OfferCommand(std::string_view source, const PoseCommand& command,
                                     double t_s) {
  std::map<std::string, IkTarget> targets;
  for (const IkTarget& t : command.ik_targets) {
    if (!skeleton_->FindChain(t.chain)) {
      return Fail(ErrorCode::kNotFound, "IK target for chain '" + t.chain +
                                            "', which the skeleton does not have");
    }
    targets[t.chain] = t;
  }
  auto named = SourceNamed(source, true);
  if (!named) return Fail(named.error());
  Source& s = **named;
  for (Region& r : regions_) {
    if (r.name == kBodyRegion) continue;
    Writer& w = r.writers[std::string(source)];
    w.ik_active = targets.count(r.name) > 0;
    if (w.ik_active) w.last_write_s = t_s;
  }
  s.targets = std::move(targets);
  PickOwners(t_s);
  return Rebuild();
}

void PoseMixer::PickOwners(double t_s) {
  for (Region& r : regions_) {
    switch (config_.rule) {
      case MixRule::kOwnership: {
        auto it = config_.owners.find(r.name);
        r.owner = it != config_.owners.end() ? it->second : config_.default_owner;
        break;
      }
      case MixRule::kLastWriter: {
        // The latest writer; at a tie the region stays where it is.
        auto cur = r.writers.find(r.owner);
        std::string best = r.owner;
        double best_s = cur == r.writers.end() ? -1e300 : cur->second.last_write_s;
        for (const auto& [name, w] : r.writers) {
          if (w.last_write_s > best_s) {
            best = name;
            best_s = w.last_write_s;
          }
        }
        if (best_s > -1e300) r.owner = best;
        break;
      }
      case MixRule::kPriority: {
        const std::string* best = nullptr;
        int best_priority = 0;
        double best_time = 0.0;
        for (const auto& [name, w] : r.writers) {
          const bool ik = sources_.at(name).is_ik;
          const bool active = ik ? w.ik_active : t_s - w.last_write_s <= config_.hold_s;
          if (!active) continue;
          auto p = config_.priorities.find(name);
          const int priority = p == config_.priorities.end() ? 0 : p->second;
          if (!best || priority > best_priority ||
              (priority == best_priority && w.last_write_s > best_time)) {
            best = &name;
            best_priority = priority;
            best_time = w.last_write_s;
          }
        }
        if (best) r.owner = *best;  // nobody active: the region stays with its last owner
        break;
      }
    }
  }
}

Result<void> PoseMixer::Rebuild() {
  PoseCommand solve;
  std::vector<const Region*> solved;
  for (const Region& r : regions_) {
    auto it = sources_.find(r.owner);
    if (it == sources_.end()) continue;  // nobody yet: keep the pose
    const Source& s = it->second;
    if (s.is_ik) {
      auto t = s.targets.find(r.name);
      if (t != s.targets.end()) {
        solve.ik_targets.push_back(t->second);
        solved.push_back(&r);
      }
      continue;  // let go of: the region keeps its pose
    }
    if (!s.pose) continue;
    for (int j : r.joints) {
      pose_.local_rotations[static_cast<size_t>(j)] = s.pose->local_rotations[static_cast<size_t>(j)];
    }
    if (r.name == kBodyRegion) pose_.root_translation_m = s.pose->root_translation_m;
  }
  if (solve.ik_targets.empty()) return {};
  // The chains' targets, solved on the pose the other regions set.
  auto applied = ApplyPoseCommand(*skeleton_, pose_, solve, nullptr);
  if (!applied) return Fail(applied.error());
  for (const Region* r : solved) {
    for (int j : r->joints) {
      pose_.local_rotations[static_cast<size_t>(j)] =
          applied->pose.local_rotations[static_cast<size_t>(j)];
    }
  }
  return {};
}

}  // namespace pb
