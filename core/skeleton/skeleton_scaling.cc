#include "core/skeleton/skeleton_scaling.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pb {
namespace {

constexpr double kMinHeight_m = 0.4, kMaxHeight_m = 2.8;
constexpr double kMinSegmentRatio = 0.5, kMaxSegmentRatio = 2.0;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// " (centimetres?)" when value / expected is near the factor of a unit that
// people type by mistake; "" otherwise.
std::string UnitHint(double value, double expected) {
  struct Unit {
    double per_metre;
    const char* name;
  };
  static constexpr Unit kUnits[] = {{100.0, "centimetres"}, {1000.0, "millimetres"},
                                    {39.37, "inches"}, {3.281, "feet"}};
  const double ratio = value / expected;
  const char* best = nullptr;
  double best_distance = std::log(1.5);
  for (const Unit& u : kUnits) {
    const double d = std::abs(std::log(ratio / u.per_metre));
    if (d < best_distance) {
      best_distance = d;
      best = u.name;
    }
  }
  return best ? std::string(" (") + best + "?)" : std::string();
}

Result<void> CheckPositive(const char* what, double v) {
  if (!std::isfinite(v) || !(v > 0.0)) {
    return Fail(ErrorCode::kInvalidArgument,
                std::string("speaker ") + what + " must be a finite length > 0 m, not " + Num(v));
  }
  return {};
}

struct Found {
  RawJoint* joint = nullptr;
  RawJoint* parent = nullptr;
};

Found Find(std::vector<RawJoint>& joints, RawJoint* parent, std::string_view name) {
  for (RawJoint& j : joints) {
    if (j.name == name) return {&j, parent};
    if (Found f = Find(j.children, &j, name); f.joint) return f;
  }
  return {};
}

// The rest model-space position of joint `name`, or nullopt.
std::optional<Vec3> ModelPosition(const std::vector<RawJoint>& joints, const Transform& parent,
                                  std::string_view name) {
  for (const RawJoint& j : joints) {
    const Transform model = parent * j.rest_local;
    if (j.name == name) return model.translation_m;
    if (auto p = ModelPosition(j.children, model, name)) return p;
  }
  return std::nullopt;
}

void ScaleTranslations(std::vector<RawJoint>& joints, double s) {
  for (RawJoint& j : joints) {
    j.rest_local.translation_m *= s;
    ScaleTranslations(j.children, s);
  }
}

// Fails with kOutOfRange unless `value` is within the plausible ratios of
// `expected` (the height-scaled source length).
Result<void> CheckPlausible(const char* what, double value, double expected, double height_m) {
  const double ratio = value / expected;
  if (ratio >= kMinSegmentRatio && ratio <= kMaxSegmentRatio) return {};
  return Fail(ErrorCode::kOutOfRange,
              std::string("speaker ") + what + " = " + Num(value) + " m is " + Num(ratio) +
                  " times the " + Num(expected) + " m expected for a " + Num(height_m) +
                  " m speaker (allowed: " + Num(kMinSegmentRatio) + " to " +
                  Num(kMaxSegmentRatio) + " times); lengths are metres" +
                  UnitHint(value, expected));
}

// Sets the length of the segment ending at joint side+`joint` on both sides.
Result<void> SetSegment(RawSkeleton& raw, const char* what, const char* joint, double length_m,
                        double height_m) {
  for (const char* side : {"l_", "r_"}) {
    const std::string name = std::string(side) + joint;
    Found f = Find(raw.roots, nullptr, name);
    if (!f.joint) {
      return Fail(ErrorCode::kNotFound, std::string("cannot apply speaker ") + what +
                                            ": the skeleton has no joint '" + name + "'");
    }
    Vec3& t = f.joint->rest_local.translation_m;
    const double current = t.norm();
    if (!(current > 0.0)) {
      return Fail(ErrorCode::kUnsupported, std::string("cannot apply speaker ") + what +
                                               ": joint '" + name +
                                               "' sits on its parent (zero-length segment)");
    }
    if (auto r = CheckPlausible(what, length_m, current, height_m); !r) return r;
    t *= length_m / current;
  }
  return {};
}

Result<void> SetHand(RawSkeleton& raw, double length_m, double height_m) {
  for (const char* tip : {"l_wrist", "r_wrist"}) {
    bool any = false;
    for (RawChain& c : raw.chains) {
      if (c.tip != tip) continue;
      any = true;
      const double current = c.effector_offset_m.norm();
      if (!(current > 0.0)) {
        return Fail(ErrorCode::kUnsupported, "cannot apply speaker hand_m: chain '" + c.name +
                                                 "' has its effector on the wrist");
      }
      if (auto r = CheckPlausible("hand_m", length_m, current, height_m); !r) return r;
      c.effector_offset_m *= length_m / current;
    }
    if (!any) {
      return Fail(ErrorCode::kNotFound, std::string("cannot apply speaker hand_m: no chain ends at '") +
                                            tip + "'");
    }
  }
  return {};
}

// Moves the l_/r_ `joint` pair apart (or together) about their midpoint.
Result<void> SetWidth(RawSkeleton& raw, const char* what, const char* joint, double width_m,
                      double height_m) {
  const std::string ln = std::string("l_") + joint, rn = std::string("r_") + joint;
  Found l = Find(raw.roots, nullptr, ln), r = Find(raw.roots, nullptr, rn);
  if (!l.joint || !r.joint) {
    return Fail(ErrorCode::kNotFound, std::string("cannot apply speaker ") + what +
                                          ": the skeleton has no joint '" +
                                          (l.joint ? rn : ln) + "'");
  }
  if (l.parent != r.parent) {
    return Fail(ErrorCode::kUnsupported, std::string("cannot apply speaker ") + what + ": '" +
                                             ln + "' and '" + rn + "' have different parents");
  }
  Vec3& tl = l.joint->rest_local.translation_m;
  Vec3& tr = r.joint->rest_local.translation_m;
  const double current = (tl - tr).norm();
  if (!(current > 0.0)) {
    return Fail(ErrorCode::kUnsupported, std::string("cannot apply speaker ") + what + ": '" +
                                             ln + "' and '" + rn + "' coincide");
  }
  if (auto c = CheckPlausible(what, width_m, current, height_m); !c) return c;
  const Vec3 mid = 0.5 * (tl + tr), half = 0.5 * (tl - tr) * (width_m / current);
  tl = mid + half;
  tr = mid - half;
  return {};
}

std::optional<double> LowerAnkleHeight(const RawSkeleton& raw) {
  auto l = ModelPosition(raw.roots, Transform::Identity(), "l_ankle");
  auto r = ModelPosition(raw.roots, Transform::Identity(), "r_ankle");
  if (!l || !r) return std::nullopt;
  return std::min(l->y(), r->y());
}

}  // namespace

