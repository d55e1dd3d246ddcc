#include "core/formats/eaf_reader.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>
#include <pugixml.hpp>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "core/formats/internal/anvil_xml.h"
#include "core/io/file.h"

namespace pb {

std::string_view EafConstraintName(EafConstraint constraint) {
  switch (constraint) {
    case EafConstraint::kNone:
      return "";
    case EafConstraint::kTimeSubdivision:
      return "Time_Subdivision";
    case EafConstraint::kSymbolicSubdivision:
      return "Symbolic_Subdivision";
    case EafConstraint::kSymbolicAssociation:
      return "Symbolic_Association";
    case EafConstraint::kIncludedIn:
      return "Included_In";
  }
  return "";
}

const EafTier* EafDocument::FindTier(std::string_view id) const {
  for (const EafTier& t : tiers) {
    if (t.id == id) return &t;
  }
  return nullptr;
}

const EafVocabulary* EafDocument::FindVocabulary(std::string_view id) const {
  for (const EafVocabulary& v : vocabularies) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

namespace {

using anvil_internal::Quoted;
using anvil_internal::TrimXmlSpace;

bool Is(pugi::xml_node node, std::string_view name) {
  return node.type() == pugi::node_element && name == node.name();
}

std::string Attr(pugi::xml_node node, const char* name) { return node.attribute(name).value(); }

// The element's text: its pcdata and CDATA children, as written.
std::string TextOf(pugi::xml_node node) {
  std::string text;
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) text += c.value();
  }
  return text;
}

// xsd:unsignedInt, surrounding white space allowed.
bool ParseUnsignedInt(std::string_view text, int64_t* value) {
  if (!anvil_internal::ParseInt64(text, value)) return false;
  return *value >= 0 && *value <= std::numeric_limits<uint32_t>::max();
}

std::optional<EafConstraint> ConstraintOf(std::string_view stereotype) {
  stereotype = TrimXmlSpace(stereotype);
  if (stereotype.empty()) return EafConstraint::kNone;
  for (EafConstraint c : {EafConstraint::kTimeSubdivision, EafConstraint::kSymbolicSubdivision,
                          EafConstraint::kSymbolicAssociation, EafConstraint::kIncludedIn}) {
    if (stereotype == EafConstraintName(c)) return c;
  }
  return std::nullopt;
}

constexpr size_t kNone = static_cast<size_t>(-1);

struct LinguisticType {
  EafConstraint constraint = EafConstraint::kNone;
  std::string vocabulary;
};

struct Slot {
  std::optional<int64_t> ms;  // TIME_VALUE, or interpolated once resolved
  bool aligned = false;       // it has a TIME_VALUE
  pugi::xml_node node;
};

// Where an annotation is while reading: its tier and place there, and for
// an alignable one its slots.
struct AnnotationPlace {
  size_t tier = 0;
  size_t index = 0;
  size_t slot1 = 0, slot2 = 0;
  pugi::xml_node node;
};

class EafReader {
 public:
  EafReader(const std::string& file, std::string_view utf8)
      : file_(file), utf8_(utf8), lines_(utf8) {}

  Result<EafDocument> Read(pugi::xml_node root);

 private:
  Error Err(ErrorCode code, std::string message, pugi::xml_node node) const {
    return anvil_internal::NodeError(code, std::move(message), file_, utf8_, node);
  }
  Error Err(std::string message, pugi::xml_node node) const {
    return Err(ErrorCode::kParse, std::move(message), node);
  }
  // 1-based line of a parsed element (0 when it has no offset).
  int64_t LineOf(pugi::xml_node node) const { return lines_.LineOf(node); }

  Result<void> ReadHeader(pugi::xml_node header);
  Result<void> ReadTimeOrder(pugi::xml_node order);
  Result<void> ReadTypes(pugi::xml_node root);
  Result<void> ReadVocabulary(pugi::xml_node cv);
  Result<void> ReadTier(pugi::xml_node tier);
  Result<void> ReadAnnotation(pugi::xml_node annotation, size_t tier);
  Result<void> CheckTierGraph();
  Result<void> ResolveAlignable(size_t tier);
  Result<void> ResolveReferring(size_t tier);
  Result<void> CheckVocabularyRefs();
  Result<void> ReadLinkSet(pugi::xml_node set);
  Result<void> CheckLinks();

