// core/formats/eaf_reader.h: ELAN EAF documents read into a model of tiers.
//
// ELAN (https://archive.mpi.nl/tla/elan) saves annotations as EAF: tiers of
// annotations on a shared list of time slots (milliseconds). ReadEaf reads
// EAF 2.7 to 3.0 as ELAN saves it (and as pb::WriteEaf writes it) into plain
// structs, with every time resolved:
//   - an ALIGNABLE_ANNOTATION spans its two time slots. A slot without
//     TIME_VALUE (ELAN leaves the inner boundaries of a subdivision
//     unaligned until the annotator drags them) gets its time by even
//     spacing between the slots with a time around it, along the tier's run
//     of annotations that share boundary slots, as ELAN shows it. Parent
//     tiers are read before their children, and a slot keeps the time the
//     first tier to reach it gave it. `start_aligned` / `end_aligned` say
//     which times were given.
//   - a REF_ANNOTATION refers to an annotation on its tier's parent tier.
//     On a Symbolic_Association tier it has that annotation's times; on a
//     Symbolic_Subdivision tier the parent's interval is split evenly among
//     its children, in their PREVIOUS_ANNOTATION order.
//   - controlled vocabularies: CV_ENTRY (EAF 2.7) and multilingual
//     CV_ENTRY_ML (2.8 and later; each language's value is kept, the first
//     is `value`). An external vocabulary (EXT_REF) has no entries here.
//   - REF_LINK_SETs (EAF 3.0): CROSS_REF_LINKs and GROUP_REF_LINKs.
// docs/formats/eaf-import.md has the whole mapping and what is left out.
//
// Errors are located (file, line, column and element path) and say what is
// wrong: an annotation whose time slot or referenced annotation does not
// exist, a REF_ANNOTATION that refers to an annotation not on its parent
// tier, tiers whose PARENT_REFs form a cycle, an end before its start, a
// CVE_REF that names no entry of the tier's vocabulary, a link to nothing,
// TIME_UNITS other than milliseconds, ...
//
// Ownership: the functions borrow their arguments and return values.
// Thread safety: pure functions (LoadEaf reads one file); call from any
// thread.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace pb {

// A linguistic type's CONSTRAINTS stereotype.
enum class EafConstraint {
  kNone,                 // an independent tier, or no constraint
  kTimeSubdivision,      // aligned children that tile their parent
  kSymbolicSubdivision,  // unaligned children that split their parent
  kSymbolicAssociation,  // one child per parent annotation, same times
  kIncludedIn,           // aligned children inside their parent, with gaps
};

// "Time_Subdivision", ... ("" for kNone).
std::string_view EafConstraintName(EafConstraint constraint);

struct EafAnnotation {
  std::string id;       // ANNOTATION_ID
  std::string value;    // ANNOTATION_VALUE, as written (may be empty)
  std::string cve_ref;  // CVE_REF: the vocabulary entry's id, "" for none
  // ALIGNABLE_ANNOTATION (time slots) or REF_ANNOTATION (`ref`).
  bool alignable = true;
  std::string ref;       // REF_ANNOTATION's ANNOTATION_REF
  std::string previous;  // REF_ANNOTATION's PREVIOUS_ANNOTATION
  // Resolved times in milliseconds (see the top of this file).
  int64_t start_ms = 0, end_ms = 0;
  bool start_aligned = false, end_aligned = false;
  int64_t line = 0;  // of the ALIGNABLE_ANNOTATION / REF_ANNOTATION element
};

struct EafTier {
  std::string id;               // TIER_ID
  std::string linguistic_type;  // LINGUISTIC_TYPE_REF
  std::string parent;           // PARENT_REF ("" for an independent tier)
  std::string participant, annotator;
  // From the linguistic type.
  EafConstraint constraint = EafConstraint::kNone;
  std::string vocabulary;  // CONTROLLED_VOCABULARY_REF ("" for none)
  // In document order, except on a Symbolic_Subdivision tier: there each
  // parent's children follow their PREVIOUS_ANNOTATION chain, the parents
  // in the order of their first child in the document (and any alignable
  // annotation, which ELAN does not write there, comes last).
  std::vector<EafAnnotation> annotations;
  int64_t line = 0;
};

struct EafVocabularyValue {
  std::string language;  // LANG_REF ("" in EAF 2.7)
  std::string value;
  std::string description;
};

struct EafVocabularyEntry {
  std::string id;                          // CVE_ID ("" when an EAF 2.7 entry has none)
  std::string value;                       // the first value
  std::vector<EafVocabularyValue> values;  // every language's
};

struct EafVocabulary {
  std::string id;           // CV_ID
  std::string description;  // the DESCRIPTION attribute (EAF 2.7), else the first element
  bool external = false;    // EXT_REF: the entries live elsewhere
  std::vector<EafVocabularyEntry> entries;
};

struct EafRefLink {
  bool group = false;                      // GROUP_REF_LINK (refs) or CROSS_REF_LINK (ref1, ref2)
  std::string id;                          // REF_LINK_ID
  std::string name;                        // REF_LINK_NAME
  std::string type;                        // REF_TYPE
  std::string value;                       // the element's text
  std::string ref1, ref2, directionality;  // a cross link's
  std::vector<std::string> refs;           // a group link's REFS
};

struct EafRefLinkSet {
  std::string id;    // LINK_SET_ID
  std::string name;  // LINK_SET_NAME
  std::vector<EafRefLink> links;
};

struct EafMedia {
  std::string url;             // MEDIA_URL
  std::string relative_url;    // RELATIVE_MEDIA_URL
  std::string mime_type;       // MIME_TYPE
  std::string extracted_from;  // EXTRACTED_FROM
};

struct EafProperty {
  std::string name, value;
};

struct EafDocument {
  std::string format, version;  // the root's FORMAT and VERSION
  std::string author, date;
  std::vector<EafMedia> media;
  std::vector<EafProperty> properties;
  std::vector<EafTier> tiers;  // document order
  std::vector<EafVocabulary> vocabularies;
  std::vector<EafRefLinkSet> link_sets;
  // What was read but is not modelled (for people), e.g. an external
  // vocabulary, LINKED_FILE_DESCRIPTORs, a lexicon reference.
  std::vector<std::string> notes;

  // nullptr when absent.
  const EafTier* FindTier(std::string_view id) const;
  const EafVocabulary* FindVocabulary(std::string_view id) const;
};

// Reads an EAF document: UTF-8 (what ELAN writes), UTF-16 with or without a
// byte-order mark, or ISO-8859-1 when its XML declaration says so.
// `file_for_errors` goes into errors and notes only.
Result<EafDocument> ReadEaf(std::string_view bytes, const std::string& file_for_errors);

// ReadFile(path), then ReadEaf.
Result<EafDocument> LoadEaf(const std::string& path);

}  // namespace pb
