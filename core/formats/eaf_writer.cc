#include "core/formats/eaf_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <pugixml.hpp>
#include <set>
#include <string_view>
#include <utility>

#include "core/formats/internal/anvil_xml.h"
#include "core/io/file.h"

namespace pb {
namespace {

using anvil_internal::FormatDouble;
using anvil_internal::Quoted;
using anvil_internal::Warnings;

constexpr const char* kLanguageId = "und";
constexpr const char* kTimeSubdivision = "Time_Subdivision";
constexpr const char* kSymbolicAssociation = "Symbolic_Association";
// Warnings of one kind about one track beyond this many are only counted.

bool StartsWith(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

// "2026-12-13T12:05:04Z".
std::string FormatUtc(std::chrono::sys_seconds t) {
  using namespace std::chrono;
  const auto day = floor<days>(t);
  const year_month_day ymd{day};
  const hh_mm_ss<seconds> hms{t - day};
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), "%04d-%02u-%02uT%02ld:%02ld:%02ldZ",
                static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()),
                static_cast<unsigned>(ymd.day()),
                static_cast<long>(hms.hours().count()),
                static_cast<long>(hms.minutes().count()),
                static_cast<long>(hms.seconds().count()));
  return buffer;
}

// Whole milliseconds of a time in seconds; nullopt when the result does not
// fit TIME_VALUE (xsd:unsignedInt: 0 .. 2^32 - 1 ms).
std::optional<int64_t> Ms(double t_s) {
  const double ms = std::round(t_s * 1000.0);
  if (!(ms >= 0.0 && ms < 4294967295.0)) return std::nullopt;
  return static_cast<int64_t>(ms);
}

std::string JsonString(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\u%04x",
                    static_cast<unsigned>(u));
      out += buffer;
    } else {
      out += c;
    }
  }
  out += '"';
  return out;
}

// The documented text form of a key pose (docs/formats/eaf-export.md);
// `element` is the annotation id of the element that holds it ("" when the
// element is not exported).
std::string PoseJson(const Skeleton& skeleton, const KeyPose& key, const std::string& element) {
  std::string out = "{\"t\":" + FormatDouble(key.time_s) +
                    ",\"frame\":" + std::to_string(key.frame);
  if (!element.empty()) out += ",\"element\":" + JsonString(element);
  out += ",\"root\":[";
  const Vec3& r = key.pose.root_translation_m;
  out += FormatDouble(r.x()) + "," + FormatDouble(r.y()) + "," +
         FormatDouble(r.z()) + "],\"joints\":{";
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    const Quat& q = key.pose.local_rotations[static_cast<size_t>(j)];
    if (j != 0) out += ',';
    out += JsonString(skeleton.name(j)) + ":[" + FormatDouble(q.w()) + "," +
           FormatDouble(q.x()) + "," + FormatDouble(q.y()) + "," +
           FormatDouble(q.z()) + "]";
  }
  out += "}}";
  return out;
}

// Percent-encodes what a URI path may not hold as it is (spaces, '%', '#',
// '?', non-ASCII bytes, ...).
std::string UriEncodePath(std::string_view path) {
  static constexpr std::string_view kKeep = "-._~/:!$&'()*+,;=@";
  std::string out;
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                       (c >= '0' && c <= '9');
    if (alnum || kKeep.find(c) != std::string_view::npos) {
      out += c;
    } else {
      char buffer[4];
      std::snprintf(buffer, sizeof(buffer), "%%%02X",
                    static_cast<unsigned>(u));
      out += buffer;
    }
  }
  return out;
}

// ELAN's MIME types for the media it plays.
std::string MimeType(std::string_view src) {
  const size_t dot = src.rfind('.');
  std::string ext;
  if (dot != std::string_view::npos) {
    for (const char c : src.substr(dot + 1)) {
      ext += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    }
  }
  if (ext == "mpg" || ext == "mpeg") return "video/mpeg";
  if (ext == "mp4" || ext == "m4v") return "video/mp4";
  if (ext == "mov") return "video/quicktime";
  if (ext == "wav") return "audio/x-wav";
  if (ext == "mp3" || ext == "aac" || ext == "m4a" || ext == "ogg" ||
      ext == "flac") {
    return "audio/*";
  }
  return "video/*";
}

enum class AttrKind {
  kText,  // a label, string, boolean or number: annotation values
  kLink,  // MultiLink / ReciprocalLink: <value-link>s
  kPose,  // TimestampedPose: key poses
};

struct AttrModel {
  std::string name;
  AttrKind kind = AttrKind::kText;
  std::string valuetype;  // from the spec; "" when not declared there
  std::vector<std::string> values;  // the spec's value set
  std::string cv_id;                // "" without a value set
  bool declared = false;            // in the spec
};

// What the tier of a track's elements is in EAF.
enum class TierShape {
  kNone,         // no tier (sets, unsupported types, dropped tracks)
  kAligned,      // independent, time-aligned (primary, point, span, ...)
  kSubdivision,  // Time_Subdivision child of the referenced track's tier
  kAssociation,  // Symbolic_Association child of the referenced track's tier
};

// Where an element ended up: its annotation (or set group link) and times.
struct ElementResult {
  std::string id;  // ANNOTATION_ID or (set elements) REF_LINK_ID
  std::optional<int64_t> begin_ms, end_ms;  // resolved times
  int slot1 = -1, slot2 = -1;               // time slots, when aligned
};

struct TrackModel {
  std::string name;
  std::string type;
  std::string ref;
  bool is_set = false;
  bool in_file = false;
  std::vector<AnvilElementDetail> elements;
  std::vector<AttrModel> attrs;
  int main_attr = -1;  // the attribute whose value the element tier shows
  enum class State { kNew, kVisiting, kDone } state = State::kNew;
  TierShape shape = TierShape::kNone;
  int tier = -1;
  std::map<int64_t, ElementResult> results;  // by element index
};

struct Annotation {
  std::string id;
  std::string value;
  std::string cve_ref;
  int slot1 = -1, slot2 = -1;  // aligned annotations
  std::string parent_id;       // reference annotations
  int64_t sort_ms = 0;
  size_t order = 0;
};

struct Tier {
  std::string id;
  std::string type_id;  // LINGUISTIC_TYPE_ID
  std::string parent;   // PARENT_REF, "" for independent tiers
  bool aligned = true;
  std::vector<Annotation> annotations;
};

struct LingType {
  std::string id;
  std::string constraint;  // "" for independent tiers
  bool time_alignable = true;
  std::string cv_id;
};