  const std::string& file_;
  std::string_view utf8_;
  anvil_internal::LineIndex lines_;
  EafDocument out_;
  std::unordered_map<std::string, size_t> vocabulary_index_;
  // Per vocabulary, its entries' ids.
  std::vector<std::unordered_map<std::string_view, size_t>> entry_ids_;
  std::vector<Slot> slots_;
  std::unordered_map<std::string, size_t> slot_index_;
  std::unordered_map<std::string, LinguisticType> types_;
  std::vector<pugi::xml_node> tier_nodes_;
  std::unordered_map<std::string, size_t> tier_index_;
  std::vector<size_t> parent_;  // per tier, its parent tier (kNone: none)
  std::vector<size_t> depth_;   // per tier, 0 for an independent tier
  std::unordered_map<std::string, AnnotationPlace> annotations_;
  // Per tier, per annotation, its place (for the slots of alignable ones).
  std::vector<std::vector<AnnotationPlace>> places_;
  std::unordered_map<std::string, pugi::xml_node> link_ids_;
  std::vector<std::vector<pugi::xml_node>> link_nodes_;  // per set, per link
};

Result<void> EafReader::ReadHeader(pugi::xml_node header) {
  if (!header) return {};
  const std::string units = std::string(TrimXmlSpace(Attr(header, "TIME_UNITS")));
  if (!units.empty() && units != "milliseconds") {
    return Fail(Err(ErrorCode::kUnsupported,
                    "TIME_UNITS=" + Quoted(units) +
                        ": posebridge reads times in milliseconds only (ELAN itself "
                        "writes nothing else)",
                    header));
  }
  for (pugi::xml_node c = header.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "MEDIA_DESCRIPTOR")) {
      out_.media.push_back(EafMedia{Attr(c, "MEDIA_URL"), Attr(c, "RELATIVE_MEDIA_URL"),
                                    Attr(c, "MIME_TYPE"), Attr(c, "EXTRACTED_FROM")});
    } else if (Is(c, "PROPERTY")) {
      out_.properties.push_back(EafProperty{Attr(c, "NAME"), TextOf(c)});
    } else if (Is(c, "LINKED_FILE_DESCRIPTOR")) {
      out_.notes.push_back(file_ + ":" + std::to_string(LineOf(c)) +
                           ": the LINKED_FILE_DESCRIPTOR " + Quoted(Attr(c, "LINK_URL")) +
                           " is not read");
    }
  }
  return {};
}

Result<void> EafReader::ReadTimeOrder(pugi::xml_node order) {
  if (!order) return {};
  for (pugi::xml_node s = order.first_child(); s; s = s.next_sibling()) {
    if (!Is(s, "TIME_SLOT")) continue;
    const std::string id = Attr(s, "TIME_SLOT_ID");
    if (id.empty()) return Fail(Err("<TIME_SLOT> has no TIME_SLOT_ID", s));
    Slot slot;
    slot.node = s;
    if (const pugi::xml_attribute v = s.attribute("TIME_VALUE")) {
      int64_t ms = 0;
      if (!ParseUnsignedInt(v.value(), &ms)) {
        return Fail(Err("time slot " + Quoted(id) + ": TIME_VALUE=" + Quoted(v.value()) +
                            " is not a whole number of milliseconds from 0 to 4294967295",
                        s));
      }
      slot.ms = ms;
      slot.aligned = true;
    }
    if (!slot_index_.emplace(id, slots_.size()).second) {
      return Fail(Err("time slot " + Quoted(id) + " is declared twice", s));
    }
    slots_.push_back(slot);
  }
  return {};
}

Result<void> EafReader::ReadTypes(pugi::xml_node root) {
  for (pugi::xml_node t = root.child("LINGUISTIC_TYPE"); t; t = t.next_sibling("LINGUISTIC_TYPE")) {
    const std::string id = Attr(t, "LINGUISTIC_TYPE_ID");
    if (id.empty()) return Fail(Err("<LINGUISTIC_TYPE> has no LINGUISTIC_TYPE_ID", t));
    const std::string stereotype = Attr(t, "CONSTRAINTS");
    const std::optional<EafConstraint> constraint = ConstraintOf(stereotype);
    if (!constraint) {
      return Fail(Err(ErrorCode::kUnsupported,
                      "linguistic type " + Quoted(id) + ": CONSTRAINTS=" + Quoted(stereotype) +
                          " is none of Time_Subdivision, Symbolic_Subdivision, "
                          "Symbolic_Association, Included_In",
                      t));
    }
    LinguisticType type{*constraint, Attr(t, "CONTROLLED_VOCABULARY_REF")};
    if (!type.vocabulary.empty() && vocabulary_index_.count(type.vocabulary) == 0) {
      return Fail(Err(ErrorCode::kNotFound,
                      "linguistic type " + Quoted(id) + ": CONTROLLED_VOCABULARY_REF=" +
                          Quoted(type.vocabulary) + " names no <CONTROLLED_VOCABULARY>",
                      t));
    }
    if (!types_.emplace(id, std::move(type)).second) {
      return Fail(Err("linguistic type " + Quoted(id) + " is declared twice", t));
    }
    if (t.attribute("LEXICON_REF")) {
      out_.notes.push_back(file_ + ":" + std::to_string(LineOf(t)) + ": linguistic type " +
                           Quoted(id) + ": its lexicon reference is not read");
    }
  }
  return {};
}

