// core/skeleton/skeleton.h: the frozen, flat runtime skeleton.
//
// Joints are stored depth-first with every parent before its children, so
// forward kinematics is one loop over parents(). A Skeleton is immutable and
// move-only; only BuildSkeleton() makes one. Everything that works on poses
// borrows it by const reference and sizes its buffers with num_joints().
//
// Thread safety: const after construction; share freely between threads.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/math/transform.h"
#include "core/result.h"
#include "core/skeleton/raw_skeleton.h"

namespace pb {

struct Chain {
  std::string name;
  // Joint indices from the chain's root to its tip, parents first.
  std::vector<int> joints;
  // The end effector in the tip joint's local frame, metres.
  Vec3 effector_offset_m = Vec3::Zero();
};

class Skeleton {
 public:
  static constexpr int kNoParent = -1;

  Skeleton(Skeleton&&) = default;
  Skeleton& operator=(Skeleton&&) = default;
  Skeleton(const Skeleton&) = delete;
  Skeleton& operator=(const Skeleton&) = delete;

  int num_joints() const { return static_cast<int>(names_.size()); }
  std::span<const std::string> names() const { return names_; }
  std::span<const int> parents() const { return parents_; }
  // Rest transforms relative to the parent (model space for roots).
  std::span<const Transform> rest_locals() const { return rest_locals_; }
  std::span<const Chain> chains() const { return chains_; }
  // Per joint: the allowed rotations relative to the rest rotation.
  std::span<const JointLimit> limits() const { return limits_; }

  const std::string& name(int joint) const { return names_[Index(joint)]; }
  int parent(int joint) const { return parents_[Index(joint)]; }

  std::optional<int> FindJoint(std::string_view name) const;
  const Chain* FindChain(std::string_view name) const;

  // A deep copy, as an editable raw skeleton (for scaling or re-export).
  RawSkeleton ToRaw() const;

 private:
  friend Result<Skeleton> BuildSkeleton(const RawSkeleton& raw);
  Skeleton() = default;
  static size_t Index(int joint) { return static_cast<size_t>(joint); }

  std::vector<std::string> names_;
  std::vector<int> parents_;
  std::vector<Transform> rest_locals_;
  std::vector<JointLimit> limits_;
  std::vector<Chain> chains_;
  std::unordered_map<std::string, int> by_name_;
};

}  // namespace pb