struct Vocabulary {
  std::string id;
  std::string description;
  std::vector<std::string> labels;
};

struct CrossLink {
  std::string id, ref1, ref2, ref_type;
};
struct GroupLink {
  std::string id, name, value;
  std::vector<std::string> refs;
};
struct LinkSet {
  std::string id, name;
  std::vector<CrossLink> cross;
  std::vector<GroupLink> groups;
};

// Hands out names not used before: the wanted one, else "wanted (2)", ...
class NameAllocator {
 public:
  std::string Take(const std::string& wanted) {
    std::string name = wanted;
    for (int n = 2; !used_.insert(name).second; ++n) {
      name = wanted + " (" + std::to_string(n) + ")";
    }
    return name;
  }

 private:
  std::set<std::string> used_;
};

bool IsBuiltinValueType(std::string_view t) {
  return t.empty() || t == "String" || t == "Boolean" || t == "Float" ||
         StartsWith(t, "Number") || StartsWith(t, "MultiLink") ||
         StartsWith(t, "ReciprocalLink") || t == kTimestampedPoseValueType;
}

std::string LinkType(std::string_view valuetype) {
  if (StartsWith(valuetype, "MultiLink")) return "MultiLink";
  if (StartsWith(valuetype, "ReciprocalLink")) return "ReciprocalLink";
  return "";
}

class EafBuilder {
 public:
  EafBuilder(const AnvilAnnotation& doc, const AnvilSpec* spec,
             const EafExportOptions& options)
      : doc_(doc), spec_(spec), options_(options) {}

  Result<EafExport> Build();

 private:
  void Warn(const TrackModel& t, std::string message) {
    warnings_.Add("track " + Quoted(t.name),
                  (t.is_set ? "set " : "track ") + Quoted(t.name) + ": " +
                      std::move(message));
  }

  void ReadModel();
  void ModelAttributes(TrackModel& t, const AnvilTrackSpec* ts);
  TrackModel* Find(const std::string& name) {
    auto it = by_name_.find(name);
    return it == by_name_.end() ? nullptr : &tracks_[it->second];
  }
  void Process(TrackModel& t);
  void ProcessAligned(TrackModel& t);
  void ProcessSpan(TrackModel& t, TrackModel& r);
  void ProcessSingleton(TrackModel& t, TrackModel& r);
  void ProcessSubdivision(TrackModel& t, TrackModel& r, bool as_child);
  void AddAttributeTiers(TrackModel& t);
  void AddPoseTier(TrackModel& t, const AttrModel& a);
  void BuildLinks();

  int NewSlot(int64_t ms) {
    slot_ms_.push_back(ms);
    return static_cast<int>(slot_ms_.size() - 1);
  }
  std::string NewAnnotationId() {
    return "a" + std::to_string(++annotation_count_);
  }
  std::string TypeFor(const std::string& role, const char* constraint,
                      bool time_alignable, const std::string& cv_id);
  int NewTier(const std::string& wanted, const std::string& type_id,
              const std::string& parent, bool aligned);
  std::string ValueOf(const AnvilElementDetail& e, const AttrModel* a) const;
  std::string CveRef(const AttrModel* a, const std::string& value) const;
  // Adds an aligned annotation for element `e` of `t` on t's tier.
  void AddAligned(TrackModel& t, const AnvilElementDetail& e, int64_t begin_ms,
                  int64_t end_ms, int slot1, int slot2);
  const AttrModel* MainAttr(const TrackModel& t) const {
    return t.main_attr < 0 ? nullptr
                           : &t.attrs[static_cast<size_t>(t.main_attr)];
  }
  std::string Emit();

  const AnvilAnnotation& doc_;
  const AnvilSpec* spec_;
  const EafExportOptions& options_;
  Warnings warnings_;

  std::vector<TrackModel> tracks_;
  std::map<std::string, size_t> by_name_;
  std::vector<int64_t> slot_ms_;
  std::vector<Tier> tiers_;
  NameAllocator tier_names_;
  std::vector<LingType> types_;
  std::map<std::string, Vocabulary> vocabularies_;  // by CV_ID
  std::vector<std::string> vocabulary_order_;
  std::vector<LinkSet> link_sets_;
  size_t annotation_count_ = 0;
  size_t link_count_ = 0;
};

void EafBuilder::ReadModel() {
  if (spec_ == nullptr) {
    warnings_.Add("spec",
                  "no specification: track types come from the annotation, "
                  "attribute kinds from their content, and there are no "
                  "controlled vocabularies");
  }
  for (const AnvilTrackInfo& info : doc_.Tracks()) {
    if (by_name_.count(info.name) != 0) {
      warnings_.Add("track " + Quoted(info.name),
                    "track " + Quoted(info.name) +
                        " appears twice in the annotation; only the first "
                        "is exported");
      continue;
    }
    TrackModel t;
    t.name = info.name;
    t.type = info.type;
    t.is_set = info.type == "set";
    t.in_file = true;
    t.ref = doc_.TrackRef(info.name);
    Result<std::vector<AnvilElementDetail>> details =
        doc_.ElementDetails(info.name);
    if (details) t.elements = std::move(*details);
    by_name_[t.name] = tracks_.size();
    tracks_.push_back(std::move(t));
  }
  if (spec_ != nullptr) {
    // Tracks of the scheme that hold nothing yet become empty tiers, so that
    // the ELAN document offers the whole coding scheme.
    for (const AnvilTrackSpec& ts : spec_->tracks()) {
      if (by_name_.count(ts.name) != 0) continue;
      if (ts.type != "primary" && ts.type != "primarypoint" &&
          ts.type != "span" && ts.type != "singleton" &&
          ts.type != "subdivision") {
        continue;  // sets, waveforms, ...: nothing to annotate on
      }
      TrackModel t;
      t.name = ts.name;
      t.type = ts.type;
      by_name_[t.name] = tracks_.size();
      tracks_.push_back(std::move(t));
    }
  }
  for (TrackModel& t : tracks_) {
    const AnvilTrackSpec* ts = spec_ ? spec_->FindTrack(t.name) : nullptr;
    if (ts != nullptr) {
      if (t.type.empty()) t.type = ts->type;
      if (ts->type != t.type) {
        Warn(t, "the spec declares type " + Quoted(ts->type) +
                    ", the annotation says " + Quoted(t.type) +
                    "; exported as " + Quoted(t.type));
      }
      if (t.ref.empty()) {
        t.ref = ts->ref;
      } else if (!ts->ref.empty() && ts->ref != t.ref) {
        Warn(t, "the spec refers to " + Quoted(ts->ref) +
                    ", the annotation to " + Quoted(t.ref) + "; using " +
                    Quoted(t.ref));
      }
    } else if (spec_ != nullptr) {
      Warn(t, "not declared in the specification; its attributes are "
              "inferred from their content");
    }
    ModelAttributes(t, ts);
  }
}