Result<void> EafReader::ReadVocabulary(pugi::xml_node cv) {
  EafVocabulary v;
  v.id = Attr(cv, "CV_ID");
  if (v.id.empty()) return Fail(Err("<CONTROLLED_VOCABULARY> has no CV_ID", cv));
  if (!vocabulary_index_.emplace(v.id, out_.vocabularies.size()).second) {
    return Fail(Err("controlled vocabulary " + Quoted(v.id) + " is declared twice", cv));
  }
  v.description = Attr(cv, "DESCRIPTION");  // EAF 2.7
  v.external = !std::string_view(Attr(cv, "EXT_REF")).empty();
  if (v.external) {
    out_.notes.push_back(file_ + ":" + std::to_string(LineOf(cv)) + ": controlled vocabulary " +
                         Quoted(v.id) + " is external (EXT_REF): its entries are not read");
  }
  std::vector<pugi::xml_node> entry_nodes;
  for (pugi::xml_node c = cv.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "CV_ENTRY") || Is(c, "CV_ENTRY_ML")) entry_nodes.push_back(c);
    if (Is(c, "DESCRIPTION")) {
      if (v.description.empty()) v.description = TextOf(c);
    } else if (Is(c, "CV_ENTRY")) {  // EAF 2.7
      EafVocabularyEntry e;
      e.id = Attr(c, "CVE_ID");
      e.value = TextOf(c);
      e.values.push_back(EafVocabularyValue{"", e.value, Attr(c, "DESCRIPTION")});
      v.entries.push_back(std::move(e));
    } else if (Is(c, "CV_ENTRY_ML")) {
      EafVocabularyEntry e;
      e.id = Attr(c, "CVE_ID");
      if (e.id.empty()) return Fail(Err("<CV_ENTRY_ML> has no CVE_ID", c));
      for (pugi::xml_node value = c.child("CVE_VALUE"); value;
           value = value.next_sibling("CVE_VALUE")) {
        e.values.push_back(
            EafVocabularyValue{Attr(value, "LANG_REF"), TextOf(value), Attr(value, "DESCRIPTION")});
      }
      if (e.values.empty()) {
        return Fail(Err("vocabulary entry " + Quoted(e.id) + " has no <CVE_VALUE>", c));
      }
      e.value = e.values.front().value;
      v.entries.push_back(std::move(e));
    }
  }
  out_.vocabularies.push_back(std::move(v));
  // The ids view the entries, which stay where they are from here on.
  std::unordered_map<std::string_view, size_t>& ids = entry_ids_.emplace_back();
  const std::vector<EafVocabularyEntry>& entries = out_.vocabularies.back().entries;
  for (size_t i = 0; i < entries.size(); ++i) {
    if (entries[i].id.empty()) continue;
    if (!ids.emplace(entries[i].id, i).second) {
      return Fail(Err("controlled vocabulary " + Quoted(out_.vocabularies.back().id) + ": entry " +
                          Quoted(entries[i].id) + " is declared twice",
                      entry_nodes[i]));
    }
  }
  return {};
}

Result<void> EafReader::ReadTier(pugi::xml_node node) {
  EafTier tier;
  tier.id = Attr(node, "TIER_ID");
  if (tier.id.empty()) return Fail(Err("<TIER> has no TIER_ID", node));
  tier.linguistic_type = Attr(node, "LINGUISTIC_TYPE_REF");
  const auto type = types_.find(tier.linguistic_type);
  if (type == types_.end()) {
    return Fail(Err(ErrorCode::kNotFound,
                    "tier " + Quoted(tier.id) + ": LINGUISTIC_TYPE_REF=" +
                        Quoted(tier.linguistic_type) + " names no <LINGUISTIC_TYPE>",
                    node));
  }
  tier.constraint = type->second.constraint;
  tier.vocabulary = type->second.vocabulary;
  tier.parent = Attr(node, "PARENT_REF");
  tier.participant = Attr(node, "PARTICIPANT");
  tier.annotator = Attr(node, "ANNOTATOR");
  tier.line = LineOf(node);
  const size_t index = out_.tiers.size();
  if (!tier_index_.emplace(tier.id, index).second) {
    return Fail(Err("tier " + Quoted(tier.id) + " is declared twice", node));
  }
  out_.tiers.push_back(std::move(tier));
  tier_nodes_.push_back(node);
  places_.emplace_back();
  for (pugi::xml_node a = node.child("ANNOTATION"); a; a = a.next_sibling("ANNOTATION")) {
    if (auto r = ReadAnnotation(a, index); !r) return r;
  }
  return {};
}

