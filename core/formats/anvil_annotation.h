// core/formats/anvil_annotation.h: an ANVIL annotation file (.anvil), read,
// edited in place and written back.
//
// An AnvilAnnotation owns the whole XML document. It interprets only what
// posebridge needs: the specification it names, the tracks (and sets) with
// their elements' index, start, end and time, and the key-pose attribute (see
// docs/formats/anvil-pose.md):
//   <el index="3" start="1.2" end="4.5">
//     <attribute name="pose">
//       <pose time="18.72" frame="468">
//         <root x="0" y="1" z="0"/>            (only when not the rest root)
//         <joint name="l_shoulder" w=".." x=".." y=".." z=".."/>  ...
//       </pose> ...
//     </attribute>
//   </el>
// Everything else stays in the document untouched, so an edit changes only
// what it is about. Serialize() writes the document back in the encoding
// (UTF-8, UTF-16 BE/LE, with or without BOM, ISO-8859-1) and line ends (LF or
// CRLF) it was read with, indented by two spaces as ANVIL writes: a file saved
// by ANVIL comes back byte for byte; a file laid out differently comes back
// with the same content, re-indented.
//
// Element indices are ids, not positions (0, 1, 2, 4, 10 is a valid track).
// Elements of a subdivision track (inside <el-group>) are listed flat.
// Numbers are written in the shortest form that reads back bit for bit.
//
// Errors about the file carry its path, the 1-based line and column (column
// in UTF-8 bytes) and an element path such as
// "/annotation/body/track[2]/el[3]/attribute[1]/pose[2]" (every element
// indexed among its same-named siblings, except the root, head and body).
//
// Ownership: move-only; owns its document (pugixml stays out of this header).
// Thread safety: const methods may run concurrently; mutation needs exclusive
// access.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/animation/key_pose_track.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct AnvilElementInfo {
  int64_t index = 0;
  // As present on the element: start/end for interval tracks, time for
  // primarypoint tracks, none for set elements (a subdivision's elements
  // may carry only start, or nothing).
  std::optional<double> start_s, end_s, time_s;
};

// A <value-link ref-track="T" ref-index="I"/> inside an attribute: one
// linked element of a MultiLink or ReciprocalLink value.
struct AnvilValueLink {
  std::string track;  // group-qualified track or set name, as written
  int64_t index = 0;  // the linked element's index in that track or set
};

// One <attribute name=...> of an element, as written in the file.
struct AnvilAttributeValue {
  std::string name;
  // The attribute's own text (its text and CDATA children, not those of
  // nested elements), trimmed: "stroke", "true", "person 1". Empty when the
  // attribute holds only elements.
  std::string text;
  // Its <value-link>s, in document order. A link whose ref-index is not an
  // integer is left out.
  std::vector<AnvilValueLink> links;
  // Whether it holds elements other than <value-link>: the <pose>s of a
  // TimestampedPose attribute, or content posebridge does not model.
  bool has_other_elements = false;
};

// An element with its attribute values and what it refers to (for exporters
// that need the whole annotation; see ElementDetails()).
struct AnvilElementDetail {
  AnvilElementInfo info;  // index and times, as Tracks() reports them
  // The start, end and ref attributes read as integer element indices
  // (nullopt when absent or not an integer). In a span track start and end
  // are the indices of the first and last spanned element of the referenced
  // track (so info.start_s/end_s hold those indices, not times); in a
  // singleton track ref is the index of the referenced element.
  std::optional<int64_t> start_index, end_index, ref_index;
  // Subdivision tracks: the ref of the enclosing <el-group>, the index of the
  // subdivided element of the referenced track. nullopt outside a group.
  std::optional<int64_t> group_ref;
  std::vector<AnvilAttributeValue> attributes;  // in document order
};

struct AnvilTrackInfo {
  std::string name;  // group-qualified, as in the file ("hands.left")
  std::string
      type;  // "primary", "primarypoint", "subdivision", ...; "set" for <set>
  std::vector<AnvilElementInfo> elements;  // in document order
};