void EafBuilder::ModelAttributes(TrackModel& t, const AnvilTrackSpec* ts) {
  if (ts != nullptr) {
    for (const AnvilAttributeSpec& as : ts->attributes) {
      AttrModel a;
      a.name = as.name;
      a.valuetype = as.valuetype;
      a.values = as.values;
      a.declared = true;
      if (as.valuetype == kTimestampedPoseValueType) {
        a.kind = AttrKind::kPose;
      } else if (!LinkType(as.valuetype).empty()) {
        a.kind = AttrKind::kLink;
      }
      t.attrs.push_back(std::move(a));
    }
  }
  // Attributes the spec does not declare, in order of first appearance,
  // of the kind their first value shows.
  for (const AnvilElementDetail& e : t.elements) {
    for (const AnvilAttributeValue& v : e.attributes) {
      const bool known =
          std::any_of(t.attrs.begin(), t.attrs.end(),
                      [&](const AttrModel& a) { return a.name == v.name; });
      if (known) continue;
      AttrModel a;
      a.name = v.name;
      if (!v.links.empty()) {
        a.kind = AttrKind::kLink;
      } else if (v.has_other_elements) {
        a.kind = AttrKind::kPose;
      }
      if (spec_ != nullptr && ts != nullptr) {
        Warn(t, "attribute " + Quoted(v.name) +
                    " is not declared in the spec; inferred from its content");
      }
      t.attrs.push_back(std::move(a));
    }
  }
  for (const AttrModel& a : t.attrs) {
    if (a.kind != AttrKind::kText) continue;
    const bool structured = std::any_of(
        t.elements.begin(), t.elements.end(), [&](const AnvilElementDetail& e) {
          return std::any_of(e.attributes.begin(), e.attributes.end(),
                             [&](const AnvilAttributeValue& v) {
                               return v.name == a.name && v.has_other_elements;
                             });
        });
    if (structured) {
      Warn(t, "attribute " + Quoted(a.name) + " (" +
                  (a.valuetype.empty() ? std::string("undeclared")
                                       : a.valuetype) +
                  ") holds elements that EAF export does not model; only "
                  "its text is exported");
    }
  }
  for (size_t i = 0; i < t.attrs.size(); ++i) {
    AttrModel& a = t.attrs[i];
    if (a.kind == AttrKind::kText && t.main_attr < 0) {
      t.main_attr = static_cast<int>(i);
    }
    if (a.kind != AttrKind::kText || a.values.empty()) continue;
    // A head valueset keeps its name (and is shared); an inline set is
    // named after its track and attribute.
    std::vector<std::string> labels;
    for (const std::string& label : a.values) {
      if (std::find(labels.begin(), labels.end(), label) == labels.end()) {
        labels.push_back(label);
      }
    }
    std::string id = IsBuiltinValueType(a.valuetype) ? t.name + "." + a.name
                                                     : a.valuetype;
    auto it = vocabularies_.find(id);
    if (it != vocabularies_.end() && it->second.labels != labels) {
      id = t.name + "." + a.name;
      for (int n = 2; vocabularies_.count(id) != 0 &&
                      vocabularies_[id].labels != labels;
           ++n) {
        id = t.name + "." + a.name + " (" + std::to_string(n) + ")";
      }
      it = vocabularies_.find(id);
    }
    if (it == vocabularies_.end()) {
      Vocabulary v;
      v.id = id;
      v.description = IsBuiltinValueType(a.valuetype)
                          ? "ANVIL values of " + t.name + "." + a.name
                          : "ANVIL valueset " + a.valuetype;
      v.labels = std::move(labels);
      vocabularies_[id] = std::move(v);
      vocabulary_order_.push_back(id);
    }
    a.cv_id = id;
  }
}

std::string EafBuilder::TypeFor(const std::string& role,
                                const char* constraint, bool time_alignable,
                                const std::string& cv_id) {
  const std::string id = cv_id.empty() ? role : role + " (" + cv_id + ")";
  for (const LingType& t : types_) {
    if (t.id == id) return id;
  }
  types_.push_back(LingType{id, constraint, time_alignable, cv_id});
  return id;
}

int EafBuilder::NewTier(const std::string& wanted, const std::string& type_id,
                        const std::string& parent, bool aligned) {
  Tier tier;
  tier.id = tier_names_.Take(wanted);
  tier.type_id = type_id;
  tier.parent = parent;
  tier.aligned = aligned;
  tiers_.push_back(std::move(tier));
  return static_cast<int>(tiers_.size() - 1);
}

std::string EafBuilder::ValueOf(const AnvilElementDetail& e,
                                const AttrModel* a) const {
  if (a == nullptr) return "";
  for (const AnvilAttributeValue& v : e.attributes) {
    if (v.name == a->name) return v.text;
  }
  return "";
}

std::string EafBuilder::CveRef(const AttrModel* a,
                               const std::string& value) const {
  if (a == nullptr || a->cv_id.empty()) return "";
  const Vocabulary& v = vocabularies_.at(a->cv_id);
  const auto it = std::find(v.labels.begin(), v.labels.end(), value);
  if (it == v.labels.end()) return "";
  return "cveid" + std::to_string(it - v.labels.begin());
}

void EafBuilder::AddAligned(TrackModel& t, const AnvilElementDetail& e,
                            int64_t begin_ms, int64_t end_ms, int slot1,
                            int slot2) {
  Annotation ann;
  ann.id = NewAnnotationId();
  ann.value = ValueOf(e, MainAttr(t));
  ann.cve_ref = CveRef(MainAttr(t), ann.value);
  ann.slot1 = slot1 >= 0 ? slot1 : NewSlot(begin_ms);
  ann.slot2 = slot2 >= 0 ? slot2 : NewSlot(end_ms);
  ann.sort_ms = begin_ms;
  Tier& tier = tiers_[static_cast<size_t>(t.tier)];
  ann.order = tier.annotations.size();
  t.results[e.info.index] =
      ElementResult{ann.id, begin_ms, end_ms, ann.slot1, ann.slot2};
  tier.annotations.push_back(std::move(ann));
}