Result<void> EafReader::ReadAnnotation(pugi::xml_node wrapper, size_t tier) {
  pugi::xml_node node = wrapper.first_child();
  while (node && node.type() != pugi::node_element) node = node.next_sibling();
  if (!Is(node, "ALIGNABLE_ANNOTATION") && !Is(node, "REF_ANNOTATION")) {
    return Fail(Err("<ANNOTATION> holds no <ALIGNABLE_ANNOTATION> or <REF_ANNOTATION>",
                    node ? node : wrapper));
  }
  EafAnnotation a;
  a.id = Attr(node, "ANNOTATION_ID");
  if (a.id.empty())
    return Fail(Err("<" + std::string(node.name()) + "> has no ANNOTATION_ID", node));
  a.alignable = Is(node, "ALIGNABLE_ANNOTATION");
  a.cve_ref = Attr(node, "CVE_REF");
  a.value = TextOf(node.child("ANNOTATION_VALUE"));
  a.line = LineOf(node);
  AnnotationPlace place;
  place.tier = tier;
  place.index = out_.tiers[tier].annotations.size();
  place.node = node;
  if (a.alignable) {
    for (const auto& [attr, slot] :
         {std::pair{"TIME_SLOT_REF1", &place.slot1}, std::pair{"TIME_SLOT_REF2", &place.slot2}}) {
      const std::string ref = Attr(node, attr);
      const auto it = slot_index_.find(ref);
      if (it == slot_index_.end()) {
        return Fail(Err(ErrorCode::kNotFound,
                        "annotation " + Quoted(a.id) + ": " + attr + "=" + Quoted(ref) +
                            " names no <TIME_SLOT>",
                        node));
      }
      *slot = it->second;
    }
  } else {
    a.ref = Attr(node, "ANNOTATION_REF");
    a.previous = Attr(node, "PREVIOUS_ANNOTATION");
    if (out_.tiers[tier].parent.empty()) {
      return Fail(Err("annotation " + Quoted(a.id) + " is a <REF_ANNOTATION> on tier " +
                          Quoted(out_.tiers[tier].id) +
                          ", which has no PARENT_REF for it to refer into",
                      node));
    }
  }
  if (!annotations_.emplace(a.id, place).second) {
    return Fail(Err("annotation " + Quoted(a.id) +
                        " is declared twice (ANNOTATION_ID is unique "
                        "in a document)",
                    node));
  }
  places_[tier].push_back(place);
  out_.tiers[tier].annotations.push_back(std::move(a));
  return {};
}

// Parents exist and form no cycle; parent_ is filled.
Result<void> EafReader::CheckTierGraph() {
  parent_.assign(out_.tiers.size(), kNone);
  for (size_t t = 0; t < out_.tiers.size(); ++t) {
    const std::string& parent = out_.tiers[t].parent;
    if (parent.empty()) continue;
    const auto it = tier_index_.find(parent);
    if (it == tier_index_.end()) {
      return Fail(Err(ErrorCode::kNotFound,
                      "tier " + Quoted(out_.tiers[t].id) + ": PARENT_REF=" + Quoted(parent) +
                          " names no <TIER>",
                      tier_nodes_[t]));
    }
    parent_[t] = it->second;
  }
  // Each tier's depth below its independent tier, each walk up stopping
  // at a tier already measured: a tier met again on the same walk is on a
  // cycle.
  constexpr size_t kOnWalk = kNone - 1;
  depth_.assign(out_.tiers.size(), kNone);
  std::vector<size_t> walk;
  for (size_t t = 0; t < out_.tiers.size(); ++t) {
    walk.clear();
    size_t p = t;
    while (p != kNone && depth_[p] == kNone) {
      depth_[p] = kOnWalk;
      walk.push_back(p);
      p = parent_[p];
    }
    if (p != kNone && depth_[p] == kOnWalk) {
      return Fail(
          Err("tier " + Quoted(out_.tiers[p].id) + ": its PARENT_REFs form a cycle back to it",
              tier_nodes_[p]));
    }
    size_t d = p == kNone ? 0 : depth_[p] + 1;
    for (auto it = walk.rbegin(); it != walk.rend(); ++it) depth_[*it] = d++;
  }
  return {};
}

