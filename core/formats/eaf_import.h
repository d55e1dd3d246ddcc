// core/formats/eaf_import.h: an ELAN EAF document (as pb::ReadEaf reads it)
// turned into an ANVIL annotation, and into the ANVIL spec that describes it.
//
// The mapping inverts pb::WriteEaf's (docs/formats/eaf-import.md, "EAF to
// ANVIL"), so an annotation exported to EAF comes back with its tracks,
// elements, attribute values, links and key poses:
//   - each tier becomes a track named after it, and its annotations the
//     track's elements, in time order, indexed from 0. An annotation's value
//     goes into the track's first text attribute.
//   - a Symbolic_Association child tier "T.A" of tier T is attribute A of
//     T's elements, not a track of its own.
//   - an independent tier "T.A" of key poses (the writer's one line of JSON
//     per pose) becomes the TimestampedPose attribute A of the elements of
//     T that hold each pose's time.
//   - CROSS_REF_LINKs become <value-link>s of the attribute that their
//     REF_LINK_SET names ("T.A"); GROUP_REF_LINKs become the elements of a
//     <set> named after their REF_LINK_SET.
// With a spec (EafImportOptions::spec), each tier becomes the track of the
// spec with its name, of the spec's type: spans find the first and last
// element they span by their times, singletons their referenced element,
// subdivisions their parent element, and values land in the attributes the
// spec declares. Without one, the spec is inferred from the tiers:
// independent tiers are primary tracks (primarypoint when every annotation
// is 1 ms long), Time_Subdivision and Symbolic_Subdivision tiers are
// subdivisions, Symbolic_Association tiers singletons, Included_In tiers
// primary tracks; the value attribute is called "value", vocabularies become
// value sets, link attributes MultiLinks, and the set elements' links
// "members".
//
// What does not map is left out with a warning that names the tier or link
// and its line: a tier the spec does not declare, a span whose times match
// no elements, a pose that does not read with the skeleton, ...
//
// Ownership: the function borrows its arguments and returns values.
// Thread safety: a pure function; call from any thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/formats/anvil_annotation.h"
#include "core/formats/anvil_spec.h"
#include "core/formats/eaf_reader.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct EafImportOptions {
  // The coding scheme to map the tiers onto (borrowed). nullptr: a spec is
  // inferred from the tiers and returned in EafImport::spec.
  const AnvilSpec* spec = nullptr;
  // What the annotation's <specification src> says (a path relative to the
  // annotation file, as ANVIL takes it).
  std::string spec_src = "spec.xml";
  // The skeleton that key-pose tiers are read with (borrowed). nullptr: key
  // poses are left out, with a warning.
  const Skeleton* skeleton = nullptr;
  // The skeleton= of an inferred spec's pose attributes ("default" or a
  // COLLADA path).
  std::string skeleton_name = "default";
  // The <video src> to write. Empty: from the first MEDIA_DESCRIPTOR, its
  // RELATIVE_MEDIA_URL without "./", else the file name of its MEDIA_URL,
  // percent-decoded (the CLI resolves the media against the EAF's and the
  // annotation's directories instead).
  std::string video_src;
};

struct EafImport {
  AnvilAnnotation annotation;
  // The inferred spec; nullopt when EafImportOptions::spec was given.
  std::optional<AnvilSpec> spec;
  std::vector<std::string> warnings;
  int64_t tracks = 0;     // tracks and sets written
  int64_t elements = 0;   // their elements
  int64_t links = 0;      // <value-link>s
  int64_t key_poses = 0;  // key poses written
};

// Every %XX of a URI (part) decoded: "My%20Clip%20(1).mp4" -> "My Clip (1).mp4".
// A '%' without two hex digits after it stays as it is.
std::string PercentDecode(std::string_view uri);

// The local path of a file: URL, percent-decoded: "file:///data/a%20b.mp4"
// -> "/data/a b.mp4", "file:/data/x.wav" -> "/data/x.wav",
// "file:///C:/v.mp4" -> "C:/v.mp4"; "" for any other URL.
std::string FileUrlPath(std::string_view url);

// Fails with kInvalidArgument when the document has no tier, or when no tier
// maps onto the given spec; everything else that does not map is a warning.
Result<EafImport> ImportEaf(const EafDocument& eaf, const EafImportOptions& options);

}  // namespace pb