void EafBuilder::Process(TrackModel& t) {
  if (t.state == TrackModel::State::kDone) return;
  if (t.state == TrackModel::State::kVisiting) {
    Warn(t, "its references form a cycle; it is exported without them");
    return;
  }
  t.state = TrackModel::State::kVisiting;
  // Duplicate indices: the first element keeps the index.
  std::set<int64_t> seen;
  std::vector<AnvilElementDetail> unique;
  for (AnvilElementDetail& e : t.elements) {
    if (!seen.insert(e.info.index).second) {
      Warn(t, "element index " + std::to_string(e.info.index) +
                  " is used twice; the second element is left out");
      continue;
    }
    unique.push_back(std::move(e));
  }
  t.elements = std::move(unique);

  const bool needs_ref =
      t.type == "span" || t.type == "singleton" || t.type == "subdivision";
  TrackModel* r = nullptr;
  if (needs_ref) {
    r = t.ref.empty() ? nullptr : Find(t.ref);
    if (r == nullptr) {
      Warn(t, t.type + " track " +
                  (t.ref.empty() ? std::string("names no referenced track")
                                 : "refers to the unknown track " +
                                       Quoted(t.ref)) +
                  "; not exported");
    } else if (r == &t) {
      Warn(t, "refers to itself; not exported");
      r = nullptr;
    } else {
      Process(*r);
      if (r->state != TrackModel::State::kDone) {
        r = nullptr;  // a cycle, reported by the inner call
      } else if (r->shape == TierShape::kNone) {
        Warn(t, "its referenced track " + Quoted(t.ref) +
                    " has no tier; not exported");
        r = nullptr;
      }
    }
  }
  if (t.is_set) {
    // Sets have no times: their elements become group links (BuildLinks).
  } else if (t.type == "primary" || t.type == "primarypoint") {
    ProcessAligned(t);
  } else if (needs_ref) {
    if (r != nullptr) {
      if (t.type == "span") {
        ProcessSpan(t, *r);
      } else if (t.type == "singleton") {
        ProcessSingleton(t, *r);
      } else {
        // A Time_Subdivision needs a time-aligned parent; below a
        // Symbolic_Association the times are resolved instead.
        const bool as_child = r->shape != TierShape::kAssociation;
        if (!as_child) {
          Warn(t, "subdivides the singleton track " + Quoted(r->name) +
                  ", which ELAN cannot subdivide in time; exported as an "
                  "independent tier with the resolved times");
        }
        ProcessSubdivision(t, *r, as_child);
      }
    }
  } else {
    const bool timed = std::any_of(
        t.elements.begin(), t.elements.end(), [](const AnvilElementDetail& e) {
          return e.info.start_s.has_value() && e.info.end_s.has_value();
        });
    if (timed || t.elements.empty()) {
      if (!t.elements.empty()) {
        Warn(t, "unknown track type " + Quoted(t.type) +
                    "; its start/end elements are exported as primary ones");
      }
      if (timed) ProcessAligned(t);
    } else {
      Warn(t, "unknown track type " + Quoted(t.type) + "; not exported");
    }
  }
  if (t.tier >= 0) {
    AddAttributeTiers(t);
    for (const AttrModel& a : t.attrs) {
      if (a.kind == AttrKind::kPose) AddPoseTier(t, a);
    }
  }
  t.state = TrackModel::State::kDone;
}

void EafBuilder::ProcessAligned(TrackModel& t) {
  const bool point = t.type == "primarypoint";
  const AttrModel* main = MainAttr(t);
  const std::string cv = main ? main->cv_id : "";
  t.tier = NewTier(t.name, TypeFor(point ? "primarypoint" : "primary", "",
                                   true, cv),
                   "", true);
  t.shape = TierShape::kAligned;
  size_t widened = 0;
  for (const AnvilElementDetail& e : t.elements) {
    const std::string what = "element " + std::to_string(e.info.index);
    std::optional<int64_t> begin, end;
    if (point) {
      if (!e.info.time_s) {
        Warn(t, what + " has no time; left out");
        continue;
      }
      begin = Ms(*e.info.time_s);
      if (begin) end = *begin + 1;
    } else {
      if (!e.info.start_s || !e.info.end_s) {
        Warn(t, what + " lacks a start or an end time; left out");
        continue;
      }
      begin = Ms(*e.info.start_s);
      end = Ms(*e.info.end_s);
    }
    if (!begin || !end) {
      Warn(t, what + " lies outside 0 .. 2^32 ms; left out");
      continue;
    }
    if (*end <= *begin) {
      if (*end < *begin) {
        Warn(t, what + " ends before it starts; left out");
        continue;
      }
      *end = *begin + 1;  // ELAN needs a duration
      ++widened;
    }
    AddAligned(t, e, *begin, *end, -1, -1);
  }
  if (widened != 0) {
    Warn(t, std::to_string(widened) +
                " element(s) shorter than 1 ms were widened to 1 ms");
  }
}

void EafBuilder::ProcessSpan(TrackModel& t, TrackModel& r) {
  const AttrModel* main = MainAttr(t);
  t.tier = NewTier(t.name, TypeFor("span", "", true, main ? main->cv_id : ""),
                   "", true);
  t.shape = TierShape::kAligned;
  for (const AnvilElementDetail& e : t.elements) {
    const std::string what = "element " + std::to_string(e.info.index);
    if (!e.start_index || !e.end_index) {
      Warn(t, what + " does not name its first and last spanned element; "
                     "left out");
      continue;
    }
    const auto first = r.results.find(*e.start_index);
    const auto last = r.results.find(*e.end_index);
    if (first == r.results.end() || last == r.results.end() ||
        !first->second.begin_ms || !last->second.end_ms) {
      Warn(t, what + " spans elements " + std::to_string(*e.start_index) +
                  ".." + std::to_string(*e.end_index) + " of " +
                  Quoted(r.name) + ", which have no times there; left out");
      continue;
    }
    const int64_t begin = *first->second.begin_ms;
    const int64_t end = *last->second.end_ms;
    if (end <= begin) {
      Warn(t, what + " spans backwards (" + std::to_string(begin) + " .. " +
                  std::to_string(end) + " ms); left out");
      continue;
    }
    AddAligned(t, e, begin, end, -1, -1);
  }
}