// The alignable annotations of `tier`: unaligned slots get evenly spaced
// times between the aligned slots around them, along each run of
// annotations that share their boundary slots.
Result<void> EafReader::ResolveAlignable(size_t t) {
  EafTier& tier = out_.tiers[t];
  const std::vector<AnnotationPlace>& places = places_[t];
  // Runs of annotations that share boundary slots (one ends where the next
  // starts), found by the slots themselves: neither the tier's order nor
  // TIME_ORDER's has to be the time order. A run starts at each annotation
  // that no other one leads into, earliest first slot first; what is left
  // (runs that loop back) starts anywhere.
  std::vector<size_t> alignable;
  for (size_t i = 0; i < places.size(); ++i) {
    if (tier.annotations[i].alignable) alignable.push_back(i);
  }
  std::stable_sort(alignable.begin(), alignable.end(),
                   [&places](size_t a, size_t b) { return places[a].slot1 < places[b].slot1; });
  std::unordered_map<size_t, std::vector<size_t>> starting;  // slot -> annotations
  std::unordered_map<size_t, size_t> ending;                 // slot -> how many end there
  for (size_t i : alignable) {
    starting[places[i].slot1].push_back(i);
    ++ending[places[i].slot2];
  }
  std::unordered_map<size_t, size_t> cursor;  // slot -> first unvisited of starting[slot]
  std::vector<bool> visited(places.size(), false);
  const auto next_after = [&](size_t i) -> size_t {
    const auto it = starting.find(places[i].slot2);
    if (it == starting.end()) return kNone;
    size_t& c = cursor[places[i].slot2];
    while (c < it->second.size() && visited[it->second[c]]) ++c;
    return c < it->second.size() ? it->second[c] : kNone;
  };
  const auto led_into = [&](size_t i) {
    const auto it = ending.find(places[i].slot1);
    const size_t self = places[i].slot2 == places[i].slot1 ? 1 : 0;
    return it != ending.end() && it->second > self;
  };
  std::vector<size_t> chain;  // slots of one run, in order
  for (const bool loops : {false, true}) {
    for (size_t head : alignable) {
      if (visited[head] || (!loops && led_into(head))) continue;
      chain.assign(1, places[head].slot1);
      for (size_t i = head; i != kNone && !visited[i]; i = next_after(i)) {
        visited[i] = true;
        if (places[i].slot2 != chain.back()) chain.push_back(places[i].slot2);
      }
      // Fill each run of unknown slots from its known neighbours.
      for (size_t k = 0; k < chain.size();) {
        if (slots_[chain[k]].ms) {
          ++k;
          continue;
        }
        size_t end = k;
        while (end < chain.size() && !slots_[chain[end]].ms) ++end;
        const std::optional<int64_t> before = k > 0 ? slots_[chain[k - 1]].ms : std::nullopt;
        const std::optional<int64_t> after =
            end < chain.size() ? slots_[chain[end]].ms : std::nullopt;
        if (!before || !after) {
          const int64_t edge = before ? *before : after ? *after : 0;
          out_.notes.push_back(file_ + ":" + std::to_string(LineOf(slots_[chain[k]].node)) +
                               ": tier " + Quoted(tier.id) + ": time slot " +
                               Quoted(Attr(slots_[chain[k]].node, "TIME_SLOT_ID")) +
                               " has no time and no aligned slot on one side; it is placed at " +
                               std::to_string(edge) + " ms");
          for (size_t m = k; m < end; ++m) slots_[chain[m]].ms = edge;
        } else {
          const int64_t steps = static_cast<int64_t>(end - k + 1);
          for (size_t m = k; m < end; ++m) {
            const auto n = static_cast<int64_t>(m - k + 1);
            slots_[chain[m]].ms = *before + (*after - *before) * n / steps;
          }
        }
        k = end;
      }
    }
  }
  // Every slot of the tier has a time now.
  for (size_t k : alignable) {
    EafAnnotation& a = tier.annotations[k];
    const Slot& s1 = slots_[places[k].slot1];
    const Slot& s2 = slots_[places[k].slot2];
    a.start_ms = *s1.ms;
    a.end_ms = *s2.ms;
    a.start_aligned = s1.aligned;
    a.end_aligned = s2.aligned;
    if (a.end_ms < a.start_ms) {
      return Fail(Err("annotation " + Quoted(a.id) + " ends (" +
                          Quoted(Attr(s2.node, "TIME_SLOT_ID")) + ", " + std::to_string(a.end_ms) +
                          " ms) before it starts (" + Quoted(Attr(s1.node, "TIME_SLOT_ID")) + ", " +
                          std::to_string(a.start_ms) + " ms)",
                      places[k].node));
    }
  }
  return {};
}

