#include "core/formats/eaf_import.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <pugixml.hpp>
#include <queue>
#include <set>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "core/formats/internal/anvil_xml.h"

namespace pb {
namespace {

using anvil_internal::FormatDouble;
using anvil_internal::Quoted;
using anvil_internal::Warnings;

constexpr size_t kNone = std::numeric_limits<size_t>::max();

struct PairHash {
  size_t operator()(const std::pair<int64_t, int64_t>& p) const {
    return std::hash<int64_t>()(p.first) * 31 + std::hash<int64_t>()(p.second);
  }
};

bool IsLinkType(std::string_view valuetype) {
  return valuetype.starts_with("MultiLink") || valuetype.starts_with("ReciprocalLink");
}
bool IsTextType(std::string_view valuetype) {
  return !IsLinkType(valuetype) && valuetype != kTimestampedPoseValueType;
}

// The first attribute of `spec` of a kind ("" when it has none).
std::string FirstAttribute(const AnvilTrackSpec* spec, bool (*kind)(std::string_view)) {
  if (spec == nullptr) return "";
  for (const AnvilAttributeSpec& a : spec->attributes) {
    if (kind(a.valuetype)) return a.name;
  }
  return "";
}

enum class Kind { kPrimary, kPoint, kSpan, kSingleton, kSubdivision, kSet };

std::string_view KindName(Kind kind) {
  switch (kind) {
    case Kind::kPrimary:
      return "primary";
    case Kind::kPoint:
      return "primarypoint";
    case Kind::kSpan:
      return "span";
    case Kind::kSingleton:
      return "singleton";
    case Kind::kSubdivision:
      return "subdivision";
    case Kind::kSet:
      return "set";
  }
  return "primary";
}

std::optional<Kind> KindOf(std::string_view type) {
  for (Kind k : {Kind::kPrimary, Kind::kPoint, Kind::kSpan, Kind::kSingleton, Kind::kSubdivision,
                 Kind::kSet}) {
    if (type == KindName(k)) return k;
  }
  return std::nullopt;
}

struct Attribute {
  std::string name;
  std::string text;
  std::vector<AnvilValueLink> links;
  const KeyPoseTrack* poses = nullptr;  // while writing: a pose attribute's keys
};

struct Element {
  int64_t start_ms = 0, end_ms = 0;
  const EafAnnotation* annotation = nullptr;  // nullptr for a set element
  std::string value;                          // the annotation's (or group link's) value
  size_t ref = kNone;                         // singleton / subdivision: position in the ref track
  size_t first = kNone, last = kNone;         // span: positions in the ref track
  int64_t index = 0;
  std::vector<Attribute> attributes;  // after the value attribute
  std::map<std::string, KeyPoseTrack> poses;

  Attribute& AttributeNamed(const std::string& name) {
    for (Attribute& a : attributes) {
      if (a.name == name) return a;
    }
    attributes.push_back(Attribute{name, "", {}, nullptr});
    return attributes.back();
  }
};

// The element of annotation `a`: its times and value.
Element ElementOf(const EafAnnotation& a) {
  Element e;
  e.start_ms = a.start_ms;
  e.end_ms = a.end_ms;
  e.annotation = &a;
  e.value = a.value;
  return e;
}

// An inferred spec's attribute.
struct AttributeDecl {
  std::string name, valuetype;
};

struct Track {
  std::string name;
  Kind kind = Kind::kPrimary;
  std::string ref;  // the referenced track's name
  const EafTier* tier = nullptr;
  const AnvilTrackSpec* spec = nullptr;
  std::string value_attribute;
  std::vector<AttributeDecl> declared;  // inferred spec only, value attribute first
  std::vector<Element> elements;
  bool built = false;

  void Declare(const std::string& attribute, const std::string& valuetype) {
    for (const AttributeDecl& d : declared) {
      if (d.name == attribute) return;
    }
    declared.push_back({attribute, valuetype});
  }
};

// Where an annotation or a group link ended up.
struct Place {
  size_t track = 0;
  size_t element = 0;  // position in the track's (sorted) elements
};

class Importer {
 public:
  Importer(const EafDocument& eaf, const EafImportOptions& options)
      : eaf_(eaf), options_(options) {}

  Result<EafImport> Run();

 private:
  std::string Where(const EafTier& tier) const {
    return "tier " + Quoted(tier.id) + " (line " + std::to_string(tier.line) + ")";
  }
  std::string Where(const EafAnnotation& a) const {
    return "annotation " + Quoted(a.id) + " (line " + std::to_string(a.line) + ")";
  }
  void Warn(const std::string& key, std::string message) { warnings_.Add(key, std::move(message)); }
  // Why `id` has no element: "\"a7\" is not imported", or what it became.
  std::string Missing(const std::string& id) const {
    auto it = absorbed_.find(id);
    return Quoted(id) +
           (it != absorbed_.end() ? " is " + it->second + ", not an element" : " is not imported");
  }
  size_t FindTrack(std::string_view name) const {
    auto it = track_index_.find(std::string(name));
    return it == track_index_.end() ? kNone : it->second;
  }
  size_t AddTrack(Track track) {
    track_index_.emplace(track.name, tracks_.size());
    tracks_.push_back(std::move(track));
    return tracks_.size() - 1;
  }

  void Classify();
  bool ClassifyAttributeTier(const EafTier& tier);
  bool ClassifyPoseTier(const EafTier& tier);
  void ClassifyTrack(const EafTier& tier);
  std::string ValueAttributeName(const std::string& track) const;
  std::string MembersAttributeName(const Track& set) const;
  std::string TextValueType(const EafTier& tier);
  void BuildTracks();
  void Build(Track& track);
  void BuildSpan(Track& track, const Track& ref);
  void BuildReferring(Track& track, size_t ref_index);
  void Sort(size_t track_index);
  void ApplyAttributeTiers();
  void ApplyPoseTiers();
  void ApplyLinks();
  void ReadGroupLinks();
  size_t AddSet(const std::string& name);  // kNone (with a warning) when it cannot be added
  void ReadCrossLinks();
  void NameReciprocalPartners();
  void AddGroupMembers();
  // The key pose of a pose annotation, and in *element the "element" it
  // names ("" when none).
  std::optional<KeyPose> ReadPose(const EafTier& tier, const EafAnnotation& a,
                                  std::string* element);
  std::string AnnotationXml() const;
  std::string SpecXml() const;