void EafBuilder::ProcessSingleton(TrackModel& t, TrackModel& r) {
  const AttrModel* main = MainAttr(t);
  t.tier = NewTier(t.name,
                   TypeFor("singleton", kSymbolicAssociation, false,
                           main ? main->cv_id : ""),
                   tiers_[static_cast<size_t>(r.tier)].id, false);
  t.shape = TierShape::kAssociation;
  std::set<int64_t> used;
  for (const AnvilElementDetail& e : t.elements) {
    const std::string what = "element " + std::to_string(e.info.index);
    if (!e.ref_index) {
      Warn(t, what + " names no element of " + Quoted(r.name) + "; left out");
      continue;
    }
    const auto parent = r.results.find(*e.ref_index);
    if (parent == r.results.end()) {
      Warn(t, what + " refers to element " + std::to_string(*e.ref_index) +
                  " of " + Quoted(r.name) + ", which is not exported; left out");
      continue;
    }
    if (!used.insert(*e.ref_index).second) {
      Warn(t, what + " refers to element " + std::to_string(*e.ref_index) +
                  " of " + Quoted(r.name) +
                  " like an earlier element (a Symbolic_Association is "
                  "one to one); left out");
      continue;
    }
    Annotation ann;
    ann.id = NewAnnotationId();
    ann.value = ValueOf(e, main);
    ann.cve_ref = CveRef(main, ann.value);
    ann.parent_id = parent->second.id;
    ann.sort_ms = parent->second.begin_ms.value_or(0);
    Tier& tier = tiers_[static_cast<size_t>(t.tier)];
    ann.order = tier.annotations.size();
    t.results[e.info.index] = ElementResult{ann.id, parent->second.begin_ms,
                                            parent->second.end_ms, -1, -1};
    tier.annotations.push_back(std::move(ann));
  }
}

void EafBuilder::ProcessSubdivision(TrackModel& t, TrackModel& r,
                                    bool as_child) {
  const AttrModel* main = MainAttr(t);
  const std::string cv = main ? main->cv_id : "";
  if (as_child) {
    t.tier = NewTier(t.name, TypeFor("subdivision", kTimeSubdivision, true, cv),
                     tiers_[static_cast<size_t>(r.tier)].id, true);
    t.shape = TierShape::kSubdivision;
  } else {
    t.tier =
        NewTier(t.name, TypeFor("resolved subdivision", "", true, cv), "", true);
    t.shape = TierShape::kAligned;
  }
  // The elements of each <el-group>, in document order.
  std::vector<int64_t> group_order;
  std::map<int64_t, std::vector<const AnvilElementDetail*>> groups;
  for (const AnvilElementDetail& e : t.elements) {
    if (!e.group_ref) {
      Warn(t, "element " + std::to_string(e.info.index) +
                  " is not inside an <el-group ref=...>; left out");
      continue;
    }
    auto& g = groups[*e.group_ref];
    if (g.empty()) group_order.push_back(*e.group_ref);
    g.push_back(&e);
  }
  for (const int64_t ref : group_order) {
    const std::vector<const AnvilElementDetail*>& g = groups[ref];
    const std::string what = "the group of element " + std::to_string(ref) +
                             " of " + Quoted(r.name);
    const auto parent = r.results.find(ref);
    if (parent == r.results.end() || !parent->second.begin_ms ||
        !parent->second.end_ms) {
      Warn(t, what + " subdivides an element that is not exported; left out");
      continue;
    }
    const ElementResult& p = parent->second;
    // Boundaries: the parent's start, each later element's start, the
    // parent's end. They must increase strictly (whole milliseconds).
    std::vector<int64_t> bounds{*p.begin_ms};
    std::string problem;
    for (size_t i = 1; i < g.size() && problem.empty(); ++i) {
      const std::optional<double> start = g[i]->info.start_s;
      const std::optional<int64_t> ms = start ? Ms(*start) : std::nullopt;
      if (!ms) {
        problem = "element " + std::to_string(g[i]->info.index) +
                  " has no usable start";
      } else if (*ms <= bounds.back() || *ms >= *p.end_ms) {
        problem = "element " + std::to_string(g[i]->info.index) +
                  " starts at " + std::to_string(*ms) +
                  " ms, outside the rest of its parent (" +
                  std::to_string(bounds.back()) + " .. " +
                  std::to_string(*p.end_ms) + " ms)";
      } else {
        bounds.push_back(*ms);
      }
    }
    if (problem.empty() && *p.end_ms <= bounds.back()) {
      problem = "the parent element is too short to subdivide";
    }
    if (!problem.empty()) {
      Warn(t, what + " cannot be a time subdivision (" + problem +
                  "); left out");
      continue;
    }
    bounds.push_back(*p.end_ms);
    // Children share the parent's outer slots and each other's inner ones.
    int prev_slot = as_child ? p.slot1 : -1;
    for (size_t i = 0; i < g.size(); ++i) {
      const bool last = i + 1 == g.size();
      const int slot2 = last && as_child ? p.slot2 : NewSlot(bounds[i + 1]);
      AddAligned(t, *g[i], bounds[i], bounds[i + 1], prev_slot, slot2);
      prev_slot = slot2;
    }
  }
}

void EafBuilder::AddAttributeTiers(TrackModel& t) {
  const Tier& element_tier = tiers_[static_cast<size_t>(t.tier)];
  const std::string parent_id = element_tier.id;
  for (size_t i = 0; i < t.attrs.size(); ++i) {
    const AttrModel& a = t.attrs[i];
    if (a.kind != AttrKind::kText || static_cast<int>(i) == t.main_attr) {
      continue;
    }
    const int tier =
        NewTier(t.name + "." + a.name,
                TypeFor("attribute", kSymbolicAssociation, false, a.cv_id),
                parent_id, false);
    for (const AnvilElementDetail& e : t.elements) {
      const auto result = t.results.find(e.info.index);
      if (result == t.results.end()) continue;
      for (const AnvilAttributeValue& v : e.attributes) {
        if (v.name != a.name) continue;
        Annotation ann;
        ann.id = NewAnnotationId();
        ann.value = v.text;
        ann.cve_ref = CveRef(&a, v.text);
        ann.parent_id = result->second.id;
        ann.sort_ms = result->second.begin_ms.value_or(0);
        Tier& tr = tiers_[static_cast<size_t>(tier)];
        ann.order = tr.annotations.size();
        tr.annotations.push_back(std::move(ann));
        break;
      }
    }
  }
}