// The referring annotations of `tier`, whose parent tier is resolved.
Result<void> EafReader::ResolveReferring(size_t t) {
  EafTier& tier = out_.tiers[t];
  const size_t parent = parent_[t];
  // Children per parent annotation, in document order.
  std::vector<std::pair<size_t, std::vector<size_t>>> groups;  // parent index, children
  std::unordered_map<size_t, size_t> group_of;
  for (size_t i = 0; i < tier.annotations.size(); ++i) {
    EafAnnotation& a = tier.annotations[i];
    if (a.alignable) continue;
    const auto it = annotations_.find(a.ref);
    if (it == annotations_.end()) {
      return Fail(Err(ErrorCode::kNotFound,
                      "annotation " + Quoted(a.id) + ": ANNOTATION_REF=" + Quoted(a.ref) +
                          " names no annotation",
                      places_[t][i].node));
    }
    if (it->second.tier != parent) {
      return Fail(Err("annotation " + Quoted(a.id) + " refers to " + Quoted(a.ref) + " on tier " +
                          Quoted(out_.tiers[it->second.tier].id) + ", not on its parent tier " +
                          Quoted(out_.tiers[parent].id),
                      places_[t][i].node));
    }
    const EafAnnotation& target = out_.tiers[parent].annotations[it->second.index];
    a.start_ms = target.start_ms;
    a.end_ms = target.end_ms;
    a.start_aligned = target.start_aligned;
    a.end_aligned = target.end_aligned;
    const auto [g, fresh] = group_of.emplace(it->second.index, groups.size());
    if (fresh) groups.emplace_back(it->second.index, std::vector<size_t>{});
    groups[g->second].second.push_back(i);
  }
  if (tier.constraint != EafConstraint::kSymbolicSubdivision) return {};

  // Each parent's children: first the one without PREVIOUS_ANNOTATION, then
  // each the next of the one before; the parent's time is split evenly.
  // The annotations are moved into their new order only at the end: until
  // then the checks read any of them by its old place.
  std::vector<size_t> sequence;
  sequence.reserve(tier.annotations.size());
  std::vector<bool> placed(tier.annotations.size(), false);
  for (auto& [parent_index, children] : groups) {
    std::unordered_map<std::string_view, size_t> next;  // previous id -> child
    size_t first = kNone;
    for (size_t c : children) {
      const EafAnnotation& a = tier.annotations[c];
      const pugi::xml_node node = places_[t][c].node;
      if (a.previous.empty()) {
        if (first != kNone) {
          return Fail(Err("annotation " + Quoted(a.id) + " and " +
                              Quoted(tier.annotations[first].id) + " both come first under " +
                              Quoted(a.ref) + " (neither has a PREVIOUS_ANNOTATION)",
                          node));
        }
        first = c;
        continue;
      }
      const auto prev = annotations_.find(a.previous);
      if (prev == annotations_.end() || prev->second.tier != t ||
          tier.annotations[prev->second.index].ref != a.ref) {
        return Fail(
            Err(ErrorCode::kNotFound,
                "annotation " + Quoted(a.id) + ": PREVIOUS_ANNOTATION=" + Quoted(a.previous) +
                    " names no annotation under " + Quoted(a.ref) + " on tier " + Quoted(tier.id),
                node));
      }
      if (!next.emplace(a.previous, c).second) {
        return Fail(Err("annotation " + Quoted(a.id) + " and " +
                            Quoted(tier.annotations[next[a.previous]].id) + " both follow " +
                            Quoted(a.previous),
                        node));
      }
    }
    std::vector<size_t> order;
    for (size_t c = first; c != kNone && order.size() <= children.size();) {
      order.push_back(c);
      const auto it = next.find(tier.annotations[c].id);
      c = it == next.end() ? kNone : it->second;
    }
    if (first == kNone || order.size() != children.size()) {
      // The first child (in the document) that the chain does not reach.
      size_t at = children.front();
      if (first != kNone) {
        const std::unordered_set<size_t> reached(order.begin(), order.end());
        for (size_t c : children) {
          if (reached.count(c) == 0) {
            at = c;
            break;
          }
        }
      }
      return Fail(Err("the annotations under " + Quoted(tier.annotations[at].ref) + " on tier " +
                          Quoted(tier.id) +
                          ": their PREVIOUS_ANNOTATIONs form no single chain from a first one",
                      places_[t][at].node));
    }
    const EafAnnotation& p = out_.tiers[parent_[t]].annotations[parent_index];
    const auto n = static_cast<int64_t>(order.size());
    for (int64_t k = 0; k < n; ++k) {
      EafAnnotation& a = tier.annotations[order[static_cast<size_t>(k)]];
      a.start_ms = p.start_ms + (p.end_ms - p.start_ms) * k / n;
      a.end_ms = p.start_ms + (p.end_ms - p.start_ms) * (k + 1) / n;
      a.start_aligned = k == 0 && p.start_aligned;
      a.end_aligned = k + 1 == n && p.end_aligned;
    }
    for (size_t c : order) placed[c] = true;
    sequence.insert(sequence.end(), order.begin(), order.end());
  }
  // Alignable annotations on a symbolic tier (not ELAN's) stay, at the end.
  for (size_t i = 0; i < tier.annotations.size(); ++i) {
    if (!placed[i]) sequence.push_back(i);
  }
  std::vector<EafAnnotation> ordered;
  ordered.reserve(tier.annotations.size());
  for (size_t i : sequence) ordered.push_back(std::move(tier.annotations[i]));
  tier.annotations = std::move(ordered);
  // Child tiers and errors find these annotations by their new places.
  std::vector<AnnotationPlace> places;
  places.reserve(tier.annotations.size());
  for (size_t i = 0; i < tier.annotations.size(); ++i) {
    AnnotationPlace& place = annotations_.at(tier.annotations[i].id);
    place.index = i;
    places.push_back(place);
  }
  places_[t] = std::move(places);
  return {};
}