  const EafDocument& eaf_;
  const EafImportOptions& options_;
  Warnings warnings_;
  std::vector<Track> tracks_;
  std::unordered_map<std::string, size_t> track_index_;
  std::unordered_map<std::string, Place> places_;  // annotation and group-link ids
  // The document's tiers and vocabularies by id.
  std::unordered_map<std::string_view, const EafTier*> tier_ids_;
  std::unordered_map<std::string_view, const EafVocabulary*> vocabularies_;
  std::unordered_set<std::string_view> parents_;         // tiers that are some tier's parent
  std::unordered_set<std::string_view> link_set_names_;  // LINK_SET_NAMEs (else ids)
  // Annotations of attribute and pose tiers: what they became, for messages.
  std::unordered_map<std::string_view, std::string> absorbed_;
  const EafVocabulary* FindVocabulary(std::string_view id) const {
    auto it = vocabularies_.find(id);
    return it == vocabularies_.end() ? nullptr : it->second;
  }
  // Attribute tiers (tier, track, attribute) and pose tiers, in tier order.
  struct Dependent {
    const EafTier* tier;
    std::string track, attribute;
  };
  std::vector<Dependent> attribute_tiers_, pose_tiers_;
  // Links. The group links, as set elements.
  struct Group {
    size_t set_track;
    size_t element;
    const EafRefLink* link;
  };
  std::vector<Group> groups_;
  struct SetIndices {
    std::unordered_set<int64_t> used;  // the set's element indices
    int64_t next = 0;                  // one past the largest
    int64_t lowest_free = 0;           // no index below it is free
  };
  std::unordered_map<size_t, SetIndices> set_indices_;  // by set track
  // For each group link, the annotations and groups that cross links join
  // it with.
  std::unordered_map<std::string, std::unordered_set<std::string>> crossed_;
  // Inferred specs: each link attribute's REF_TYPE and links, and which
  // attribute holds each (REF1, REF2), to name a ReciprocalLink's partner.
  struct LinkAttribute {
    std::string type;
    std::vector<std::pair<std::string, std::string>> ends;
  };
  std::map<std::pair<size_t, std::string>, LinkAttribute> link_attributes_;
  std::map<std::pair<std::string, std::string>, std::string> attribute_of_;
};

// "T.A" for a tier T: A (or "" when `id` is not so made).
std::string Suffix(std::string_view id, std::string_view parent) {
  if (parent.empty() || id.size() <= parent.size() + 1 || !id.starts_with(parent) ||
      id[parent.size()] != '.') {
    return "";
  }
  return std::string(id.substr(parent.size() + 1));
}

std::string Importer::TextValueType(const EafTier& tier) {
  const EafVocabulary* v = FindVocabulary(tier.vocabulary);
  return v != nullptr && !v->external && !v->entries.empty() ? v->id : "String";
}

bool Importer::ClassifyAttributeTier(const EafTier& tier) {
  if (tier.constraint != EafConstraint::kSymbolicAssociation) return false;
  const std::string attribute = Suffix(tier.id, tier.parent);
  // A tier that other tiers depend on is a track: an attribute has no
  // elements to refer to.
  if (attribute.empty() || parents_.count(tier.id) != 0) return false;
  if (options_.spec != nullptr) {
    const AnvilTrackSpec* parent = options_.spec->FindTrack(tier.parent);
    const AnvilAttributeSpec* a = parent == nullptr ? nullptr : parent->FindAttribute(attribute);
    if (a == nullptr || !IsTextType(a->valuetype) || options_.spec->FindTrack(tier.id) != nullptr) {
      return false;
    }
  } else if (tier.linguistic_type.starts_with("singleton")) {
    return false;  // our writer's singleton tracks (linguistic type "singleton")
  }
  attribute_tiers_.push_back({&tier, tier.parent, attribute});
  return true;
}

bool Importer::ClassifyPoseTier(const EafTier& tier) {
  if (!tier.parent.empty() || parents_.count(tier.id) != 0) return false;
  for (size_t dot = tier.id.rfind('.'); dot != std::string::npos && dot > 0;
       dot = tier.id.rfind('.', dot - 1)) {
    const std::string track = tier.id.substr(0, dot);
    const std::string attribute = tier.id.substr(dot + 1);
    if (attribute.empty() || tier_ids_.count(track) == 0) continue;
    if (options_.spec != nullptr) {
      const AnvilTrackSpec* t = options_.spec->FindTrack(track);
      const AnvilAttributeSpec* a = t == nullptr ? nullptr : t->FindAttribute(attribute);
      if (a == nullptr || a->valuetype != kTimestampedPoseValueType) continue;
    } else {
      // The writer's pose text: one JSON object with "joints".
      bool poses = false;
      for (const EafAnnotation& a : tier.annotations) {
        if (a.value.empty()) continue;
        poses = a.value.starts_with("{") && a.value.find("\"joints\"") != std::string::npos;
        break;
      }
      if (!poses) continue;
    }
    pose_tiers_.push_back({&tier, track, attribute});
    return true;
  }
  return false;
}

void Importer::ClassifyTrack(const EafTier& tier) {
  Track t;
  t.name = tier.id;
  t.tier = &tier;
  if (options_.spec != nullptr) {
    t.spec = options_.spec->FindTrack(tier.id);
    if (t.spec == nullptr) {
      Warn(tier.id, Where(tier) + ": the spec declares no track of that name; left out");
      return;
    }
    const std::optional<Kind> kind = KindOf(t.spec->type);
    if (!kind || *kind == Kind::kSet) {
      Warn(tier.id, Where(tier) + ": the spec's track is of type " + Quoted(t.spec->type) +
                        ", which holds no annotations of a tier; left out");
      return;
    }
    t.kind = *kind;
    t.ref = t.spec->ref;
    t.value_attribute = FirstAttribute(t.spec, IsTextType);
    if (t.value_attribute.empty()) {
      for (const EafAnnotation& a : tier.annotations) {
        if (a.value.empty()) continue;
        Warn(tier.id, Where(tier) + ": track " + Quoted(t.name) +
                          " has no text attribute in the spec; the annotation values are left out");
        break;
      }
    }
  } else {
    switch (tier.constraint) {
      case EafConstraint::kTimeSubdivision:
      case EafConstraint::kSymbolicSubdivision:
        t.kind = Kind::kSubdivision;
        break;
      case EafConstraint::kSymbolicAssociation:
        t.kind = Kind::kSingleton;
        break;
      case EafConstraint::kIncludedIn:
      case EafConstraint::kNone:
        t.kind = Kind::kPrimary;
        break;
    }
    if (t.kind != Kind::kPrimary) t.ref = tier.parent;
    if (t.kind == Kind::kPrimary && !tier.annotations.empty() &&
        std::all_of(tier.annotations.begin(), tier.annotations.end(),
                    [](const EafAnnotation& a) { return a.end_ms - a.start_ms == 1; })) {
      t.kind = Kind::kPoint;
    }
    t.value_attribute = ValueAttributeName(tier.id);
    t.Declare(t.value_attribute, TextValueType(tier));
  }
  AddTrack(std::move(t));
}

// "value", or "value_2", ... when a tier or link set "T.value" would name an
// attribute of T so.
std::string Importer::ValueAttributeName(const std::string& track) const {
  std::string name = "value";
  for (int n = 2;
       tier_ids_.count(track + "." + name) != 0 || link_set_names_.count(track + "." + name) != 0 ||
       link_set_names_.count(name) != 0;
       ++n) {
    name = "value_" + std::to_string(n);
  }
  return name;
}

// "members", or "members_2", ... when it is taken on the set.
std::string Importer::MembersAttributeName(const Track& set) const {
  std::string name = "members";
  for (int n = 2; name == set.value_attribute || link_set_names_.count(set.name + "." + name) != 0;
       ++n) {
    name = "members_" + std::to_string(n);
  }
  return name;
}

void Importer::Classify() {
  for (const EafTier& tier : eaf_.tiers) {
    if (tier.id.empty()) {
      Warn("document", Where(tier) + ": a tier without a TIER_ID cannot be a track; left out");
      continue;
    }
    if (ClassifyAttributeTier(tier) || ClassifyPoseTier(tier)) continue;
    ClassifyTrack(tier);
  }
  for (const Dependent& d : attribute_tiers_) {
    for (const EafAnnotation& a : d.tier->annotations) {
      absorbed_.emplace(a.id,
                        "a value of attribute " + Quoted(d.attribute) + " of " + Quoted(d.track));
    }
  }
  for (const Dependent& d : pose_tiers_) {
    for (const EafAnnotation& a : d.tier->annotations) {
      absorbed_.emplace(a.id, "a key pose of " + Quoted(d.track));
    }
  }
}

void Importer::Sort(size_t track_index) {
  Track& t = tracks_[track_index];
  if (t.kind == Kind::kSubdivision) {
    std::stable_sort(t.elements.begin(), t.elements.end(), [](const Element& a, const Element& b) {
      return a.ref != b.ref ? a.ref < b.ref : a.start_ms < b.start_ms;
    });
  } else {
    std::stable_sort(t.elements.begin(), t.elements.end(), [](const Element& a, const Element& b) {
      return a.start_ms != b.start_ms ? a.start_ms < b.start_ms : a.end_ms < b.end_ms;
    });
  }
  for (size_t i = 0; i < t.elements.size(); ++i) {
    t.elements[i].index = static_cast<int64_t>(i);
    if (t.elements[i].annotation != nullptr) {
      places_[t.elements[i].annotation->id] = Place{track_index, i};
    }
  }
  t.built = true;
}

void Importer::BuildSpan(Track& track, const Track& ref) {
  // The first element of `ref` that starts at a span's start and the last
  // that ends at its end; a point ends 1 ms after its time, as the writer
  // resolves it.
  std::unordered_map<int64_t, size_t> first_at, last_at;  // by start, by end
  for (size_t i = 0; i < ref.elements.size(); ++i) {
    first_at.emplace(ref.elements[i].start_ms, i);
    last_at[ref.elements[i].end_ms] = i;
  }
  for (const EafAnnotation& a : track.tier->annotations) {
    const auto f = first_at.find(a.start_ms);
    const auto l = last_at.find(a.end_ms);
    const size_t first = f == first_at.end() ? kNone : f->second;
    const size_t last = l == last_at.end() ? kNone : l->second;
    if (first == kNone || last == kNone || last < first) {
      Warn(track.name, Where(a) + " on " + Where(*track.tier) + ": no elements of " +
                           Quoted(ref.name) + " run from " + std::to_string(a.start_ms) +
                           " ms to " + std::to_string(a.end_ms) + " ms; the span is left out");
      continue;
    }
    Element e = ElementOf(a);
    e.first = first;
    e.last = last;
    track.elements.push_back(std::move(e));
  }
}

// Which elements of a track hold an interval, for queries in order of
// their start: a sweep that keeps the elements that started and have not
// ended yet, latest start first. Each element enters and leaves once, so n
// queries over n elements cost O(n log n) plus the held elements looked at.
class Holders {
 public:
  explicit Holders(const std::vector<Element>& elements) : elements_(elements) {
    by_start_.resize(elements.size());
    for (size_t i = 0; i < by_start_.size(); ++i) by_start_[i] = i;
    std::stable_sort(by_start_.begin(), by_start_.end(), [&](size_t a, size_t b) {
      return elements[a].start_ms < elements[b].start_ms;
    });
  }
  // Up to `count` elements with start <= start_ms and end_ms <= end, latest
  // start first. `start_ms` must not decrease from call to call.
  std::vector<size_t> Find(int64_t start_ms, int64_t end_ms, size_t count) {
    for (; next_ < by_start_.size() && elements_[by_start_[next_]].start_ms <= start_ms; ++next_) {
      const Element& e = elements_[by_start_[next_]];
      active_.emplace(e.start_ms, by_start_[next_]);
      ends_.emplace(e.end_ms, by_start_[next_]);
    }
    // Ended before this query starts: no later query can use them.
    while (!ends_.empty() && ends_.top().first < start_ms) {
      const size_t p = ends_.top().second;
      active_.erase({elements_[p].start_ms, p});
      ends_.pop();
    }
    std::vector<size_t> out;
    for (auto it = active_.begin(); it != active_.end() && out.size() < count; ++it) {
      if (end_ms <= elements_[it->second].end_ms) out.push_back(it->second);
    }
    return out;
  }