void EafBuilder::AddPoseTier(TrackModel& t, const AttrModel& a) {
  bool any = false;
  for (const AnvilElementDetail& e : t.elements) {
    for (const AnvilAttributeValue& v : e.attributes) {
      any = any || v.name == a.name;
    }
  }
  if (!any && !a.declared) return;
  if (options_.skeleton == nullptr) {
    if (any) {
      Warn(t, "attribute " + Quoted(a.name) +
                  " holds key poses, but no skeleton was given; left out");
    }
    return;
  }
  const Skeleton& skeleton = *options_.skeleton;
  const int tier = NewTier(t.name + "." + a.name,
                           TypeFor("pose", "", true, ""), "", true);
  std::set<int64_t> seen_ms;  // to spot overlapping keys
  size_t collisions = 0;
  for (const AnvilElementDetail& e : t.elements) {
    const bool has = std::any_of(
        e.attributes.begin(), e.attributes.end(),
        [&](const AnvilAttributeValue& v) { return v.name == a.name; });
    if (!has) continue;
    Result<KeyPoseTrack> keys =
        doc_.ReadKeyPoses(skeleton, t.name, e.info.index, a.name);
    const auto exported = t.results.find(e.info.index);
    const std::string element_id = exported != t.results.end() ? exported->second.id : "";
    if (!keys) {
      Warn(t, "the key poses of element " + std::to_string(e.info.index) +
                  " are left out: " + keys.error().ToString());
      continue;
    }
    for (const KeyPose& key : keys->keys()) {
      const std::optional<int64_t> ms = Ms(key.time_s);
      if (!ms) {
        Warn(t, "a key pose of element " + std::to_string(e.info.index) +
                    " at " + FormatDouble(key.time_s) +
                    " s lies outside 0 .. 2^32 ms; left out");
        continue;
      }
      if (!seen_ms.insert(*ms).second) ++collisions;
      Annotation ann;
      ann.id = NewAnnotationId();
      ann.value = PoseJson(skeleton, key, element_id);
      ann.slot1 = NewSlot(*ms);
      ann.slot2 = NewSlot(*ms + 1);
      ann.sort_ms = *ms;
      Tier& tr = tiers_[static_cast<size_t>(tier)];
      ann.order = tr.annotations.size();
      tr.annotations.push_back(std::move(ann));
    }
  }
  if (collisions != 0) {
    Warn(t, std::to_string(collisions) + " key pose(s) of attribute " +
                Quoted(a.name) +
                " fall on the same millisecond as another and overlap it");
  }
}

void EafBuilder::BuildLinks() {
  // A set element is exported as a GROUP_REF_LINK of everything it links to
  // and everything that links to it; one with none of those cannot be
  // expressed in EAF. Relations between set elements count once both ends
  // exist, so find the elements with a relation to an annotation or to
  // another kept set element (a fixed point: drop until nothing changes).
  using Key = std::pair<std::string, int64_t>;
  std::map<Key, std::vector<Key>> related;  // set element -> related elements
  auto is_set = [&](const std::string& track) {
    const TrackModel* m = Find(track);
    return m != nullptr && m->is_set;
  };
  for (const TrackModel& t : tracks_) {
    for (const AnvilElementDetail& e : t.elements) {
      for (const AnvilAttributeValue& v : e.attributes) {
        for (const AnvilValueLink& l : v.links) {
          if (t.is_set) related[{t.name, e.info.index}].push_back(
              {l.track, l.index});
          if (is_set(l.track)) {
            related[{l.track, l.index}].push_back({t.name, e.info.index});
          }
        }
      }
    }
  }
  std::map<Key, bool> kept;
  for (const TrackModel& t : tracks_) {
    if (!t.is_set) continue;
    for (const AnvilElementDetail& e : t.elements) {
      kept[{t.name, e.info.index}] = true;
    }
  }
  auto exists = [&](const Key& k) {
    if (const auto it = kept.find(k); it != kept.end()) return it->second;
    const TrackModel* m = Find(k.first);
    return m != nullptr && !m->is_set && m->results.count(k.second) != 0;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (auto& entry : kept) {
      if (!entry.second) continue;
      const Key& self = entry.first;
      const auto it = related.find(self);
      const bool any = it != related.end() &&
                       std::any_of(it->second.begin(), it->second.end(),
                                   [&](const Key& o) {
                                     return o != self && exists(o);
                                   });
      if (!any) {
        entry.second = false;
        changed = true;
      }
    }
  }
  auto new_link_set = [](const std::string& name) {
    LinkSet s;
    s.name = name;
    return s;
  };
  auto keep_link_set = [this](LinkSet s) {
    s.id = "rls" + std::to_string(link_sets_.size() + 1);
    link_sets_.push_back(std::move(s));
  };
  // Group ids first: cross links may point at them.
  for (TrackModel& t : tracks_) {
    if (!t.is_set) continue;
    for (const AnvilElementDetail& e : t.elements) {
      if (kept[{t.name, e.info.index}]) {
        t.results[e.info.index].id = "rl" + std::to_string(++link_count_);
      } else {
        Warn(t, "element " + std::to_string(e.info.index) +
                    " is linked to nothing and links to nothing that is "
                    "exported; EAF has no untimed annotation for it, so it "
                    "is left out");
      }
    }
  }
  // Set elements have a result only when kept (their group link id).
  auto id_of = [&](const Key& k) -> std::string {
    const TrackModel* m = Find(k.first);
    if (m == nullptr) return "";
    const auto it = m->results.find(k.second);
    return it == m->results.end() ? "" : it->second.id;
  };
  for (TrackModel& t : tracks_) {
    if (t.is_set) {
      LinkSet s = new_link_set(t.name);
      const AttrModel* main = MainAttr(t);
      std::set<std::string> dropped_attrs;
      for (const AnvilElementDetail& e : t.elements) {
        const Key k{t.name, e.info.index};
        if (!kept[k]) continue;
        GroupLink g;
        g.id = id_of(k);
        g.name = t.name + "[" + std::to_string(e.info.index) + "]";
        g.value = ValueOf(e, main);
        for (const Key& o : related[k]) {
          const std::string id = o == k ? "" : id_of(o);
          if (!id.empty() &&
              std::find(g.refs.begin(), g.refs.end(), id) == g.refs.end()) {
            g.refs.push_back(id);
          }
        }
        for (const AttrModel& a : t.attrs) {
          if (a.kind == AttrKind::kText && &a != main &&
              !ValueOf(e, &a).empty()) {
            dropped_attrs.insert(a.name);
          }
        }
        s.groups.push_back(std::move(g));
      }
      for (const std::string& a : dropped_attrs) {
        Warn(t, "attribute " + Quoted(a) +
                    " is not exported (a group link holds one value)");
      }
      if (!s.groups.empty()) keep_link_set(std::move(s));
    }
    // Every value-link becomes one CROSS_REF_LINK in the link set of its
    // track attribute.
    for (const AttrModel& a : t.attrs) {
      LinkSet s = new_link_set(t.name + "." + a.name);
      size_t unresolved = 0;
      for (const AnvilElementDetail& e : t.elements) {
        const std::string source = id_of({t.name, e.info.index});
        for (const AnvilAttributeValue& v : e.attributes) {
          if (v.name != a.name) continue;
          for (const AnvilValueLink& l : v.links) {
            const std::string target = id_of({l.track, l.index});
            if (source.empty() || target.empty()) {
              ++unresolved;
              continue;
            }
            s.cross.push_back(CrossLink{"rl" + std::to_string(++link_count_),
                                        source, target,
                                        LinkType(a.valuetype)});
          }
        }
      }
      if (unresolved != 0) {
        Warn(t, std::to_string(unresolved) + " link(s) of attribute " +
                    Quoted(a.name) +
                    " join elements that are not exported; left out");
      }
      if (!s.cross.empty()) keep_link_set(std::move(s));
    }
  }
}