Result<RawSkeleton> ScaleToSpeaker(const RawSkeleton& source, const SpeakerMeasurements& speaker,
                                   double source_height_m) {
  if (auto r = CheckPositive("height_m", speaker.height_m); !r) return Fail(r.error());
  if (!std::isfinite(source_height_m) || !(source_height_m > 0.0)) {
    return Fail(ErrorCode::kInvalidArgument,
                "the source skeleton's height must be a finite length > 0 m, not " +
                    Num(source_height_m));
  }
  if (speaker.height_m < kMinHeight_m || speaker.height_m > kMaxHeight_m) {
    return Fail(ErrorCode::kOutOfRange,
                "speaker height_m = " + Num(speaker.height_m) + " m is outside " +
                    Num(kMinHeight_m) + " to " + Num(kMaxHeight_m) + " m; lengths are metres" +
                    UnitHint(speaker.height_m, 1.7));
  }
  const std::pair<const char*, const std::optional<double>*> given[] = {
      {"upper_arm_m", &speaker.upper_arm_m}, {"forearm_m", &speaker.forearm_m},
      {"hand_m", &speaker.hand_m},           {"thigh_m", &speaker.thigh_m},
      {"shank_m", &speaker.shank_m},         {"shoulder_width_m", &speaker.shoulder_width_m},
      {"hip_width_m", &speaker.hip_width_m}};
  for (const auto& [what, value] : given) {
    if (*value) {
      if (auto r = CheckPositive(what, **value); !r) return Fail(r.error());
    }
  }

  RawSkeleton raw = source;
  const double s = speaker.height_m / source_height_m;
  ScaleTranslations(raw.roots, s);
  for (RawChain& c : raw.chains) c.effector_offset_m *= s;
  const std::optional<double> ankle_before = LowerAnkleHeight(raw);

  const double h = speaker.height_m;
  struct Segment {
    const char* what;
    const char* joint;
    const std::optional<double>* value;
  };
  const Segment segments[] = {{"upper_arm_m", "elbow", &speaker.upper_arm_m},
                              {"forearm_m", "wrist", &speaker.forearm_m},
                              {"thigh_m", "knee", &speaker.thigh_m},
                              {"shank_m", "ankle", &speaker.shank_m}};
  for (const Segment& seg : segments) {
    if (!*seg.value) continue;
    if (auto r = SetSegment(raw, seg.what, seg.joint, **seg.value, h); !r) return Fail(r.error());
  }
  if (speaker.hand_m) {
    if (auto r = SetHand(raw, *speaker.hand_m, h); !r) return Fail(r.error());
  }
  if (speaker.shoulder_width_m) {
    if (auto r = SetWidth(raw, "shoulder_width_m", "shoulder", *speaker.shoulder_width_m, h); !r) {
      return Fail(r.error());
    }
  }
  if (speaker.hip_width_m) {
    if (auto r = SetWidth(raw, "hip_width_m", "hip", *speaker.hip_width_m, h); !r) {
      return Fail(r.error());
    }
  }
  if ((speaker.thigh_m || speaker.shank_m) && ankle_before && !raw.roots.empty()) {
    const std::optional<double> ankle_after = LowerAnkleHeight(raw);
    raw.roots.front().rest_local.translation_m.y() += *ankle_before - *ankle_after;
  }
  return raw;
}

}  // namespace pb