Result<void> EafReader::CheckVocabularyRefs() {
  for (size_t t = 0; t < out_.tiers.size(); ++t) {
    const EafTier& tier = out_.tiers[t];
    const auto cv_index = vocabulary_index_.find(tier.vocabulary);
    const EafVocabulary* cv =
        cv_index == vocabulary_index_.end() ? nullptr : &out_.vocabularies[cv_index->second];
    for (const EafAnnotation& a : tier.annotations) {
      if (a.cve_ref.empty()) continue;
      const pugi::xml_node node = annotations_.at(a.id).node;
      if (cv == nullptr) {
        return Fail(Err(ErrorCode::kNotFound,
                        "annotation " + Quoted(a.id) + ": CVE_REF=" + Quoted(a.cve_ref) +
                            ", but tier " + Quoted(tier.id) + " has no controlled vocabulary",
                        node));
      }
      if (cv->external) continue;
      if (entry_ids_[cv_index->second].count(a.cve_ref) == 0) {
        return Fail(Err(ErrorCode::kNotFound,
                        "annotation " + Quoted(a.id) + ": CVE_REF=" + Quoted(a.cve_ref) +
                            " names no entry of controlled vocabulary " + Quoted(cv->id),
                        node));
      }
    }
  }
  return {};
}

Result<void> EafReader::ReadLinkSet(pugi::xml_node node) {
  EafRefLinkSet set;
  set.id = Attr(node, "LINK_SET_ID");
  if (set.id.empty()) return Fail(Err("<REF_LINK_SET> has no LINK_SET_ID", node));
  set.name = Attr(node, "LINK_SET_NAME");
  std::vector<pugi::xml_node> nodes;
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    const bool cross = Is(c, "CROSS_REF_LINK");
    if (!cross && !Is(c, "GROUP_REF_LINK")) continue;
    EafRefLink link;
    link.group = !cross;
    link.id = Attr(c, "REF_LINK_ID");
    if (link.id.empty()) return Fail(Err("<" + std::string(c.name()) + "> has no REF_LINK_ID", c));
    link.name = Attr(c, "REF_LINK_NAME");
    link.type = Attr(c, "REF_TYPE");
    link.value = TextOf(c);
    if (cross) {
      link.ref1 = Attr(c, "REF1");
      link.ref2 = Attr(c, "REF2");
      link.directionality = Attr(c, "DIRECTIONALITY");
    } else {
      // Views into pugixml's buffer, copied into link.refs.
      for (std::string_view r : anvil_internal::Tokens(c.attribute("REFS").value())) {
        link.refs.emplace_back(r);
      }
    }
    if (annotations_.count(link.id) != 0 || !link_ids_.emplace(link.id, c).second) {
      return Fail(Err(
          "REF_LINK_ID=" + Quoted(link.id) + " is used twice (by another link or by an annotation)",
          c));
    }
    set.links.push_back(std::move(link));
    nodes.push_back(c);
  }
  out_.link_sets.push_back(std::move(set));
  link_nodes_.push_back(std::move(nodes));
  return {};
}