 private:
  using Entry = std::pair<int64_t, size_t>;  // (time, position)
  const std::vector<Element>& elements_;
  std::vector<size_t> by_start_;
  size_t next_ = 0;
  std::set<Entry, std::greater<>> active_;  // (start, position), latest first
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> ends_;  // earliest end on top
};

void Importer::BuildReferring(Track& track, size_t ref_index) {
  const Track& ref = tracks_[ref_index];
  const std::vector<EafAnnotation>& annotations = track.tier->annotations;
  // An aligned annotation's parent is the element of `ref` that holds its
  // interval, the latest to start; a singleton's has its very interval.
  // Found in one sweep, in order of start.
  std::vector<size_t> parents(annotations.size(), kNone);
  std::unordered_map<std::pair<int64_t, int64_t>, size_t, PairHash> exact;  // latest, by interval
  std::vector<size_t> aligned;
  for (size_t i = 0; i < annotations.size(); ++i) {
    if (annotations[i].alignable) aligned.push_back(i);
  }
  if (track.kind == Kind::kSingleton) {
    for (size_t p = 0; p < ref.elements.size(); ++p) {
      exact[{ref.elements[p].start_ms, ref.elements[p].end_ms}] = p;
    }
    for (size_t i : aligned) {
      auto it = exact.find({annotations[i].start_ms, annotations[i].end_ms});
      if (it != exact.end()) parents[i] = it->second;
    }
  } else {
    std::stable_sort(aligned.begin(), aligned.end(), [&](size_t x, size_t y) {
      return annotations[x].start_ms < annotations[y].start_ms;
    });
    Holders holders(ref.elements);
    for (size_t i : aligned) {
      const std::vector<size_t> p = holders.Find(annotations[i].start_ms, annotations[i].end_ms, 1);
      if (!p.empty()) parents[i] = p.front();
    }
  }
  for (size_t i = 0; i < annotations.size(); ++i) {
    const EafAnnotation& a = annotations[i];
    size_t parent = parents[i];
    if (!a.alignable) {
      auto it = places_.find(a.ref);
      if (it != places_.end() && it->second.track == ref_index) parent = it->second.element;
    }
    if (parent == kNone) {
      Warn(track.name,
           Where(a) + " on " + Where(*track.tier) + ": no element of " + Quoted(ref.name) +
               (a.alignable ? " holds its interval" : " is the one it refers to") + "; left out");
      continue;
    }
    Element e = ElementOf(a);
    e.ref = parent;
    track.elements.push_back(std::move(e));
  }
}

void Importer::Build(Track& track) {
  switch (track.kind) {
    case Kind::kPrimary:
    case Kind::kPoint:
      for (const EafAnnotation& a : track.tier->annotations) {
        track.elements.push_back(ElementOf(a));
      }
      break;
    case Kind::kSpan:
      BuildSpan(track, tracks_[FindTrack(track.ref)]);
      break;
    case Kind::kSingleton:
    case Kind::kSubdivision:
      BuildReferring(track, FindTrack(track.ref));
      break;
    case Kind::kSet:
      break;
  }
}

void Importer::BuildTracks() {
  // Referenced tracks first: a span, singleton or subdivision needs its
  // reference's element order. Each pass builds what it can.
  for (bool progress = true; progress;) {
    progress = false;
    for (size_t i = 0; i < tracks_.size(); ++i) {
      Track& t = tracks_[i];
      if (t.built) continue;
      const bool needs_ref =
          t.kind == Kind::kSpan || t.kind == Kind::kSingleton || t.kind == Kind::kSubdivision;
      if (needs_ref) {
        const size_t r = FindTrack(t.ref);
        if (r == kNone || !tracks_[r].built) continue;
      }
      Build(t);
      Sort(i);
      progress = true;
    }
  }
  for (Track& t : tracks_) {
    if (t.built) continue;
    Warn(t.name, Where(*t.tier) + ": its " + std::string(KindName(t.kind)) + " track refers to " +
                     Quoted(t.ref) +
                     (FindTrack(t.ref) == kNone ? ", which is not imported"
                                                : ", through references that form a cycle") +
                     "; its annotations are left out");
    t.built = true;  // written empty, so the track is still there
  }
}

void Importer::ApplyAttributeTiers() {
  for (const Dependent& d : attribute_tiers_) {
    const size_t t = FindTrack(d.track);
    if (t == kNone) {
      Warn(d.tier->id, Where(*d.tier) + ": its parent " + Quoted(d.track) +
                           " is not imported; attribute " + Quoted(d.attribute) + " is left out");
      continue;
    }
    if (options_.spec == nullptr) tracks_[t].Declare(d.attribute, TextValueType(*d.tier));
    for (const EafAnnotation& a : d.tier->annotations) {
      auto it = places_.find(a.ref);
      if (it == places_.end() || it->second.track != t) {
        Warn(d.tier->id, Where(a) + " on " + Where(*d.tier) +
                             ": the element it describes: " + Missing(a.ref) + "; left out");
        continue;
      }
      if (a.value.empty()) continue;
      tracks_[t].elements[it->second.element].AttributeNamed(d.attribute).text = a.value;
    }
  }
}

std::optional<KeyPose> Importer::ReadPose(const EafTier& tier, const EafAnnotation& a,
                                          std::string* element) {
  const Skeleton& skeleton = *options_.skeleton;
  auto bad = [&](const std::string& why) {
    Warn(tier.id, Where(a) + " on " + Where(tier) + ": " + why + "; the key pose is left out");
    return std::nullopt;
  };
  const nlohmann::json j = nlohmann::json::parse(a.value, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return bad("the value is not a JSON object");
  KeyPose key;
  key.pose = Pose::Rest(skeleton);
  auto t = j.find("t");
  if (t == j.end() || !t->is_number() || !std::isfinite(t->get<double>())) {
    return bad("\"t\" is not a finite number");
  }
  key.time_s = t->get<double>();
  element->clear();
  if (auto e = j.find("element"); e != j.end()) {
    if (!e->is_string()) return bad("\"element\" is not an annotation id");
    *element = e->get<std::string>();
  }
  if (auto f = j.find("frame"); f != j.end()) {
    if (!f->is_number_integer()) return bad("\"frame\" is not an integer");
    key.frame = f->get<int64_t>();
  }
  if (auto r = j.find("root"); r != j.end()) {
    if (!r->is_array() || r->size() != 3 ||
        !std::all_of(r->begin(), r->end(), [](const auto& v) { return v.is_number(); })) {
      return bad("\"root\" is not three numbers");
    }
    key.pose.root_translation_m =
        Vec3((*r)[0].get<double>(), (*r)[1].get<double>(), (*r)[2].get<double>());
  }
  auto joints = j.find("joints");
  if (joints == j.end() || !joints->is_object()) return bad("\"joints\" is not an object");
  for (auto it = joints->begin(); it != joints->end(); ++it) {
    const std::optional<int> joint = skeleton.FindJoint(it.key());
    if (!joint) return bad("the skeleton has no joint " + Quoted(it.key()));
    const nlohmann::json& q = it.value();
    if (!q.is_array() || q.size() != 4 ||
        !std::all_of(q.begin(), q.end(), [](const auto& v) { return v.is_number(); })) {
      return bad("joint " + Quoted(it.key()) + " is not four numbers [w, x, y, z]");
    }
    key.pose.local_rotations[static_cast<size_t>(*joint)] =
        Quat(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
  }
  return key;
}

void Importer::ApplyPoseTiers() {
  for (const Dependent& d : pose_tiers_) {
    const size_t t = FindTrack(d.track);
    if (t == kNone) {
      Warn(d.tier->id, Where(*d.tier) + ": its track " + Quoted(d.track) +
                           " is not imported; the key poses are left out");
      continue;
    }
    if (options_.skeleton == nullptr) {
      if (!d.tier->annotations.empty()) {
        Warn(d.tier->id, Where(*d.tier) + ": no skeleton to read the key poses with; left out");
      }
      continue;
    }
    if (options_.spec == nullptr) tracks_[t].Declare(d.attribute, "TimestampedPose");
    Track& track = tracks_[t];
    struct Key {
      int64_t ms;
      KeyPose pose;
      const EafAnnotation* annotation;
    };
    std::vector<Key> keys;
    auto insert = [&](Element& e, const Key& k) {
      KeyPoseTrack& poses = e.poses[d.attribute];
      const size_t before = poses.size();
      const EafAnnotation& a = *k.annotation;
      if (Result<size_t> in = poses.Insert(*options_.skeleton, k.pose); !in) {
        Warn(d.tier->id, Where(a) + " on " + Where(*d.tier) + ": " + in.error().message +
                             "; the key pose is left out");
      } else if (poses.size() == before) {
        Warn(d.tier->id, Where(a) + " on " + Where(*d.tier) +
                             ": another key pose of the same element has the same time " +
                             FormatDouble(k.pose.time_s) + " s; this one replaces it");
      }
    };
    for (const EafAnnotation& a : d.tier->annotations) {
      std::string element;
      std::optional<KeyPose> key = ReadPose(*d.tier, a, &element);
      if (!key) continue;
      // The writer names the element; its time alone cannot tell two
      // touching elements apart.
      if (auto it = places_.find(element); !element.empty() && it != places_.end()) {
        if (it->second.track == t) {
          insert(track.elements[it->second.element], Key{0, std::move(*key), &a});
          continue;
        }
        Warn(d.tier->id, Where(a) + " on " + Where(*d.tier) + ": its \"element\" " +
                             Quoted(element) + " is not on " + Quoted(track.name) +
                             "; placed by its time");
      }
      const double ms = std::round(key->time_s * 1000.0);
      if (!(ms >= 0.0 && ms <= 9.0e15)) {
        Warn(d.tier->id, Where(a) + " on " + Where(*d.tier) + ": its time " +
                             FormatDouble(key->time_s) + " s is out of range; left out");
        continue;
      }
      keys.push_back({static_cast<int64_t>(ms), std::move(*key), &a});
    }
    std::stable_sort(keys.begin(), keys.end(),
                     [](const Key& a, const Key& b) { return a.ms < b.ms; });
    // A key without "element" (not written by us) goes to the element that
    // holds its time, the latest to start: where one element ends and the
    // next starts, the one that starts (a key at an element's start is its
    // first). Keys of one millisecond go one to each of the latest holders,
    // in time order, as the writer lists them (the end of one element, then
    // the start of the next).
    Holders holders(track.elements);
    for (size_t g = 0; g < keys.size();) {
      size_t end = g;
      while (end < keys.size() && keys[end].ms == keys[g].ms) ++end;
      std::vector<size_t> found = holders.Find(keys[g].ms, keys[g].ms, end - g);
      std::reverse(found.begin(), found.end());  // in time order
      for (size_t k = g; k < end; ++k) {
        if (found.empty()) {
          Warn(d.tier->id, Where(*keys[k].annotation) + " on " + Where(*d.tier) +
                               ": no element of " + Quoted(track.name) + " holds its time " +
                               FormatDouble(keys[k].pose.time_s) + " s; the key pose is left out");
          continue;
        }
        insert(track.elements[found[std::min(k - g, found.size() - 1)]], keys[k]);
      }
      g = end;
    }
  }
}

// "S[7]" of a set S: 7.
std::optional<int64_t> SetIndex(std::string_view name, std::string_view set) {
  if (name.size() < set.size() + 3 || !name.starts_with(set) || name[set.size()] != '[' ||
      name.back() != ']') {
    return std::nullopt;
  }
  const std::string_view digits = name.substr(set.size() + 1, name.size() - set.size() - 2);
  int64_t v = 0;
  const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  // ANVIL's indices are Java ints.
  if (ec != std::errc() || p != digits.data() + digits.size() || v < 0 ||
      v > std::numeric_limits<int32_t>::max()) {
    return std::nullopt;
  }
  return v;
}

void Importer::ApplyLinks() {
  ReadGroupLinks();
  ReadCrossLinks();
  if (options_.spec == nullptr) NameReciprocalPartners();
  AddGroupMembers();
}

// Group links: the elements of a set named after their link set.
void Importer::ReadGroupLinks() {
  for (const EafRefLinkSet& ls : eaf_.link_sets) {
    const std::string set_name = ls.name.empty() ? ls.id : ls.name;
    if (set_name.empty()) {
      if (!ls.links.empty()) {
        Warn("document", "a reference link set without a name or id cannot be a set; left out");
      }
      continue;
    }
    size_t s = kNone;
    for (const EafRefLink& link : ls.links) {
      if (!link.group) continue;
      if (s == kNone) {
        s = AddSet(set_name);
        if (s == kNone) break;
      }
      Track& set = tracks_[s];
      SetIndices& indices = set_indices_[s];
      Element e;
      e.value = link.value;
      const std::optional<int64_t> index = SetIndex(link.name, set_name);
      e.index = index && indices.used.count(*index) == 0 ? *index : indices.next;
      if (e.index > std::numeric_limits<int32_t>::max()) {
        // Past ANVIL's largest index: the lowest one still free.
        while (indices.used.count(indices.lowest_free) != 0) ++indices.lowest_free;
        e.index = indices.lowest_free;
      }
      indices.used.insert(e.index);
      indices.next = std::max(indices.next, e.index + 1);
      places_[link.id] = Place{s, set.elements.size()};
      groups_.push_back({s, set.elements.size(), &link});
      set.elements.push_back(std::move(e));
    }
  }
}

size_t Importer::AddSet(const std::string& name) {
  const AnvilTrackSpec* spec = nullptr;
  if (options_.spec != nullptr) {
    spec = options_.spec->FindTrack(name);
    if (spec == nullptr || spec->type != "set") {
      Warn(name, "reference link set " + Quoted(name) +
                     ": the spec declares no set of that name; its group links are left out");
      return kNone;
    }
  }
  if (const size_t existing = FindTrack(name); existing != kNone) {
    // Two link sets of one name (ELAN allows it) hold one set's elements.
    if (tracks_[existing].kind == Kind::kSet) return existing;
    Warn(name, "reference link set " + Quoted(name) +
                   ": a track of that name is imported already; its group links are left out");
    return kNone;
  }
  Track set;
  set.name = name;
  set.kind = Kind::kSet;
  set.spec = spec;
  set.built = true;
  if (spec != nullptr) {
    set.value_attribute = FirstAttribute(spec, IsTextType);
  } else {
    set.value_attribute = ValueAttributeName(name);
    set.Declare(set.value_attribute, "String");
  }
  return AddTrack(std::move(set));
}

// Cross links: <value-link>s of the attribute their link set names.
void Importer::ReadCrossLinks() {
  for (const EafRefLinkSet& ls : eaf_.link_sets) {
    const std::string set_name = ls.name.empty() ? ls.id : ls.name;
    for (const EafRefLink& link : ls.links) {
      if (link.group) continue;
      // Every cross link, imported or not, says which REFS of a group are
      // not its members.
      crossed_[link.ref1].insert(link.ref2);
      crossed_[link.ref2].insert(link.ref1);
      auto from = places_.find(link.ref1);
      auto to = places_.find(link.ref2);
      if (from == places_.end() || to == places_.end()) {
        Warn(set_name, "reference link " + Quoted(link.id) + " in " + Quoted(set_name) + ": " +
                           Missing(from == places_.end() ? link.ref1 : link.ref2) +
                           "; the link is left out");
        continue;
      }
      Track& source = tracks_[from->second.track];
      std::string attribute = Suffix(set_name, source.name);
      if (attribute.empty()) attribute = set_name;
      if (attribute.empty()) {
        Warn("document",
             "reference link " + Quoted(link.id) +
                 " is in a set without a name or id, which would name its attribute; left out");
        continue;
      }
      if (options_.spec != nullptr) {
        const AnvilAttributeSpec* a =
            source.spec == nullptr ? nullptr : source.spec->FindAttribute(attribute);
        if (a == nullptr || !IsLinkType(a->valuetype)) {
          Warn(set_name, "reference link " + Quoted(link.id) + " in " + Quoted(set_name) +
                             ": the spec declares no link attribute " + Quoted(attribute) + " of " +
                             Quoted(source.name) + "; the link is left out");
          continue;
        }
      } else {
        source.Declare(attribute, "MultiLink");
        LinkAttribute& la = link_attributes_[{from->second.track, attribute}];
        if (la.ends.empty()) la.type = link.type;
        la.ends.emplace_back(link.ref1, link.ref2);
        attribute_of_.emplace(std::pair(link.ref1, link.ref2), attribute);
      }
      const Track& target = tracks_[to->second.track];
      source.elements[from->second.element].AttributeNamed(attribute).links.push_back(
          AnvilValueLink{target.name, target.elements[to->second.element].index});
    }
  }
}

// ANVIL stores a ReciprocalLink(B) at both ends: attribute B of the linked
// element links back. An inferred spec names B from a link that goes back.
void Importer::NameReciprocalPartners() {
  for (const auto& [key, la] : link_attributes_) {
    if (!la.type.starts_with("ReciprocalLink")) continue;
    std::string partner;
    for (const auto& [ref1, ref2] : la.ends) {
      auto it = attribute_of_.find({ref2, ref1});
      if (it != attribute_of_.end()) {
        partner = it->second;
        break;
      }
    }
    for (AttributeDecl& d : tracks_[key.first].declared) {
      if (d.name == key.second) {
        d.valuetype = partner.empty() ? "ReciprocalLink" : "ReciprocalLink(" + partner + ")";
      }
    }
  }
}

// A group's REFS hold what the set element links to and what links to it
// (docs/formats/eaf-export.md). Our writer also writes both as cross links,
// read above; a REF that no cross link joins with the group is a member of
// the set element.
void Importer::AddGroupMembers() {
  for (const Group& g : groups_) {
    Track& set = tracks_[g.set_track];
    const std::string attribute =
        options_.spec != nullptr ? FirstAttribute(set.spec, IsLinkType) : MembersAttributeName(set);
    const std::unordered_set<std::string>& crossed = crossed_[g.link->id];
    for (const std::string& r : g.link->refs) {
      if (crossed.count(r) != 0) continue;
      auto to = places_.find(r);
      if (to == places_.end()) {
        Warn(set.name, "group link " + Quoted(g.link->id) + " of " + Quoted(set.name) + ": " +
                           Missing(r) + "; that member is left out");
        continue;
      }
      if (attribute.empty()) {
        Warn(set.name, "group link " + Quoted(g.link->id) + ": set " + Quoted(set.name) +
                           " has no link attribute in the spec; its members are left out");
        break;
      }
      if (options_.spec == nullptr) set.Declare(attribute, "MultiLink");
      const Track& target = tracks_[to->second.track];
      set.elements[g.element].AttributeNamed(attribute).links.push_back(
          AnvilValueLink{target.name, target.elements[to->second.element].index});
    }
  }
}

std::string Seconds(int64_t ms) { return FormatDouble(static_cast<double>(ms) / 1000.0); }

void AppendAttribute(pugi::xml_node el, const Attribute& attribute, const Skeleton* skeleton) {
  pugi::xml_node a = el.append_child("attribute");
  a.append_attribute("name") = attribute.name.c_str();
  if (!attribute.text.empty()) a.text() = attribute.text.c_str();
  if (attribute.poses != nullptr) anvil_internal::AppendKeyPoses(a, *skeleton, *attribute.poses);
  for (const AnvilValueLink& l : attribute.links) {
    pugi::xml_node v = a.append_child("value-link");
    v.append_attribute("ref-track") = l.track.c_str();
    v.append_attribute("ref-index") = std::to_string(l.index).c_str();
  }
}

// The relative path ANVIL wants for the video: RELATIVE_MEDIA_URL without
// "./", else the last part of MEDIA_URL, decoded.
std::string VideoSrc(const EafDocument& eaf) {
  if (eaf.media.empty()) return "";
  const EafMedia& m = eaf.media.front();
  std::string src = m.relative_url.empty() ? m.url : m.relative_url;
  if (src.starts_with("./")) {
    src = src.substr(2);
  } else if (m.relative_url.empty()) {
    const size_t slash = src.rfind('/');
    if (slash != std::string::npos) src = src.substr(slash + 1);
  }
  return PercentDecode(src);
}

std::string Importer::AnnotationXml() const {
  pugi::xml_document doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  pugi::xml_node root = doc.append_child("annotation");
  pugi::xml_node head = root.append_child("head");
  head.append_child("specification").append_attribute("src") = options_.spec_src.c_str();
  if (const std::string video = options_.video_src.empty() ? VideoSrc(eaf_) : options_.video_src;
      !video.empty()) {
    pugi::xml_node v = head.append_child("video");
    v.append_attribute("src") = video.c_str();
    v.append_attribute("master") = "true";
  }
  if (!eaf_.author.empty()) {
    pugi::xml_node info = head.append_child("info");
    info.append_attribute("key") = "coder";
    info.append_attribute("type") = "String";
    info.text() = eaf_.author.c_str();
  }
  pugi::xml_node body = root.append_child("body");
  for (const Track& t : tracks_) {
    pugi::xml_node track = body.append_child(t.kind == Kind::kSet ? "set" : "track");
    track.append_attribute("name") = t.name.c_str();
    if (t.kind != Kind::kSet)
      track.append_attribute("type") = std::string(KindName(t.kind)).c_str();
    if (!t.ref.empty()) track.append_attribute("ref") = t.ref.c_str();
    // A track whose reference is not imported has no elements.
    const size_t r = FindTrack(t.ref);
    const std::vector<Element>* ref_elements = r == kNone ? nullptr : &tracks_[r].elements;
    pugi::xml_node group;
    size_t group_ref = kNone;
    for (const Element& e : t.elements) {
      pugi::xml_node parent = track;
      bool first_in_group = false;
      if (t.kind == Kind::kSubdivision) {
        if (e.ref != group_ref) {
          group = track.append_child("el-group");
          group.append_attribute("ref") = std::to_string((*ref_elements)[e.ref].index).c_str();
          group_ref = e.ref;
          first_in_group = true;
        }
        parent = group;
      }
      pugi::xml_node el = parent.append_child("el");
      el.append_attribute("index") = std::to_string(e.index).c_str();
      switch (t.kind) {
        case Kind::kPrimary:
          el.append_attribute("start") = Seconds(e.start_ms).c_str();
          el.append_attribute("end") = Seconds(e.end_ms).c_str();
          break;
        case Kind::kPoint:
          el.append_attribute("time") = Seconds(e.start_ms).c_str();
          break;
        case Kind::kSpan:
          el.append_attribute("start") = std::to_string((*ref_elements)[e.first].index).c_str();
          el.append_attribute("end") = std::to_string((*ref_elements)[e.last].index).c_str();
          break;
        case Kind::kSingleton:
          el.append_attribute("ref") = std::to_string((*ref_elements)[e.ref].index).c_str();
          break;
        case Kind::kSubdivision:
          if (!first_in_group) el.append_attribute("start") = Seconds(e.start_ms).c_str();
          break;
        case Kind::kSet:
          break;
      }
      // The value attribute first, then in the order of the spec (when
      // there is one) or of the tiers and link sets.
      std::vector<Attribute> attributes;
      if (!e.value.empty() && !t.value_attribute.empty()) {
        attributes.push_back(Attribute{t.value_attribute, e.value, {}, nullptr});
      }
      attributes.insert(attributes.end(), e.attributes.begin(), e.attributes.end());
      for (const auto& [name, keys] : e.poses) {
        if (!keys.empty()) attributes.push_back(Attribute{name, "", {}, &keys});
      }
      if (t.spec != nullptr) {
        auto rank = [&](const Attribute& a) {
          for (size_t i = 0; i < t.spec->attributes.size(); ++i) {
            if (t.spec->attributes[i].name == a.name) return i;
          }
          return t.spec->attributes.size();
        };
        std::stable_sort(attributes.begin(), attributes.end(),
                         [&](const Attribute& a, const Attribute& b) { return rank(a) < rank(b); });
      }
      for (const Attribute& a : attributes) AppendAttribute(el, a, options_.skeleton);
    }
  }
  return anvil_internal::SaveUtf8(doc);
}

std::string Importer::SpecXml() const {
  pugi::xml_document doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  doc.append_child(pugi::node_comment)
      .set_value(" Inferred by posebridge from an ELAN EAF document (docs/formats/eaf-import.md) ");
  pugi::xml_node root = doc.append_child("annotation-spec");
  pugi::xml_node head = root.append_child("head");
  pugi::xml_node types = head.append_child("valuetype-def");
  std::unordered_set<std::string_view> sets;
  for (const Track& t : tracks_) {
    for (const AttributeDecl& d : t.declared) {
      const EafVocabulary* v = FindVocabulary(d.valuetype);
      if (v == nullptr || !sets.insert(v->id).second) continue;
      pugi::xml_node set = types.append_child("valueset");
      set.append_attribute("name") = v->id.c_str();
      std::unordered_set<std::string_view> seen;
      for (const EafVocabularyEntry& entry : v->entries) {
        if (entry.value.empty() || !seen.insert(entry.value).second) continue;
        set.append_child("value-el").text() = entry.value.c_str();
      }
    }
  }
  if (sets.empty()) root.remove_child(head);
  pugi::xml_node body = root.append_child("body");
  // A dotted name "a.b.c" is track c in group b in group a, as ANVIL names
  // tracks of groups; a name with an empty part is declared as it is.
  std::map<std::string, pugi::xml_node> groups;
  for (const Track& t : tracks_) {
    pugi::xml_node parent = body;
    std::string local = t.name;
    std::vector<std::string> parts;
    for (size_t start = 0;;) {
      const size_t dot = t.name.find('.', start);
      parts.push_back(t.name.substr(start, dot == std::string::npos ? dot : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    if (parts.size() > 1 &&
        std::none_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); })) {
      std::string path;
      for (size_t i = 0; i + 1 < parts.size(); ++i) {
        path += (i == 0 ? "" : ".") + parts[i];
        auto [it, added] = groups.emplace(path, pugi::xml_node());
        if (added) {
          it->second = parent.append_child("group");
          it->second.append_attribute("name") = parts[i].c_str();
        }
        parent = it->second;
      }
      local = parts.back();
    }
    pugi::xml_node spec = parent.append_child(t.kind == Kind::kSet ? "set-spec" : "track-spec");
    spec.append_attribute("name") = local.c_str();
    if (t.kind != Kind::kSet) spec.append_attribute("type") = std::string(KindName(t.kind)).c_str();
    if (!t.ref.empty()) spec.append_attribute("ref") = t.ref.c_str();
    for (const AttributeDecl& d : t.declared) {
      pugi::xml_node a = spec.append_child("attribute");
      a.append_attribute("name") = d.name.c_str();
      a.append_attribute("valuetype") = d.valuetype.c_str();
      if (d.valuetype == kTimestampedPoseValueType) {
        a.append_attribute("skeleton") = options_.skeleton_name.c_str();
      }
    }
  }
  return anvil_internal::SaveUtf8(doc);
}

Result<EafImport> Importer::Run() {
  if (eaf_.tiers.empty()) {
    return Fail(ErrorCode::kInvalidArgument, "the EAF document has no tiers: nothing to import");
  }
  for (const EafTier& t : eaf_.tiers) tier_ids_.emplace(t.id, &t);
  for (const EafVocabulary& v : eaf_.vocabularies) vocabularies_.emplace(v.id, &v);
  for (const EafTier& t : eaf_.tiers) {
    if (!t.parent.empty()) parents_.insert(t.parent);
  }
  for (const EafRefLinkSet& ls : eaf_.link_sets) {
    link_set_names_.insert(ls.name.empty() ? std::string_view(ls.id) : std::string_view(ls.name));
  }
  Classify();
  if (tracks_.empty()) {
    return Fail(ErrorCode::kInvalidArgument, "no tier of the EAF document is a track of the spec");
  }
  BuildTracks();
  ApplyAttributeTiers();
  ApplyLinks();
  ApplyPoseTiers();

  std::optional<AnvilSpec> spec;
  if (options_.spec == nullptr) {
    Result<AnvilSpec> parsed = AnvilSpec::Parse(SpecXml(), options_.spec_src);
    if (!parsed) return tl::unexpected(parsed.error());
    spec.emplace(std::move(*parsed));
  }
  Result<AnvilAnnotation> annotation = AnvilAnnotation::Parse(AnnotationXml(), "(imported)");
  if (!annotation) return tl::unexpected(annotation.error());

  EafImport out{std::move(*annotation), std::move(spec), {}, 0, 0, 0, 0};
  for (const Track& t : tracks_) {
    ++out.tracks;
    out.elements += static_cast<int64_t>(t.elements.size());
    for (const Element& e : t.elements) {
      for (const Attribute& a : e.attributes) out.links += static_cast<int64_t>(a.links.size());
      for (const auto& [name, keys] : e.poses) out.key_poses += static_cast<int64_t>(keys.size());
    }
  }
  out.warnings = warnings_.Finish();
  return out;
}

}  // namespace

std::string PercentDecode(std::string_view uri) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(uri.size());
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out += static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

std::string FileUrlPath(std::string_view url) {
  if (!url.starts_with("file:")) return "";
  url.remove_prefix(5);
  if (url.starts_with("///")) {
    url.remove_prefix(2);  // an empty host
  } else if (url.starts_with("//localhost/")) {
    url.remove_prefix(11);
  }
  std::string path = PercentDecode(url);
  // "/C:/..." is a Windows drive.
  if (path.size() >= 3 && path[0] == '/' && std::isalpha(static_cast<unsigned char>(path[1])) &&
      path[2] == ':') {
    path.erase(0, 1);
  }
  return path;
}

Result<EafImport> ImportEaf(const EafDocument& eaf, const EafImportOptions& options) {
  return Importer(eaf, options).Run();
}

}  // namespace pb