// `eaf_dir`, when known with `dir`, is where the EAF goes: ELAN resolves
// RELATIVE_MEDIA_URL against the EAF file, so the relative URL leads from
// there to the video.
std::string MediaUrl(const std::string& src, const std::string& dir, const std::string& eaf_dir,
                     std::string* relative) {
  relative->clear();
  if (src.find("://") != std::string::npos || StartsWith(src, "file:")) {
    return src;
  }
  std::string path = src;
  std::replace(path.begin(), path.end(), '\\', '/');
  const bool windows_absolute =
      path.size() >= 3 && path[1] == ':' && path[2] == '/' &&
      ((path[0] >= 'a' && path[0] <= 'z') || (path[0] >= 'A' && path[0] <= 'Z'));
  if (windows_absolute) return "file:///" + UriEncodePath(path);
  if (!path.empty() && path[0] == '/') return "file://" + UriEncodePath(path);
  *relative = "./" + UriEncodePath(path);
  if (!dir.empty() && !eaf_dir.empty()) {
    const std::filesystem::path from_eaf =
        (std::filesystem::path(dir) / path).lexically_normal().lexically_relative(
            std::filesystem::path(eaf_dir).lexically_normal());
    if (!from_eaf.empty()) {
      const std::string r = from_eaf.generic_string();
      *relative = (StartsWith(r, "../") ? "" : "./") + UriEncodePath(r);
    }
  }
  if (dir.empty()) return UriEncodePath(path);
  std::string base = dir;
  std::replace(base.begin(), base.end(), '\\', '/');
  if (base.back() != '/') base += '/';
  if (base[0] != '/') base.insert(base.begin(), '/');
  return "file://" + UriEncodePath(base + path);
}

struct StringWriter : pugi::xml_writer {
  std::string out;
  void write(const void* data, size_t size) override {
    out.append(static_cast<const char*>(data), size);
  }
};