class AnvilAnnotation {
 public:
  AnvilAnnotation(AnvilAnnotation&&) noexcept;
  AnvilAnnotation& operator=(AnvilAnnotation&&) noexcept;
  AnvilAnnotation(const AnvilAnnotation&) = delete;
  AnvilAnnotation& operator=(const AnvilAnnotation&) = delete;
  ~AnvilAnnotation();

  // ReadFile + Parse. Errors carry the path.
  static Result<AnvilAnnotation> Load(const std::string& path);
  // Fails with kParse (file, line, column, element path) on malformed XML, a
  // root other than <annotation>, a track or set without a name, or an
  // element whose index is missing or not an integer, or whose start, end or
  // time is not a finite number; kUnsupported on an unknown encoding.
  static Result<AnvilAnnotation> Parse(std::string_view bytes,
                                       const std::string& file_for_errors);
  // An empty annotation (UTF-8, LF) naming its spec and master video.
  static AnvilAnnotation Create(const std::string& spec_src,
                                const std::string& video_src);

  // <head><specification src>, or "" when absent.
  std::string specification_src() const;
  // The <track>s and <set>s of <body>, in document order.
  std::vector<AnvilTrackInfo> Tracks() const;
  // The elements of `track` (a track or a set) in the order Tracks() lists
  // them, with their attribute values and references. Fails with kNotFound
  // when there is no such track.
  Result<std::vector<AnvilElementDetail>> ElementDetails(
      std::string_view track) const;
  // The ref attribute of <track name=track> (the referenced track of a
  // subdivision, span or singleton track, as ANVIL writes it); "" when absent
  // or when there is no such track.
  std::string TrackRef(std::string_view track) const;
  // The text of <head><info key=KEY> (trimmed), e.g. HeadInfo("coder");
  // "" when the head has no such info.
  std::string HeadInfo(std::string_view key) const;
  // The src of <head><video master="true">, else of the first <video>; ""
  // when the head names no video.
  std::string master_video_src() const;

  // Adds <el index start end> to `track` (creating the track, type
  // "primary", at the end of <body> if missing), before the first element
  // that starts later. Fails with kInvalidArgument when the index exists
  // already, index < 0, a time is not finite or end < start, and
  // kUnsupported for primarypoint, subdivision and set tracks.
  Result<void> AddElement(std::string_view track, int64_t index, double start_s,
                          double end_s);

  // The key poses in the element's `attribute`. A joint absent from a <pose>
  // takes the skeleton's rest rotation, a pose without <root> the rest root
  // translation; `frame` defaults to 0. Fails with kNotFound when the track,
  // the element or the attribute is absent, and with kParse (with line and
  // element path) on an unknown joint name, a joint named twice, a missing or
  // unparseable time, frame or component, a zero or non-unit quaternion, two
  // poses at the same time, or an element other than <pose>, <joint>, <root>.
  Result<KeyPoseTrack> ReadKeyPoses(const Skeleton& skeleton,
                                    std::string_view track,
                                    int64_t element_index,
                                    std::string_view attribute = "pose") const;

  // Replaces (or creates, as the element's last attribute) the attribute's
  // content with `keys`: every joint of every key, <root> only where it
  // differs from the skeleton's rest root translation. Touches nothing else
  // in the document. Fails with kNotFound when the track or element is
  // absent, kInvalidArgument when a key does not fit `skeleton`.
  Result<void> WriteKeyPoses(const Skeleton& skeleton, std::string_view track,
                             int64_t element_index, const KeyPoseTrack& keys,
                             std::string_view attribute = "pose");

  // The document in the encoding and line ends it was read with.
  std::string Serialize() const;
  // Atomic (pb::WriteFileAtomic): an existing file survives a failure.
  Result<void> Save(const std::string& path) const;

 private:
  struct Impl;
  explicit AnvilAnnotation(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pb
