// core/formats/anvil_spec.h: an ANVIL coding scheme (the "specification" an
// annotation file names in <head><specification src=...>).
//
// A spec declares the tracks an annotation may hold: track-specs, possibly
// inside (nested) <group>s, whose full names are group-qualified
// ("gesture.phase"), set-specs, and the attributes of each with their value
// type. posebridge adds one value type, TimestampedPose, for key poses of a
// skeleton:
//   <attribute name="pose" valuetype="TimestampedPose" skeleton="default"/>
// (skeleton: "default" for pb::DefaultHumanoid, or the path of a COLLADA
// file). See docs/formats/anvil-pose.md.
//
// Reading covers what ANVIL's own specs use (head valuesets, inline value-el
// sets, groups, docs, comments, ISO-8859-1 or UTF-8 or UTF-16). What posebridge
// does not interpret (colours, keys, docs, config-spatial, ...) is not
// modelled, but it is not lost either: an AnvilSpec is immutable, and
// Serialize() returns exactly the bytes it was parsed from, so Save() copies a
// spec faithfully. Tolerated oddities (such as ANVIL's accepted misspelled root
// <annotaion-spec>) are reported in warnings().
//
// Ownership: a plain value that owns its data; copy and move freely.
// Thread safety: const methods may be called from any thread.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace pb {

inline constexpr std::string_view kTimestampedPoseValueType = "TimestampedPose";

struct AnvilAttributeSpec {
  std::string name;
  // As written: "String", "Boolean", "MultiLink(words)", a head valueset name,
  // "TimestampedPose", ...; empty for an inline set of <value-el>.
  std::string valuetype;
  // Only for valuetype "TimestampedPose": "default" or a COLLADA path
  // ("default" when the attribute does not say).
  std::string skeleton;
  // The labels of a value set, trimmed, in order: the inline <value-el>s, or
  // those of the head <valueset> that `valuetype` names. Empty otherwise.
  std::vector<std::string> values;
};

struct AnvilTrackSpec {
  // Group-qualified: "group.track" for a track-spec inside <group name=group>.
  std::string name;
  // "primary", "primarypoint", "span", "singleton", "subdivision",
  // "waveform", ...; "set" for a <set-spec>.
  std::string type;
  // The referenced track for span, singleton and subdivision ("" otherwise).
  std::string ref;
  std::vector<AnvilAttributeSpec> attributes;

  const AnvilAttributeSpec* FindAttribute(std::string_view attribute) const;
};

class AnvilSpec {
 public:
  // ReadFile + Parse. Errors carry the path.
  static Result<AnvilSpec> Load(const std::string& path);
  // Fails with kParse (file, line, column, element path) on malformed XML, a
  // root that is not <annotation-spec>, or a track-spec, group, set-spec or
  // attribute without a name; kUnsupported on an encoding it cannot read.
  static Result<AnvilSpec> Parse(std::string_view bytes,
                                 const std::string& file_for_errors);

  // A minimal spec with one primary track `track` holding a TimestampedPose
  // attribute "pose" for `skeleton`. A dotted track name ("hands.left") is
  // declared inside the groups it names. An empty skeleton means "default".
  // UTF-8.
  static AnvilSpec MakePoseSpec(const std::string& track,
                                const std::string& skeleton);

  // In document order; tracks of groups come where their group is.
  const std::vector<AnvilTrackSpec>& tracks() const { return tracks_; }
  // By group-qualified name; nullptr when absent.
  const AnvilTrackSpec* FindTrack(std::string_view name) const;
  // Human-readable notes on tolerated problems (e.g. a misspelled root).
  const std::vector<std::string>& warnings() const { return warnings_; }

  // The spec's bytes, in the encoding it was read in.
  std::string Serialize() const { return bytes_; }
  // Atomic (pb::WriteFileAtomic): an existing file survives a failure.
  Result<void> Save(const std::string& path) const;

 private:
  AnvilSpec() = default;

  std::vector<AnvilTrackSpec> tracks_;
  std::vector<std::string> warnings_;
  std::string bytes_;
};

}  // namespace pb