// Every reference of a link names an annotation or a link.
Result<void> EafReader::CheckLinks() {
  const auto known = [this](const std::string& id) {
    return annotations_.count(id) != 0 || link_ids_.count(id) != 0;
  };
  for (size_t s = 0; s < out_.link_sets.size(); ++s) {
    for (size_t l = 0; l < out_.link_sets[s].links.size(); ++l) {
      const EafRefLink& link = out_.link_sets[s].links[l];
      const pugi::xml_node node = link_nodes_[s][l];
      const auto missing = [&](const char* attr, const std::string& id) {
        return Fail(Err(ErrorCode::kNotFound,
                        "link " + Quoted(link.id) + ": " + attr + " " + Quoted(id) +
                            " names no annotation or link",
                        node));
      };
      if (!link.group) {
        if (!known(link.ref1)) return missing("REF1", link.ref1);
        if (!known(link.ref2)) return missing("REF2", link.ref2);
      } else {
        if (link.refs.empty()) {
          return Fail(Err("link " + Quoted(link.id) + ": REFS is empty", node));
        }
        for (const std::string& r : link.refs) {
          if (!known(r)) return missing("REFS", r);
        }
      }
    }
  }
  return {};
}

Result<EafDocument> EafReader::Read(pugi::xml_node root) {
  if (!Is(root, "ANNOTATION_DOCUMENT")) {
    return Fail(Err("the root element is <" + std::string(root.name()) +
                        ">, not <ANNOTATION_DOCUMENT>: this is not an ELAN EAF document",
                    root));
  }
  out_.format = Attr(root, "FORMAT");
  out_.version = Attr(root, "VERSION");
  out_.author = Attr(root, "AUTHOR");
  out_.date = Attr(root, "DATE");
  if (auto r = ReadHeader(root.child("HEADER")); !r) return Fail(r.error());
  if (auto r = ReadTimeOrder(root.child("TIME_ORDER")); !r) return Fail(r.error());
  for (pugi::xml_node cv = root.child("CONTROLLED_VOCABULARY"); cv;
       cv = cv.next_sibling("CONTROLLED_VOCABULARY")) {
    if (auto r = ReadVocabulary(cv); !r) return Fail(r.error());
  }
  if (auto r = ReadTypes(root); !r) return Fail(r.error());
  for (pugi::xml_node tier = root.child("TIER"); tier; tier = tier.next_sibling("TIER")) {
    if (auto r = ReadTier(tier); !r) return Fail(r.error());
  }
  if (auto r = CheckTierGraph(); !r) return Fail(r.error());

  // Parents before children: alignable times first (a child's unaligned
  // slots lie between its parent's), then the references into the parent.
  std::vector<size_t> order(out_.tiers.size());
  for (size_t t = 0; t < order.size(); ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(),
                   [this](size_t a, size_t b) { return depth_[a] < depth_[b]; });
  for (size_t t : order) {
    if (auto r = ResolveAlignable(t); !r) return Fail(r.error());
    if (auto r = ResolveReferring(t); !r) return Fail(r.error());
  }
  if (auto r = CheckVocabularyRefs(); !r) return Fail(r.error());
  for (pugi::xml_node set = root.child("REF_LINK_SET"); set;
       set = set.next_sibling("REF_LINK_SET")) {
    if (auto r = ReadLinkSet(set); !r) return Fail(r.error());
  }
  if (auto r = CheckLinks(); !r) return Fail(r.error());
  return std::move(out_);
}

}  // namespace

Result<EafDocument> ReadEaf(std::string_view bytes, const std::string& file_for_errors) {
  anvil_internal::TextEncoding encoding;
  std::string storage;
  auto utf8 = anvil_internal::DecodeToUtf8View(bytes, &encoding, &storage, file_for_errors);
  if (!utf8) return Fail(utf8.error());
  pugi::xml_document doc;
  if (auto r = anvil_internal::LoadUtf8(&doc, *utf8, file_for_errors); !r) {
    return Fail(r.error());
  }
  EafReader reader(file_for_errors, *utf8);
  return reader.Read(doc.document_element());
}

Result<EafDocument> LoadEaf(const std::string& path) {
  auto bytes = ReadFile(path);
  if (!bytes) return Fail(bytes.error());
  return ReadEaf(*bytes, path);
}

}  // namespace pb
