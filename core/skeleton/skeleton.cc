#include "core/skeleton/skeleton.h"

#include <algorithm>
#include <functional>

#include "core/skeleton/skeleton_builder.h"

namespace pb {

std::optional<int> Skeleton::FindJoint(std::string_view name) const {
  auto it = by_name_.find(std::string(name));
  if (it == by_name_.end()) return std::nullopt;
  return it->second;
}

const Chain* Skeleton::FindChain(std::string_view name) const {
  for (const Chain& c : chains_) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

RawSkeleton Skeleton::ToRaw() const {
  RawSkeleton raw;
  // Pointers into vectors would dangle as siblings are appended, so build
  // the tree recursively from the flat parent array.
  std::function<RawJoint(int)> make = [&](int j) {
    RawJoint joint{names_[Index(j)], rest_locals_[Index(j)], {}, limits_[Index(j)]};
    for (int c = j + 1; c < num_joints(); ++c) {
      if (parents_[Index(c)] == j) joint.children.push_back(make(c));
    }
    return joint;
  };
  for (int j = 0; j < num_joints(); ++j) {
    if (parents_[Index(j)] == kNoParent) raw.roots.push_back(make(j));
  }
  for (const Chain& c : chains_) {
    raw.chains.push_back({c.name, names_[Index(c.joints.front())],
                          names_[Index(c.joints.back())], c.effector_offset_m});
  }
  return raw;
}

Result<Skeleton> BuildSkeleton(const RawSkeleton& raw) {
  Skeleton s;
  std::string problem;
  std::function<bool(const RawJoint&, int)> add = [&](const RawJoint& j,
                                                       int parent) {
    if (j.name.empty()) {
      problem = "a joint has an empty name";
      return false;
    }
    if (s.by_name_.count(j.name) != 0) {
      problem = "joint name '" + j.name + "' appears twice";
      return false;
    }
    if (!IsUnit(j.rest_local.rotation)) {
      problem = "joint '" + j.name + "' has a rest rotation that is not a unit quaternion";
      return false;
    }
    if (!j.rest_local.translation_m.allFinite()) {
      problem = "joint '" + j.name + "' has a non-finite rest translation";
      return false;
    }
    const int index = s.num_joints();
    s.names_.push_back(j.name);
    s.parents_.push_back(parent);
    Transform rest = j.rest_local;
    rest.rotation.normalize();
    s.rest_locals_.push_back(rest);
    s.limits_.push_back(j.limit);
    s.by_name_.emplace(j.name, index);
    for (const RawJoint& c : j.children) {
      if (!add(c, index)) return false;
    }
    return true;
  };
  for (const RawJoint& root : raw.roots) {
    if (!add(root, Skeleton::kNoParent)) {
      return Fail(ErrorCode::kInvalidArgument, "invalid skeleton: " + problem);
    }
  }
  if (s.num_joints() == 0) {
    return Fail(ErrorCode::kInvalidArgument, "invalid skeleton: it has no joint");
  }
  for (const RawChain& rc : raw.chains) {
    auto root = s.FindJoint(rc.root);
    auto tip = s.FindJoint(rc.tip);
    if (!root || !tip) {
      return Fail(ErrorCode::kInvalidArgument,
                  "invalid skeleton: chain '" + rc.name + "' names unknown joint '" +
                      (root ? rc.tip : rc.root) + "'");
    }
    if (!rc.effector_offset_m.allFinite()) {
      return Fail(ErrorCode::kInvalidArgument,
                  "invalid skeleton: chain '" + rc.name + "' has a non-finite effector offset");
    }
    Chain chain{rc.name, {}, rc.effector_offset_m};
    for (int j = *tip; j != Skeleton::kNoParent; j = s.parent(j)) {
      chain.joints.push_back(j);
      if (j == *root) break;
    }
    if (chain.joints.back() != *root) {
      return Fail(ErrorCode::kInvalidArgument,
                  "invalid skeleton: chain '" + rc.name + "': '" + rc.tip +
                      "' does not descend from '" + rc.root + "'");
    }
    std::reverse(chain.joints.begin(), chain.joints.end());
    s.chains_.push_back(std::move(chain));
  }
  return s;
}

}  // namespace pb
