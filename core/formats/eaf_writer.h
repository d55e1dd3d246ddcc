// core/formats/eaf_writer.h: a whole ANVIL annotation out to ELAN EAF 3.0.
//
// ELAN (https://archive.mpi.nl/tla/elan) reads tiers of annotations with
// integer-millisecond times. WriteEaf maps every track and set of an
// AnvilAnnotation, interpreted with its AnvilSpec, onto that model
// (docs/formats/eaf-export.md has the full mapping and its limits):
//   - each track becomes a tier named after it (group-qualified). Its
//     annotations are the track's elements; their value is the element's
//     first text attribute (spec order). Each further text attribute becomes
//     a Symbolic_Association child tier "track.attribute".
//   - primary elements are time-aligned annotations, primarypoint elements
//     1 ms annotations at their time, span elements annotations with the
//     resolved times of the spanned elements on an independent tier.
//   - singleton tracks are Symbolic_Association children of the referenced
//     track's tier, subdivision tracks Time_Subdivision children that share
//     the subdivided annotation's outer time slots.
//   - value sets (head <valueset>s and inline <value-el>s) become controlled
//     vocabularies, and annotations whose value is in one refer to its entry.
//   - MultiLink and ReciprocalLink values (<value-link>) become
//     CROSS_REF_LINKs, one REF_LINK_SET per track attribute; a set's
//     elements become GROUP_REF_LINKs in a REF_LINK_SET named after the set.
//   - key poses (TimestampedPose attributes) become 1 ms annotations at each
//     key's time on an independent tier "track.attribute", whose value is the
//     pose as one line of JSON: {"t":s,"frame":n,"root":[x,y,z],
//     "joints":{name:[w,x,y,z],...}} (local rotations, metres).
// Times are rounded to whole milliseconds. What cannot be expressed in EAF
// (a set element that links to nothing, a subdivision whose boundaries are
// out of order, a reference to a missing element, ...) is left out and
// reported in EafExport::warnings; the document itself always validates
// against the official EAFv3.0.xsd (tests/core/formats/eaf_writer_test.cc).
//
// Without a spec the writer infers what the annotation shows: track types
// from the file, attribute kinds from their content (links, poses or text),
// the attribute order from first appearance; there are no controlled
// vocabularies, and a warning says so.
//
// Ownership: the functions borrow their arguments and keep nothing.
// Thread safety: pure functions (no clock, no I/O but SaveEaf's write); call
// from any thread.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

#include "core/formats/anvil_annotation.h"
#include "core/formats/anvil_spec.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct EafExportOptions {
  // The skeleton the key poses of TimestampedPose attributes are read with
  // (borrowed; must outlive the call). nullptr: key poses are left out, with
  // a warning.
  const Skeleton* skeleton = nullptr;
  // ANNOTATION_DOCUMENT DATE, written as UTC "YYYY-MM-DDThh:mm:ssZ". The
  // caller passes the time (the writer reads no clock); default the epoch.
  std::chrono::sys_seconds date{};
  // ANNOTATION_DOCUMENT AUTHOR. Empty: the annotation's coder (<head><info
  // key="coder">), else empty, as ELAN writes it.
  std::string author;
  // The absolute directory of the ANVIL file, so that a relative video src
  // becomes an absolute file: MEDIA_URL (with the src as RELATIVE_MEDIA_URL).
  // Empty: MEDIA_URL is the relative URL itself.
  std::string annotation_dir;
  // The absolute directory the EAF goes to. With annotation_dir, the
  // RELATIVE_MEDIA_URL leads from there to the video, as ELAN resolves it.
  // Empty: relative to the annotation (as if the EAF sat next to it).
  std::string eaf_dir;
};

struct EafExport {
  std::string text;  // the EAF document, UTF-8
  // One line per thing that could not be exported exactly (for people).
  std::vector<std::string> warnings;
  size_t tiers = 0;
  size_t annotations = 0;  // on all tiers, pose annotations included
  size_t ref_links = 0;    // CROSS_REF_LINKs and GROUP_REF_LINKs
};

// The EAF document for all of `annotation`. `spec` may be nullptr (see
// above). Fails with kInvalidArgument when the annotation has no track or
// set at all; everything else that does not map is a warning.
Result<EafExport> WriteEaf(const AnvilAnnotation& annotation,
                           const AnvilSpec* spec,
                           const EafExportOptions& options);

// WriteEaf, then pb::WriteFileAtomic(path, ...): an existing file is replaced
// only when everything succeeded.
Result<EafExport> SaveEaf(const std::string& path,
                          const AnvilAnnotation& annotation,
                          const AnvilSpec* spec,
                          const EafExportOptions& options);

}  // namespace pb