std::string EafBuilder::Emit() {
  pugi::xml_document xml;
  pugi::xml_node decl = xml.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  pugi::xml_node root = xml.append_child("ANNOTATION_DOCUMENT");
  const std::string author = options_.author.empty() ? doc_.HeadInfo("coder") : options_.author;
  root.append_attribute("AUTHOR") = author.c_str();
  root.append_attribute("DATE") = FormatUtc(options_.date).c_str();
  root.append_attribute("FORMAT") = "3.0";
  root.append_attribute("VERSION") = "3.0";
  root.append_attribute("xmlns:xsi") =
      "http://www.w3.org/2001/XMLSchema-instance";
  root.append_attribute("xsi:noNamespaceSchemaLocation") =
      "http://www.mpi.nl/tools/elan/EAFv3.0.xsd";

  pugi::xml_node header = root.append_child("HEADER");
  header.append_attribute("MEDIA_FILE") = "";
  header.append_attribute("TIME_UNITS") = "milliseconds";
  const std::string video = doc_.master_video_src();
  if (!video.empty()) {
    std::string relative;
    const std::string url =
        MediaUrl(video, options_.annotation_dir, options_.eaf_dir, &relative);
    pugi::xml_node media = header.append_child("MEDIA_DESCRIPTOR");
    media.append_attribute("MEDIA_URL") = url.c_str();
    media.append_attribute("MIME_TYPE") = MimeType(video).c_str();
    if (!relative.empty()) {
      media.append_attribute("RELATIVE_MEDIA_URL") = relative.c_str();
    }
  }
  pugi::xml_node last_id = header.append_child("PROPERTY");
  last_id.append_attribute("NAME") = "lastUsedAnnotationId";
  last_id.text() = std::to_string(annotation_count_).c_str();

  // Time slots in time order (ties in creation order), numbered ts1, ts2, ...
  std::vector<size_t> by_time(slot_ms_.size());
  for (size_t i = 0; i < by_time.size(); ++i) by_time[i] = i;
  std::stable_sort(by_time.begin(), by_time.end(), [&](size_t a, size_t b) {
    return slot_ms_[a] < slot_ms_[b];
  });
  std::vector<std::string> slot_ids(slot_ms_.size());
  pugi::xml_node order = root.append_child("TIME_ORDER");
  for (size_t k = 0; k < by_time.size(); ++k) {
    const size_t i = by_time[k];
    slot_ids[i] = "ts" + std::to_string(k + 1);
    pugi::xml_node slot = order.append_child("TIME_SLOT");
    slot.append_attribute("TIME_SLOT_ID") = slot_ids[i].c_str();
    slot.append_attribute("TIME_VALUE") = std::to_string(slot_ms_[i]).c_str();
  }

  for (Tier& tier : tiers_) {
    pugi::xml_node node = root.append_child("TIER");
    node.append_attribute("LINGUISTIC_TYPE_REF") = tier.type_id.c_str();
    if (!tier.parent.empty()) {
      node.append_attribute("PARENT_REF") = tier.parent.c_str();
    }
    node.append_attribute("TIER_ID") = tier.id.c_str();
    std::stable_sort(tier.annotations.begin(), tier.annotations.end(),
                     [](const Annotation& a, const Annotation& b) {
                       return a.sort_ms != b.sort_ms ? a.sort_ms < b.sort_ms
                                                     : a.order < b.order;
                     });
    for (const Annotation& ann : tier.annotations) {
      pugi::xml_node a = node.append_child("ANNOTATION");
      pugi::xml_node inner;
      if (tier.aligned) {
        inner = a.append_child("ALIGNABLE_ANNOTATION");
        inner.append_attribute("ANNOTATION_ID") = ann.id.c_str();
        if (!ann.cve_ref.empty()) {
          inner.append_attribute("CVE_REF") = ann.cve_ref.c_str();
        }
        inner.append_attribute("TIME_SLOT_REF1") =
            slot_ids[static_cast<size_t>(ann.slot1)].c_str();
        inner.append_attribute("TIME_SLOT_REF2") =
            slot_ids[static_cast<size_t>(ann.slot2)].c_str();
      } else {
        inner = a.append_child("REF_ANNOTATION");
        inner.append_attribute("ANNOTATION_ID") = ann.id.c_str();
        if (!ann.cve_ref.empty()) {
          inner.append_attribute("CVE_REF") = ann.cve_ref.c_str();
        }
        inner.append_attribute("ANNOTATION_REF") = ann.parent_id.c_str();
      }
      inner.append_child("ANNOTATION_VALUE").text() = ann.value.c_str();
    }
  }

  for (const LingType& t : types_) {
    pugi::xml_node node = root.append_child("LINGUISTIC_TYPE");
    if (!t.constraint.empty()) {
      node.append_attribute("CONSTRAINTS") = t.constraint.c_str();
    }
    if (!t.cv_id.empty()) {
      node.append_attribute("CONTROLLED_VOCABULARY_REF") = t.cv_id.c_str();
    }
    node.append_attribute("GRAPHIC_REFERENCES") = "false";
    node.append_attribute("LINGUISTIC_TYPE_ID") = t.id.c_str();
    node.append_attribute("TIME_ALIGNABLE") = t.time_alignable ? "true" : "false";
  }
  if (!vocabulary_order_.empty()) {
    pugi::xml_node lang = root.append_child("LANGUAGE");
    lang.append_attribute("LANG_DEF") = "http://cdb.iso.org/lg/CDB-00130975-001";
    lang.append_attribute("LANG_ID") = kLanguageId;
    lang.append_attribute("LANG_LABEL") = "undetermined (und)";
  }
  // ELAN's four stereotypes, with ELAN's descriptions.
  const std::pair<const char*, const char*> constraints[] = {
      {kTimeSubdivision,
       "Time subdivision of parent annotation's time interval, no time gaps "
       "allowed within this interval"},
      {"Symbolic_Subdivision",
       "Symbolic subdivision of a parent annotation. Annotations refering to "
       "the same parent are ordered"},
      {kSymbolicAssociation, "1-1 association with a parent annotation"},
      {"Included_In",
       "Time alignable annotations within the parent annotation's time "
       "interval, gaps are allowed"}};
  for (const auto& [stereotype, description] : constraints) {
    pugi::xml_node c = root.append_child("CONSTRAINT");
    c.append_attribute("DESCRIPTION") = description;
    c.append_attribute("STEREOTYPE") = stereotype;
  }
  for (const std::string& id : vocabulary_order_) {
    const Vocabulary& v = vocabularies_.at(id);
    pugi::xml_node cv = root.append_child("CONTROLLED_VOCABULARY");
    cv.append_attribute("CV_ID") = v.id.c_str();
    pugi::xml_node d = cv.append_child("DESCRIPTION");
    d.append_attribute("LANG_REF") = kLanguageId;
    d.text() = v.description.c_str();
    for (size_t i = 0; i < v.labels.size(); ++i) {
      pugi::xml_node e = cv.append_child("CV_ENTRY_ML");
      e.append_attribute("CVE_ID") = ("cveid" + std::to_string(i)).c_str();
      pugi::xml_node value = e.append_child("CVE_VALUE");
      value.append_attribute("LANG_REF") = kLanguageId;
      value.text() = v.labels[i].c_str();
    }
  }
  for (const LinkSet& s : link_sets_) {
    pugi::xml_node node = root.append_child("REF_LINK_SET");
    node.append_attribute("LINK_SET_ID") = s.id.c_str();
    node.append_attribute("LINK_SET_NAME") = s.name.c_str();
    for (const GroupLink& g : s.groups) {
      pugi::xml_node link = node.append_child("GROUP_REF_LINK");
      link.append_attribute("REF_LINK_ID") = g.id.c_str();
      link.append_attribute("REF_LINK_NAME") = g.name.c_str();
      std::string refs;
      for (const std::string& r : g.refs) {
        if (!refs.empty()) refs += ' ';
        refs += r;
      }
      link.append_attribute("REFS") = refs.c_str();
      link.text() = g.value.c_str();
    }
    for (const CrossLink& c : s.cross) {
      pugi::xml_node link = node.append_child("CROSS_REF_LINK");
      link.append_attribute("REF_LINK_ID") = c.id.c_str();
      link.append_attribute("REF1") = c.ref1.c_str();
      link.append_attribute("REF2") = c.ref2.c_str();
      link.append_attribute("DIRECTIONALITY") = "unidirectional";
      if (!c.ref_type.empty()) {
        link.append_attribute("REF_TYPE") = c.ref_type.c_str();
      }
    }
  }
  StringWriter writer;
  xml.save(writer, "    ", pugi::format_default, pugi::encoding_utf8);
  return std::move(writer.out);
}

Result<EafExport> EafBuilder::Build() {
  ReadModel();
  if (tracks_.empty()) {
    return Fail(ErrorCode::kInvalidArgument,
                "EAF export: the annotation has no track or set");
  }
  for (TrackModel& t : tracks_) Process(t);
  BuildLinks();
  EafExport out;
  out.text = Emit();
  out.tiers = tiers_.size();
  out.annotations = annotation_count_;
  for (const LinkSet& s : link_sets_) {
    out.ref_links += s.cross.size() + s.groups.size();
  }
  out.warnings = warnings_.Finish();
  return out;
}

}  // namespace

Result<EafExport> WriteEaf(const AnvilAnnotation& annotation,
                           const AnvilSpec* spec,
                           const EafExportOptions& options) {
  return EafBuilder(annotation, spec, options).Build();
}

Result<EafExport> SaveEaf(const std::string& path,
                          const AnvilAnnotation& annotation,
                          const AnvilSpec* spec,
                          const EafExportOptions& options) {
  Result<EafExport> out = WriteEaf(annotation, spec, options);
  if (!out) return Fail(out.error().InFile(path));
  if (Result<void> w = WriteFileAtomic(path, out->text); !w) {
    return Fail(w.error());
  }
  return out;
}

}  // namespace pb
