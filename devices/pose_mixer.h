// devices/pose_mixer.h: several input sources driving one skeleton.
//
// A puppet and a touchscreen (or two touch sources) may pose the same
// skeleton together: say the puppet sets the torso and legs while the
// fingers refine the hands. The mixer splits the skeleton into regions and
// gives each region to one source at a time:
//   - one region per kinematic chain ("l_arm", "r_leg", ...), holding the
//     chain's joints and every joint below them that no other chain holds
//     (a hand moves with its arm);
//   - "body": every other joint (pelvis, spine, head), and the root
//     translation.
// Sources offer either whole poses (FK: puppets; OfferPose) or IK targets
// per chain (touch gestures; OfferCommand). Which source a region follows is
// the rule's choice (docs/devices/several-sources.md):
//   kOwnership   fixed: owners[region], else default_owner. Others' writes
//                to the region are ignored.
//   kLastWriter  the source that last wrote the region. A pose writes a
//                region only when it moved it (some joint of the region by
//                more than change_threshold_rad since that source's previous
//                pose), so a puppet held still does not take back a hand
//                the fingers just placed; an IK target always writes.
//   kPriority    among the sources active on the region, the highest
//                priorities[source] (unlisted: 0), ties to the last writer.
//                An IK source is active while its latest command targets the
//                region; a pose source for hold_s after it last moved it.
// Regions follow their source every time the mixer updates: an IK target
// is solved again on the current pose after a pose source moved the body,
// so a hand the fingers hold stays where they put it while the puppet bends
// the torso. A region nobody has written keeps its last pose.
//
// Ownership: the mixer borrows the skeleton (it must outlive the mixer).
// Pure and deterministic (times come with the offers). Thread safety: one
// thread.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/animation/pose.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"
#include "devices/pose_command.h"

namespace pb {

enum class MixRule { kOwnership, kLastWriter, kPriority };

// "ownership", "last-writer", "priority"; nullopt for others.
std::optional<MixRule> ParseMixRule(std::string_view name);
std::string_view MixRuleName(MixRule rule);

inline constexpr std::string_view kBodyRegion = "body";

struct MixConfig {
  MixRule rule = MixRule::kOwnership;
  std::map<std::string, std::string, std::less<>> owners;  // kOwnership: region -> source
  std::string default_owner;                               // kOwnership: the other regions
  std::map<std::string, int, std::less<>> priorities;      // kPriority: source -> priority
  double change_threshold_rad = 0.0087;  // 0.5 degrees
  double hold_s = 0.5;
};

class PoseMixer {
 public:
  // Fails with kNotFound for an owners key that is neither a chain nor
  // "body", and kInvalidArgument for a skeleton with a chain named "body".
  static Result<PoseMixer> Create(const Skeleton& skeleton, MixConfig config);

  // A whole pose from a pose (FK) source at time t_s. kInvalidArgument for a
  // pose of another skeleton's size, or a source that offered IK targets
  // before; a held IK target that no longer solves gives the solver's error
  // (the pose is then the other regions' update, that chain as it was).
  Result<void> OfferPose(std::string_view source, const Pose& pose, double t_s);
  // IK targets from an IK source at time t_s: the whole wanted state of the
  // chains it names; chains it no longer names it lets go of. The command's
  // camera change is the caller's to apply. Errors are the solvers', and
  // kInvalidArgument for a source that offered poses before.
  Result<void> OfferCommand(std::string_view source, const PoseCommand& command, double t_s);

  const Pose& pose() const { return pose_; }
  // The regions: "body" first, then the chains in skeleton order.
  const std::vector<std::string>& regions() const { return region_names_; }
  // The region of joint j.
  const std::string& region_of(int joint) const;
  // The source the region follows now ("" if none yet).
  std::string owner(std::string_view region) const;

 private:
  struct Writer {
    double last_write_s = -1e300;  // when it last wrote the region
    bool ik_active = false;        // IK: its latest command targets the region
    std::vector<Quat> at_write;    // pose sources: the region's joints when it last wrote
    Vec3 root_at_write_m = Vec3::Zero();  // and the root, for "body"
  };
  struct Source {
    std::string name;
    bool is_ik = false;
    std::optional<Pose> pose;                  // a pose source's latest pose
    std::map<std::string, IkTarget> targets;   // an IK source's live targets, by chain
  };
  struct Region {
    std::string name;
    std::vector<int> joints;
    std::map<std::string, Writer, std::less<>> writers;  // by source
    std::string owner;
  };

  PoseMixer(const Skeleton& skeleton, MixConfig config);
  Result<Source*> SourceNamed(std::string_view name, bool is_ik);
  void PickOwners(double t_s);
  Result<void> Rebuild();

  const Skeleton* skeleton_;
  MixConfig config_;
  std::vector<Region> regions_;
  std::vector<std::string> region_names_;
  std::vector<int> region_of_joint_;
  std::map<std::string, Source, std::less<>> sources_;
  Pose pose_;
};

}  // namespace pb
