// Tests for core/formats/eaf_import.h: EAF documents into ANVIL annotations.
//
// Fixtures:
// - examples/gestures.anvil (with its key poses) and the synthetic
//   annotation of tests/helpers/synth_annotation.h, exported by our own
//   writer and imported again;
// - ANVIL's twoPeople.anvil with mySpec.xml, and ELAN's sppas-sample.eaf,
//   from ../shared/data (skipped with a message when absent);
// - small EAF documents written here for the warnings and errors.
// The expected elements come from the ANVIL input or from the EAF document
// as pb::ReadEaf reads it, never from the importer's output.
#include "core/formats/eaf_import.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "core/formats/eaf_writer.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/synth_annotation.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using ::testing::HasSubstr;

std::string Joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

EafExportOptions ExportOptions(const Skeleton* skeleton) {
  EafExportOptions o;
  o.skeleton = skeleton;
  o.author = "eaf_import_test";
  return o;
}

// Export `doc` with `spec`, read the EAF back, import it with `import_spec`.
struct RoundTrip {
  std::string eaf_text;
  EafDocument eaf;
  std::optional<EafImport> imported;
};

RoundTrip ExportAndImport(const AnvilAnnotation& doc, const AnvilSpec* spec,
                          const AnvilSpec* import_spec, const Skeleton& skeleton) {
  RoundTrip rt;
  Result<EafExport> out = WriteEaf(doc, spec, ExportOptions(&skeleton));
  EXPECT_TRUE(out) << out.error().ToString();
  if (!out) return rt;
  rt.eaf_text = out->text;
  Result<EafDocument> eaf = ReadEaf(out->text, "exported.eaf");
  EXPECT_TRUE(eaf) << eaf.error().ToString();
  if (!eaf) return rt;
  rt.eaf = std::move(*eaf);
  EafImportOptions options;
  options.spec = import_spec;
  options.skeleton = &skeleton;
  Result<EafImport> imported = ImportEaf(rt.eaf, options);
  EXPECT_TRUE(imported) << imported.error().ToString();
  if (imported) rt.imported.emplace(std::move(*imported));
  return rt;
}

// An element as a comparable value: its times, references and attributes
// (by name; the text and the links in order).
using AttributeValue = std::pair<std::string, std::vector<std::pair<std::string, int64_t>>>;
struct ElementValue {
  int64_t index;
  std::optional<double> start_s, end_s, time_s;
  std::optional<int64_t> ref_index, group_ref;
  std::map<std::string, AttributeValue> attributes;
  bool operator==(const ElementValue&) const = default;
};

std::ostream& operator<<(std::ostream& os, const ElementValue& e) {
  os << "el " << e.index;
  if (e.start_s) os << " start=" << *e.start_s;
  if (e.end_s) os << " end=" << *e.end_s;
  if (e.time_s) os << " time=" << *e.time_s;
  if (e.ref_index) os << " ref=" << *e.ref_index;
  if (e.group_ref) os << " group=" << *e.group_ref;
  for (const auto& [name, v] : e.attributes) {
    os << " [" << name << "=" << v.first;
    for (const auto& [t, i] : v.second) os << " ->" << t << "#" << i;
    os << "]";
  }
  return os;
}

std::vector<ElementValue> Elements(const AnvilAnnotation& doc, const std::string& track) {
  std::vector<ElementValue> out;
  Result<std::vector<AnvilElementDetail>> details = doc.ElementDetails(track);
  EXPECT_TRUE(details) << track << ": " << details.error().ToString();
  if (!details) return out;
  for (const AnvilElementDetail& d : *details) {
    ElementValue e{
        d.info.index, d.info.start_s, d.info.end_s, d.info.time_s, d.ref_index, d.group_ref, {}};
    for (const AnvilAttributeValue& a : d.attributes) {
      if (a.has_other_elements) continue;  // key poses: compared on their own
      AttributeValue& v = e.attributes[a.name];
      v.first = a.text;
      for (const AnvilValueLink& l : a.links) v.second.emplace_back(l.track, l.index);
    }
    out.push_back(std::move(e));
  }
  return out;
}

// The key poses of every element of every track, bit for bit.
void ExpectSameKeyPoses(const AnvilAnnotation& want, const AnvilAnnotation& got,
                        const Skeleton& skeleton, const std::string& track,
                        const std::string& attribute, size_t* compared) {
  for (const AnvilTrackInfo& t : want.Tracks()) {
    if (t.name != track) continue;
    for (const AnvilElementInfo& e : t.elements) {
      Result<KeyPoseTrack> a = want.ReadKeyPoses(skeleton, track, e.index, attribute);
      if (!a) continue;  // an element without poses
      Result<KeyPoseTrack> b = got.ReadKeyPoses(skeleton, track, e.index, attribute);
      ASSERT_TRUE(b) << track << " element " << e.index << ": " << b.error().ToString();
      ASSERT_EQ(a->size(), b->size());
      for (size_t k = 0; k < a->size(); ++k) {
        const KeyPose& x = a->keys()[k];
        const KeyPose& y = b->keys()[k];
        EXPECT_EQ(x.time_s, y.time_s);
        EXPECT_EQ(x.frame, y.frame);
        EXPECT_EQ(x.pose.root_translation_m, y.pose.root_translation_m);
        for (size_t j = 0; j < x.pose.local_rotations.size(); ++j) {
          EXPECT_EQ(x.pose.local_rotations[j].coeffs(), y.pose.local_rotations[j].coeffs())
              << track << " element " << e.index << " key " << k << " joint " << j;
        }
        ++*compared;
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Our own example: exported to EAF and imported with its spec, it comes back
// element for element and key pose for key pose.

TEST(EafImport, GesturesExampleComesBackWithItsSpec) {
  Result<AnvilAnnotation> doc =
      AnvilAnnotation::Load(testing::SourcePath("examples/gestures.anvil"));
  ASSERT_TRUE(doc) << doc.error().ToString();
  Result<AnvilSpec> spec = AnvilSpec::Load(testing::SourcePath("examples/gesture-spec.xml"));
  ASSERT_TRUE(spec) << spec.error().ToString();
  const Skeleton skeleton = DefaultHumanoid();
  RoundTrip rt = ExportAndImport(*doc, &*spec, &*spec, skeleton);
  ASSERT_TRUE(rt.imported);
  EXPECT_TRUE(rt.imported->warnings.empty()) << Joined(rt.imported->warnings);
  EXPECT_FALSE(rt.imported->spec);  // the given spec is used, none inferred
  const AnvilAnnotation& back = rt.imported->annotation;
  ASSERT_EQ(back.Tracks().size(), doc->Tracks().size());
  for (const AnvilTrackInfo& t : doc->Tracks()) {
    EXPECT_EQ(back.TrackRef(t.name), doc->TrackRef(t.name));
    EXPECT_EQ(Elements(back, t.name), Elements(*doc, t.name)) << t.name;
  }
  size_t compared = 0;
  ExpectSameKeyPoses(*doc, back, skeleton, "gesture", "pose", &compared);
  EXPECT_EQ(static_cast<int64_t>(compared), rt.imported->key_poses);
  EXPECT_EQ(compared, 5u);
  EXPECT_EQ(back.master_video_src(), doc->master_video_src());
  EXPECT_EQ(back.HeadInfo("coder"), "eaf_import_test");  // the EAF's AUTHOR
  EXPECT_EQ(back.specification_src(), "spec.xml");       // what the options said
}

TEST(EafImport, GesturesExampleWithoutASpecInfersOne) {
  Result<AnvilAnnotation> doc =
      AnvilAnnotation::Load(testing::SourcePath("examples/gestures.anvil"));
  ASSERT_TRUE(doc) << doc.error().ToString();
  Result<AnvilSpec> spec = AnvilSpec::Load(testing::SourcePath("examples/gesture-spec.xml"));
  ASSERT_TRUE(spec) << spec.error().ToString();
  const Skeleton skeleton = DefaultHumanoid();
  RoundTrip rt = ExportAndImport(*doc, &*spec, nullptr, skeleton);
  ASSERT_TRUE(rt.imported);
  ASSERT_TRUE(rt.imported->spec);
  const AnvilTrackSpec* gesture = rt.imported->spec->FindTrack("gesture");
  ASSERT_NE(gesture, nullptr);
  EXPECT_EQ(gesture->type, "primary");
  ASSERT_EQ(gesture->attributes.size(), 2u);
  // The first text attribute's name is not in EAF: it is "value", and its
  // vocabulary is the spec's value set.
  EXPECT_EQ(gesture->attributes[0].name, "value");
  EXPECT_EQ(gesture->attributes[0].valuetype, "phaseType");
  EXPECT_EQ(gesture->attributes[0].values, spec->FindTrack("gesture")->attributes[0].values);
  EXPECT_EQ(gesture->attributes[1].name, "pose");
  EXPECT_EQ(gesture->attributes[1].valuetype, kTimestampedPoseValueType);
  EXPECT_EQ(gesture->attributes[1].skeleton, "default");

  const std::vector<ElementValue> want = Elements(*doc, "gesture");
  const std::vector<ElementValue> got = Elements(rt.imported->annotation, "gesture");
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].start_s, want[i].start_s);
    EXPECT_EQ(got[i].end_s, want[i].end_s);
    EXPECT_EQ(got[i].attributes.at("value").first, want[i].attributes.at("phase").first);
  }
  size_t compared = 0;
  ExpectSameKeyPoses(*doc, rt.imported->annotation, skeleton, "gesture", "pose", &compared);
  EXPECT_EQ(compared, 5u);
}

// ---------------------------------------------------------------------------
// Export, import, export again: the second EAF holds what the first held.

// An EAF document with ids replaced by what they name, for comparison.
struct CanonicalEaf {
  // tier id -> (parent, constraint, vocabulary entries, annotations)
  struct Tier {
    std::string parent;
    EafConstraint constraint;
    std::vector<std::string> vocabulary;
    // start, end, value, referenced "tier#position", vocabulary entry value
    std::vector<std::tuple<int64_t, int64_t, std::string, std::string, std::string>> annotations;
    bool operator==(const Tier&) const = default;
  };
  std::map<std::string, Tier> tiers;
  // link set name -> sorted (kind, name, value, type, ends)
  std::map<std::string, std::multiset<std::string>> links;
  std::vector<std::string> media;  // relative URL and MIME type of each
  std::string author;
  bool operator==(const CanonicalEaf&) const = default;
};

CanonicalEaf Canonical(const EafDocument& eaf) {
  std::map<std::string, std::string> where;  // annotation or group-link id -> what it is
  for (const EafTier& t : eaf.tiers) {
    for (size_t i = 0; i < t.annotations.size(); ++i) {
      where[t.annotations[i].id] = t.id + "#" + std::to_string(i);
    }
  }
  for (const EafRefLinkSet& s : eaf.link_sets) {
    for (const EafRefLink& l : s.links) {
      if (l.group) where[l.id] = "group " + l.name;
    }
  }
  CanonicalEaf c;
  for (const EafMedia& m : eaf.media) c.media.push_back(m.relative_url + " " + m.mime_type);
  c.author = eaf.author;
  for (const EafTier& t : eaf.tiers) {
    CanonicalEaf::Tier& ct = c.tiers[t.id];
    ct.parent = t.parent;
    ct.constraint = t.constraint;
    std::map<std::string, std::string> entries;
    if (const EafVocabulary* v = eaf.FindVocabulary(t.vocabulary)) {
      for (const EafVocabularyEntry& e : v->entries) {
        ct.vocabulary.push_back(e.value);
        entries[e.id] = e.value;
      }
    }
    for (const EafAnnotation& a : t.annotations) {
      ct.annotations.emplace_back(a.start_ms, a.end_ms, a.value, a.ref.empty() ? "" : where[a.ref],
                                  a.cve_ref.empty() ? "" : entries[a.cve_ref]);
    }
  }
  for (const EafRefLinkSet& s : eaf.link_sets) {
    for (const EafRefLink& l : s.links) {
      std::string ends;
      if (l.group) {
        std::vector<std::string> refs;
        for (const std::string& r : l.refs) refs.push_back(where[r]);
        std::sort(refs.begin(), refs.end());
        for (const std::string& r : refs) ends += r + ",";
      } else {
        ends = where[l.ref1] + " -> " + where[l.ref2] + " " + l.directionality;
      }
      c.links[s.name].insert((l.group ? "group " : "cross ") + l.name + " | " + l.value + " | " +
                             l.type + " | " + ends);
    }
  }
  return c;
}

void ExpectSameCanonical(const CanonicalEaf& a, const CanonicalEaf& b) {
  for (const auto& [id, tier] : a.tiers) {
    auto it = b.tiers.find(id);
    if (it == b.tiers.end()) {
      ADD_FAILURE() << "tier " << id << " is gone";
      continue;
    }
    EXPECT_EQ(it->second.parent, tier.parent) << id;
    EXPECT_EQ(it->second.constraint, tier.constraint) << id;
    EXPECT_EQ(it->second.vocabulary, tier.vocabulary) << id;
    EXPECT_EQ(it->second.annotations, tier.annotations) << id;
  }
  for (const auto& [id, tier] : b.tiers) {
    EXPECT_TRUE(a.tiers.count(id)) << "tier " << id << " is new";
  }
  EXPECT_EQ(a.links, b.links);
  EXPECT_EQ(a.media, b.media);
  EXPECT_EQ(a.author, b.author);
}

// Export A, import it (with `import_spec`, else inferring one), export the
// import with the spec it was imported with: the two EAF documents agree.
void ExpectFixedPoint(const AnvilAnnotation& doc, const AnvilSpec* spec,
                      const AnvilSpec* import_spec) {
  const Skeleton skeleton = DefaultHumanoid();
  RoundTrip rt = ExportAndImport(doc, spec, import_spec, skeleton);
  ASSERT_TRUE(rt.imported);
  std::cout << "import warnings:\n" << Joined(rt.imported->warnings);
  const AnvilSpec* again_spec = import_spec != nullptr ? import_spec : &*rt.imported->spec;
  Result<EafExport> again = WriteEaf(rt.imported->annotation, again_spec, ExportOptions(&skeleton));
  ASSERT_TRUE(again) << again.error().ToString();
  Result<EafDocument> eaf2 = ReadEaf(again->text, "again.eaf");
  ASSERT_TRUE(eaf2) << eaf2.error().ToString();
  ExpectSameCanonical(Canonical(rt.eaf), Canonical(*eaf2));
}

// An annotation and its spec, as fixtures load them.
struct Fixture {
  std::optional<AnvilAnnotation> doc;
  std::optional<AnvilSpec> spec;
};

Fixture LoadSynth() {
  Fixture s;
  Result<AnvilAnnotation> doc = AnvilAnnotation::Parse(testing::kSynthAnnotation, "synth.anvil");
  EXPECT_TRUE(doc) << doc.error().ToString();
  Result<AnvilSpec> spec = AnvilSpec::Parse(testing::kSynthSpec, "synth-spec.xml");
  EXPECT_TRUE(spec) << spec.error().ToString();
  if (doc) s.doc.emplace(std::move(*doc));
  if (spec) s.spec.emplace(std::move(*spec));
  return s;
}

TEST(EafImport, SynthExportImportExportIsAFixedPointWithTheSpec) {
  Fixture s = LoadSynth();
  ASSERT_TRUE(s.doc && s.spec);
  ExpectFixedPoint(*s.doc, &*s.spec, &*s.spec);
}

TEST(EafImport, SynthExportImportExportIsAFixedPointWithAnInferredSpec) {
  Fixture s = LoadSynth();
  ASSERT_TRUE(s.doc && s.spec);
  ExpectFixedPoint(*s.doc, &*s.spec, nullptr);
}

TEST(EafImport, SynthTrackTypesAndReferencesComeBackWithTheSpec) {
  Fixture s = LoadSynth();
  ASSERT_TRUE(s.doc && s.spec);
  const Skeleton skeleton = DefaultHumanoid();
  RoundTrip rt = ExportAndImport(*s.doc, &*s.spec, &*s.spec, skeleton);
  ASSERT_TRUE(rt.imported);
  const AnvilAnnotation& back = rt.imported->annotation;
  std::map<std::string, std::string> types;
  for (const AnvilTrackInfo& t : back.Tracks()) types[t.name] = t.type;
  EXPECT_EQ(types["words"], "primary");
  EXPECT_EQ(types["g.phrase"], "span");
  EXPECT_EQ(types["g.check"], "singleton");
  EXPECT_EQ(types["g.phases"], "subdivision");
  EXPECT_EQ(types["g.sub2"], "subdivision");
  EXPECT_EQ(types["beats"], "primarypoint");
  EXPECT_EQ(types["props"], "set");
  EXPECT_EQ(back.TrackRef("g.phases"), "g.phrase");

  // words: the writer leaves out element 3 (before 0 s) and 4 (no end); the
  // others keep their index, times, both text attributes and their links
  // (the one to words#77, which does not exist, was not exported).
  const std::vector<ElementValue> words = Elements(back, "words");
  const std::vector<ElementValue> want = Elements(*s.doc, "words");
  ASSERT_EQ(words.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(words[i].start_s, want[i].start_s);
    EXPECT_EQ(words[i].end_s, want[i].end_s);
    EXPECT_EQ(words[i].attributes.at("token"), want[i].attributes.at("token"));
  }
  EXPECT_EQ(words[0].attributes.at("lang").first, "en");
  const auto& refs = words[2].attributes.at("refs").second;
  EXPECT_THAT(refs, ::testing::ElementsAre(std::pair<std::string, int64_t>("g.phrase", 1),
                                           std::pair<std::string, int64_t>("props", 0)));
  // A span's start and end are the indices of the first and last element
  // of words it spans.
  const std::vector<ElementValue> phrase = Elements(back, "g.phrase");
  const std::vector<ElementValue> phrase_want = Elements(*s.doc, "g.phrase");
  ASSERT_FALSE(phrase.empty());
  EXPECT_EQ(phrase[0].start_s, phrase_want[0].start_s);  // element indices
  EXPECT_EQ(phrase[0].end_s, phrase_want[0].end_s);
  // Singletons name their element by index.
  const std::vector<ElementValue> check = Elements(back, "g.check");
  ASSERT_FALSE(check.empty());
  EXPECT_EQ(check[0].ref_index, 1);
  EXPECT_EQ(check[0].attributes.at("ok").first, "true");
  EXPECT_EQ(check[0].attributes.at("note").first, "checked");
  // Subdivision groups name the subdivided element.
  const std::vector<ElementValue> phases = Elements(back, "g.phases");
  ASSERT_EQ(phases.size(), 3u);  // group 1 runs backwards: not exported
  EXPECT_EQ(phases[0].group_ref, 0);
  EXPECT_FALSE(phases[0].start_s);  // the first starts with its parent
  EXPECT_EQ(phases[1].start_s, 1.6);
  EXPECT_EQ(phases[2].start_s, 2.0);
  EXPECT_EQ(phases[1].attributes.at("phase").first, "stroke");
  // The set element keeps its index, its text and the reciprocal link.
  const std::vector<ElementValue> props = Elements(back, "props");
  ASSERT_EQ(props.size(), 1u);  // "spoon" links to nothing: not exported
  EXPECT_EQ(props[0].index, 0);
  EXPECT_EQ(props[0].attributes.at("name").first, "cup");
  EXPECT_THAT(props[0].attributes.at("uses").second,
              ::testing::ElementsAre(std::pair<std::string, int64_t>("words", 2)));
  size_t compared = 0;
  ExpectSameKeyPoses(*s.doc, back, skeleton, "words", "pose", &compared);
  // Element 1's pose names the joint "tail", which the default humanoid
  // does not have: the writer leaves it out.
  EXPECT_EQ(compared, 2u);
}

// ---------------------------------------------------------------------------
// Real files.

// ANVIL's twoPeople.anvil and its mySpec.xml (callers check they exist).
Fixture LoadTwoPeople() {
  Fixture tp;
  Result<AnvilAnnotation> doc =
      AnvilAnnotation::Load(testing::SharedDataPath("anvil/anvil-examples/twoPeople.anvil"));
  EXPECT_TRUE(doc) << doc.error().ToString();
  Result<AnvilSpec> spec =
      AnvilSpec::Load(testing::SharedDataPath("anvil/anvil-examples/mySpec.xml"));
  EXPECT_TRUE(spec) << spec.error().ToString();
  if (doc) tp.doc.emplace(std::move(*doc));
  if (spec) tp.spec.emplace(std::move(*spec));
  return tp;
}

TEST(EafImportConformance, TwoPeopleComesBackWithMySpec) {
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/twoPeople.anvil");
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/mySpec.xml");
  Fixture tp = LoadTwoPeople();
  ASSERT_TRUE(tp.doc && tp.spec);
  const std::optional<AnvilAnnotation>& doc = tp.doc;
  const std::optional<AnvilSpec>& spec = tp.spec;
  const Skeleton skeleton = DefaultHumanoid();
  RoundTrip rt = ExportAndImport(*doc, &*spec, &*spec, skeleton);
  ASSERT_TRUE(rt.imported);
  EXPECT_TRUE(rt.imported->warnings.empty()) << Joined(rt.imported->warnings);
  for (const AnvilTrackInfo& t : doc->Tracks()) {
    std::vector<ElementValue> want = Elements(*doc, t.name);
    if (t.name == "objects") {
      // Set element 0 links to nothing and nothing links to it: EAF cannot
      // hold it (the writer warns), so it does not come back.
      ASSERT_EQ(want.front().index, 0);
      want.erase(want.begin());
    }
    EXPECT_EQ(Elements(rt.imported->annotation, t.name), want) << t.name;
  }
  // The only other track is the one mySpec declares and twoPeople leaves
  // empty (the writer gives it an empty tier).
  std::set<std::string> extra;
  for (const AnvilTrackInfo& t : rt.imported->annotation.Tracks()) extra.insert(t.name);
  for (const AnvilTrackInfo& t : doc->Tracks()) extra.erase(t.name);
  EXPECT_EQ(extra, std::set<std::string>{"hands.right"});
  EXPECT_TRUE(rt.imported->annotation.ElementDetails("hands.right")->empty());
  // Percent-encoded in EAF, "smallTP (1).avi" again.
  EXPECT_EQ(rt.imported->annotation.master_video_src(), doc->master_video_src());
  EXPECT_EQ(doc->master_video_src(), "smallTP (1).avi");
}

TEST(EafImportConformance, TwoPeopleIsAFixedPointWithAnInferredSpec) {
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/twoPeople.anvil");
  PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/mySpec.xml");
  Fixture tp = LoadTwoPeople();
  ASSERT_TRUE(tp.doc && tp.spec);
  const std::optional<AnvilAnnotation>& doc = tp.doc;
  const std::optional<AnvilSpec>& spec = tp.spec;
  ExpectFixedPoint(*doc, &*spec, nullptr);
}

TEST(EafImportConformance, SppasSampleBecomesOneTrackPerTier) {
  PB_REQUIRE_SHARED_DATA("elan/sppas-sample.eaf");
  Result<EafDocument> eaf = LoadEaf(testing::SharedDataPath("elan/sppas-sample.eaf"));
  ASSERT_TRUE(eaf) << eaf.error().ToString();
  EafImportOptions options;
  Result<EafImport> imported = ImportEaf(*eaf, options);
  ASSERT_TRUE(imported) << imported.error().ToString();
  EXPECT_TRUE(imported->warnings.empty()) << Joined(imported->warnings);
  ASSERT_TRUE(imported->spec);
  const AnvilAnnotation& doc = imported->annotation;
  ASSERT_EQ(doc.Tracks().size(), eaf->tiers.size());
  int64_t elements = 0;
  for (const EafTier& tier : eaf->tiers) {
    SCOPED_TRACE(tier.id);
    const AnvilTrackSpec* ts = imported->spec->FindTrack(tier.id);
    ASSERT_NE(ts, nullptr);
    const char* want_type = "primary";
    if (tier.constraint == EafConstraint::kTimeSubdivision ||
        tier.constraint == EafConstraint::kSymbolicSubdivision) {
      want_type = "subdivision";
    } else if (tier.constraint == EafConstraint::kSymbolicAssociation) {
      want_type = "singleton";
    }
    EXPECT_EQ(ts->type, want_type);
    EXPECT_EQ(ts->ref, std::string(want_type) == "primary" ? "" : tier.parent);
    // The vocabulary of the tier is the value attribute's value set.
    const EafVocabulary* v =
        tier.vocabulary.empty() ? nullptr : eaf->FindVocabulary(tier.vocabulary);
    ASSERT_FALSE(ts->attributes.empty());
    EXPECT_EQ(ts->attributes[0].valuetype, v != nullptr ? v->id : "String");
    if (v != nullptr) {
      EXPECT_EQ(ts->attributes[0].values.size(), v->entries.size());
    }

    // Every annotation is an element, in time order, with its value.
    Result<std::vector<AnvilElementDetail>> details = doc.ElementDetails(tier.id);
    ASSERT_TRUE(details) << details.error().ToString();
    ASSERT_EQ(details->size(), tier.annotations.size());
    if (std::string(want_type) == "primary") {
      EXPECT_TRUE(std::is_sorted(
          details->begin(), details->end(),
          [](const auto& a, const auto& b) { return *a.info.start_s < *b.info.start_s; }));
    }
    elements += static_cast<int64_t>(details->size());
    std::multiset<std::pair<int64_t, std::string>> want, got;
    for (const EafAnnotation& a : tier.annotations) want.emplace(a.start_ms, a.value);
    for (size_t i = 0; i < details->size(); ++i) {
      const AnvilElementDetail& d = (*details)[i];
      EXPECT_EQ(d.info.index, static_cast<int64_t>(i));
      std::string value;
      for (const AnvilAttributeValue& a : d.attributes) {
        if (a.name == "value") value = a.text;
      }
      // Times: an aligned element carries them; a subdivision's element its
      // start after the first of its group; a singleton none.
      if (std::string(want_type) == "primary") {
        ASSERT_TRUE(d.info.start_s);
        got.emplace(static_cast<int64_t>(*d.info.start_s * 1000.0 + 0.5), value);
      } else {
        got.emplace(0, value);
        ASSERT_TRUE(d.group_ref || d.ref_index);
      }
    }
    if (std::string(want_type) == "primary") {
      EXPECT_EQ(got, want);
    } else {
      std::multiset<std::string> want_values, got_values;
      for (const auto& [t, v2] : want) want_values.insert(v2);
      for (const auto& [t, v2] : got) got_values.insert(v2);
      EXPECT_EQ(got_values, want_values);
    }
    // Each element of a referring track names the element of its parent
    // tier's annotation: the one it refers to (REF_ANNOTATION) or the one
    // that holds its interval (a time subdivision). Parent elements are the
    // parent's annotations in time order.
    if (std::string(want_type) != "primary") {
      const EafTier* parent = eaf->FindTier(tier.parent);
      ASSERT_NE(parent, nullptr);
      std::vector<const EafAnnotation*> by_time;
      for (const EafAnnotation& a : parent->annotations) by_time.push_back(&a);
      std::stable_sort(by_time.begin(), by_time.end(), [](const auto* a, const auto* b) {
        return std::pair(a->start_ms, a->end_ms) < std::pair(b->start_ms, b->end_ms);
      });
      std::map<std::string, int64_t> index_of;
      for (size_t i = 0; i < by_time.size(); ++i)
        index_of[by_time[i]->id] = static_cast<int64_t>(i);
      std::multiset<std::pair<int64_t, std::string>> want_refs, got_refs;
      for (const EafAnnotation& a : tier.annotations) {
        int64_t p = -1;
        if (!a.alignable) {
          p = index_of.at(a.ref);
        } else {
          for (size_t i = 0; i < by_time.size(); ++i) {
            if (by_time[i]->start_ms <= a.start_ms && a.end_ms <= by_time[i]->end_ms) {
              p = static_cast<int64_t>(i);
            }
          }
        }
        want_refs.emplace(p, a.value);
      }
      for (const AnvilElementDetail& d : *details) {
        std::string value;
        for (const AnvilAttributeValue& a : d.attributes) {
          if (a.name == "value") value = a.text;
        }
        got_refs.emplace(d.group_ref ? *d.group_ref : d.ref_index.value_or(-2), value);
      }
      EXPECT_EQ(got_refs, want_refs);
    }
  }
  EXPECT_EQ(imported->elements, elements);
  EXPECT_EQ(elements, 315);  // 183 aligned + 132 referring annotations
}

// ---------------------------------------------------------------------------
// What does not map: warnings that say where; errors only when nothing maps.

std::string Eaf(const std::string& tiers, const std::string& slots = "",
                const std::string& extra = "") {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<ANNOTATION_DOCUMENT AUTHOR="" DATE="2026-12-24T00:00:00Z" FORMAT="3.0" VERSION="3.0">
  <HEADER MEDIA_FILE="" TIME_UNITS="milliseconds"/>
  <TIME_ORDER>)" +
         slots +
         R"(</TIME_ORDER>
)" + tiers +
         R"(
  <LINGUISTIC_TYPE LINGUISTIC_TYPE_ID="free" TIME_ALIGNABLE="true"/>
  <LINGUISTIC_TYPE LINGUISTIC_TYPE_ID="assoc" CONSTRAINTS="Symbolic_Association" TIME_ALIGNABLE="false"/>
  <CONSTRAINT STEREOTYPE="Symbolic_Association" DESCRIPTION=""/>
)" + extra +
         R"(
</ANNOTATION_DOCUMENT>
)";
}

const char* kSlots =
    R"(<TIME_SLOT TIME_SLOT_ID="ts1" TIME_VALUE="1000"/><TIME_SLOT TIME_SLOT_ID="ts2" TIME_VALUE="2000"/>
    <TIME_SLOT TIME_SLOT_ID="ts3" TIME_VALUE="1500"/><TIME_SLOT TIME_SLOT_ID="ts4" TIME_VALUE="1501"/>
    <TIME_SLOT TIME_SLOT_ID="ts5" TIME_VALUE="5000"/><TIME_SLOT TIME_SLOT_ID="ts6" TIME_VALUE="5001"/>)";

EafDocument Read(const std::string& text) {
  Result<EafDocument> eaf = ReadEaf(text, "test.eaf");
  EXPECT_TRUE(eaf) << eaf.error().ToString();
  return eaf ? std::move(*eaf) : EafDocument{};
}

std::string Aligned(const std::string& id, const std::string& s1, const std::string& s2,
                    const std::string& value) {
  return R"(<ANNOTATION><ALIGNABLE_ANNOTATION ANNOTATION_ID=")" + id + R"(" TIME_SLOT_REF1=")" +
         s1 + R"(" TIME_SLOT_REF2=")" + s2 + R"("><ANNOTATION_VALUE>)" + value +
         "</ANNOTATION_VALUE></ALIGNABLE_ANNOTATION></ANNOTATION>";
}

// ImportEaf onto the spec `spec_xml` (which must parse).
Result<EafImport> ImportOnto(const EafDocument& eaf, const char* spec_xml) {
  Result<AnvilSpec> spec = AnvilSpec::Parse(spec_xml, "spec.xml");
  EXPECT_TRUE(spec) << spec.error().ToString();
  if (!spec) return tl::unexpected(spec.error());
  EafImportOptions options;
  options.spec = &*spec;
  return ImportEaf(eaf, options);
}

TEST(EafImport, ADocumentWithoutTiersIsAnError) {
  const EafDocument eaf = Read(Eaf(""));
  Result<EafImport> imported = ImportEaf(eaf, EafImportOptions{});
  ASSERT_FALSE(imported);
  EXPECT_EQ(imported.error().code, ErrorCode::kInvalidArgument);
  EXPECT_THAT(imported.error().message, HasSubstr("no tiers"));
}

TEST(EafImport, TiersTheSpecDoesNotDeclareAreLeftOutWithTheirLine) {
  const EafDocument eaf =
      Read(Eaf("  <TIER TIER_ID=\"gesture\" LINGUISTIC_TYPE_REF=\"free\">" +
                   Aligned("a1", "ts1", "ts2", "x") +
                   "</TIER>\n  <TIER TIER_ID=\"other\" LINGUISTIC_TYPE_REF=\"free\">" +
                   Aligned("a2", "ts1", "ts2", "y") + "</TIER>",
               kSlots));
  Result<EafImport> imported = ImportOnto(eaf, R"(<annotation-spec><body>
    <track-spec name="gesture" type="primary"><attribute name="phase" valuetype="String"/></track-spec>
  </body></annotation-spec>)");
  ASSERT_TRUE(imported) << imported.error().ToString();
  ASSERT_EQ(imported->warnings.size(), 1u) << Joined(imported->warnings);
  EXPECT_THAT(imported->warnings[0],
              HasSubstr("tier \"other\" (line 8): the spec declares no track of that name"));
  ASSERT_EQ(imported->annotation.Tracks().size(), 1u);
  Result<std::vector<AnvilElementDetail>> d = imported->annotation.ElementDetails("gesture");
  ASSERT_TRUE(d);
  ASSERT_EQ(d->size(), 1u);
  EXPECT_EQ((*d)[0].attributes.at(0).name, "phase");
  EXPECT_EQ((*d)[0].attributes.at(0).text, "x");

  // No tier at all in the spec: an error, not an empty annotation.
  Result<EafImport> none = ImportOnto(
      eaf,
      R"(<annotation-spec><body><track-spec name="z" type="primary"/></body></annotation-spec>)");
  ASSERT_FALSE(none);
  EXPECT_THAT(none.error().message,
              HasSubstr("no tier of the EAF document is a track of the spec"));
}

TEST(EafImport, SpansWhoseTimesMatchNoElementsAreLeftOut) {
  const EafDocument eaf = Read(
      Eaf("  <TIER TIER_ID=\"w\" LINGUISTIC_TYPE_REF=\"free\">" + Aligned("a1", "ts1", "ts3", "x") +
              Aligned("a2", "ts4", "ts2", "y") +
              "</TIER>\n  <TIER TIER_ID=\"s\" LINGUISTIC_TYPE_REF=\"free\">" +
              Aligned("a3", "ts1", "ts2", "ok") + Aligned("a4", "ts1", "ts5", "bad") + "</TIER>",
          kSlots));
  Result<EafImport> imported = ImportOnto(eaf, R"(<annotation-spec><body>
    <track-spec name="w" type="primary"><attribute name="v" valuetype="String"/></track-spec>
    <track-spec name="s" type="span" ref="w"><attribute name="v" valuetype="String"/></track-spec>
  </body></annotation-spec>)");
  ASSERT_TRUE(imported) << imported.error().ToString();
  ASSERT_EQ(imported->warnings.size(), 1u) << Joined(imported->warnings);
  EXPECT_THAT(imported->warnings[0], HasSubstr("annotation \"a4\" (line 8)"));
  EXPECT_THAT(imported->warnings[0], HasSubstr("no elements of \"w\" run from 1000 ms to 5000 ms"));
  Result<std::vector<AnvilElementDetail>> s = imported->annotation.ElementDetails("s");
  ASSERT_TRUE(s);
  ASSERT_EQ(s->size(), 1u);
  EXPECT_EQ((*s)[0].start_index, 0);
  EXPECT_EQ((*s)[0].end_index, 1);
}

TEST(EafImport, PosesThatDoNotReadAreLeftOutAndSaySo) {
  const std::string good =
      R"({"t":1.2,"frame":30,"root":[0,1,0],"joints":{"l_elbow":[0.7071067811865476,-0.7071067811865476,0,0]}})";
  const std::string unknown_joint = R"({"t":1.5,"joints":{"tail":[1,0,0,0]}})";
  const std::string outside = R"({"t":5,"joints":{}})";
  const std::string not_unit = R"({"t":1.6,"joints":{"head":[2,0,0,0]}})";
  const std::string broken = R"({"t":)";
  std::string slots = kSlots;
  slots +=
      R"(<TIME_SLOT TIME_SLOT_ID="p1" TIME_VALUE="1200"/><TIME_SLOT TIME_SLOT_ID="p2" TIME_VALUE="1201"/>)";
  const EafDocument eaf = Read(Eaf(
      "  <TIER TIER_ID=\"g\" LINGUISTIC_TYPE_REF=\"free\">" + Aligned("a1", "ts1", "ts2", "x") +
          "</TIER>\n  <TIER TIER_ID=\"g.pose\" LINGUISTIC_TYPE_REF=\"free\">\n" +
          Aligned("p1", "p1", "p2", good) + "\n" + Aligned("p2", "p1", "p2", unknown_joint) + "\n" +
          Aligned("p3", "p1", "p2", outside) + "\n" + Aligned("p4", "p1", "p2", not_unit) + "\n" +
          Aligned("p5", "p1", "p2", broken) + "</TIER>",
      slots));
  const Skeleton skeleton = DefaultHumanoid();
  EafImportOptions options;
  options.skeleton = &skeleton;
  Result<EafImport> imported = ImportEaf(eaf, options);
  ASSERT_TRUE(imported) << imported.error().ToString();
  const std::string w = Joined(imported->warnings);
  EXPECT_EQ(imported->warnings.size(), 4u) << w;
  EXPECT_THAT(w, HasSubstr("annotation \"p2\" (line 10) on tier \"g.pose\" (line 8): the skeleton "
                           "has no joint \"tail\""));
  EXPECT_THAT(w, HasSubstr("annotation \"p3\" (line 11) on tier \"g.pose\" (line 8): no element of "
                           "\"g\" holds its time 5 s"));
  EXPECT_THAT(w, HasSubstr("annotation \"p4\" (line 12)"));
  EXPECT_THAT(w, HasSubstr("annotation \"p5\" (line 13) on tier \"g.pose\" (line 8): the value is "
                           "not a JSON object"));
  EXPECT_EQ(imported->key_poses, 1);
  Result<KeyPoseTrack> keys = imported->annotation.ReadKeyPoses(skeleton, "g", 0, "pose");
  ASSERT_TRUE(keys) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 1u);
  EXPECT_EQ(keys->keys()[0].time_s, 1.2);
  EXPECT_EQ(keys->keys()[0].frame, 30);
  EXPECT_EQ(keys->keys()[0].pose.root_translation_m, Vec3(0, 1, 0));

  // Without a skeleton the poses are left out, with one warning.
  options.skeleton = nullptr;
  Result<EafImport> no_skeleton = ImportEaf(eaf, options);
  ASSERT_TRUE(no_skeleton);
  ASSERT_EQ(no_skeleton->warnings.size(), 1u) << Joined(no_skeleton->warnings);
  EXPECT_THAT(no_skeleton->warnings[0], HasSubstr("no skeleton to read the key poses with"));
}

TEST(EafImport, GroupLinksWithoutCrossLinksBecomeSetMembers) {
  // An ELAN-made group: no cross link joins it, so every REF is a member.
  // Bob's REF a1 is also the cross link a1 -> Bob.
  const std::string links = R"(
  <REF_LINK_SET LINK_SET_ID="rls1" LINK_SET_NAME="people">
    <GROUP_REF_LINK REF_LINK_ID="rl1" REF_LINK_NAME="people[4]" REFS="a2 a1">Ann</GROUP_REF_LINK>
    <GROUP_REF_LINK REF_LINK_ID="rl2" REF_LINK_NAME="Bob" REFS="a1">Bob</GROUP_REF_LINK>
    <CROSS_REF_LINK REF_LINK_ID="rl3" REF1="a1" REF2="rl2" REF_TYPE="x"/>
  </REF_LINK_SET>)";
  const EafDocument good =
      Read(Eaf("  <TIER TIER_ID=\"w\" LINGUISTIC_TYPE_REF=\"free\">" +
                   Aligned("a1", "ts1", "ts3", "x") + Aligned("a2", "ts4", "ts2", "y") + "</TIER>",
               kSlots, links));
  Result<EafImport> imported = ImportEaf(good, EafImportOptions{});
  ASSERT_TRUE(imported) << imported.error().ToString();
  EXPECT_TRUE(imported->warnings.empty()) << Joined(imported->warnings);
  Result<std::vector<AnvilElementDetail>> people = imported->annotation.ElementDetails("people");
  ASSERT_TRUE(people) << people.error().ToString();
  ASSERT_EQ(people->size(), 2u);
  // "people[4]" keeps index 4; "Bob" gets the next free one.
  EXPECT_EQ((*people)[0].info.index, 4);
  EXPECT_EQ((*people)[1].info.index, 5);
  ASSERT_EQ((*people)[0].attributes.size(), 2u);
  EXPECT_EQ((*people)[0].attributes[0].text, "Ann");
  EXPECT_EQ((*people)[0].attributes[1].name, "members");
  ASSERT_EQ((*people)[0].attributes[1].links.size(), 2u);
  EXPECT_EQ((*people)[0].attributes[1].links[0].index, 1);  // a2
  EXPECT_EQ((*people)[0].attributes[1].links[1].index, 0);  // a1
  // Bob's REF a1 is the cross link a1 -> Bob, so it is w#0's link, not a
  // member of Bob.
  ASSERT_EQ((*people)[1].attributes.size(), 1u);
  Result<std::vector<AnvilElementDetail>> w = imported->annotation.ElementDetails("w");
  ASSERT_TRUE(w);
  const AnvilAttributeValue* link = nullptr;
  for (const AnvilAttributeValue& a : (*w)[0].attributes) {
    if (a.name == "people") link = &a;
  }
  ASSERT_NE(link, nullptr);
  ASSERT_EQ(link->links.size(), 1u);
  EXPECT_EQ(link->links[0].track, "people");
  EXPECT_EQ(link->links[0].index, 5);
  ASSERT_TRUE(imported->spec);
  const AnvilTrackSpec* set = imported->spec->FindTrack("people");
  ASSERT_NE(set, nullptr);
  EXPECT_EQ(set->type, "set");
  const AnvilAttributeSpec* w_link = imported->spec->FindTrack("w")->FindAttribute("people");
  ASSERT_NE(w_link, nullptr);
  EXPECT_EQ(w_link->valuetype, "MultiLink");
}

// Key poses on the boundary of two elements come back to their own element:
// a lone key at the start of the later one, and an end key of the earlier
// one together with a start key of the later one.
TEST(EafImport, KeyPosesOnSharedBoundariesComeBackToTheirElements) {
  const Skeleton skeleton = DefaultHumanoid();
  AnvilAnnotation doc = AnvilAnnotation::Create("spec.xml", "v.mp4");
  ASSERT_TRUE(doc.AddElement("g", 0, 1.0, 2.0));
  ASSERT_TRUE(doc.AddElement("g", 1, 2.0, 3.0));
  ASSERT_TRUE(doc.AddElement("g", 2, 3.0, 4.0));
  ASSERT_TRUE(doc.AddElement("g", 3, 4.0, 5.0));
  const int elbow = *skeleton.FindJoint("l_elbow");
  auto key = [&](double t, double angle) {
    KeyPose k;
    k.time_s = t;
    k.frame = static_cast<int64_t>(t * 25);
    k.pose = Pose::Rest(skeleton);
    k.pose.local_rotations[static_cast<size_t>(elbow)] =
        Quat(Eigen::AngleAxisd(angle, Vec3::UnitX()));
    return k;
  };
  auto track = [&](std::vector<KeyPose> keys) {
    KeyPoseTrack t;
    for (KeyPose& k : keys) EXPECT_TRUE(t.Insert(skeleton, std::move(k)));
    return t;
  };
  // Element 0 ends where 1 starts, with no key there; 1 ends at 3.0 with a
  // key, and 2 starts at 3.0 with a key too; 2 ends at 4.0 with a key, where
  // 3 starts without one.
  ASSERT_TRUE(doc.WriteKeyPoses(skeleton, "g", 0, track({key(1.0, 0.1), key(1.5, 0.2)})));
  ASSERT_TRUE(doc.WriteKeyPoses(skeleton, "g", 1, track({key(2.0, 0.3), key(3.0, 0.4)})));
  ASSERT_TRUE(
      doc.WriteKeyPoses(skeleton, "g", 2, track({key(3.0, 0.5), key(3.5, 0.6), key(4.0, 0.7)})));
  ASSERT_TRUE(doc.WriteKeyPoses(skeleton, "g", 3, track({key(4.5, 0.8)})));
  Result<AnvilSpec> spec = AnvilSpec::Parse(R"(<annotation-spec><body>
    <track-spec name="g" type="primary"><attribute name="pose" valuetype="TimestampedPose"/></track-spec>
  </body></annotation-spec>)",
                                            "spec.xml");
  ASSERT_TRUE(spec);
  for (const AnvilSpec* import_spec :
       {static_cast<const AnvilSpec*>(&*spec), static_cast<const AnvilSpec*>(nullptr)}) {
    RoundTrip rt = ExportAndImport(doc, &*spec, import_spec, skeleton);
    ASSERT_TRUE(rt.imported);
    EXPECT_TRUE(rt.imported->warnings.empty()) << Joined(rt.imported->warnings);
    size_t compared = 0;
    ExpectSameKeyPoses(doc, rt.imported->annotation, skeleton, "g", "pose", &compared);
    EXPECT_EQ(compared, 8u);
  }
  // The key at 4.0 s is element 2's only because the writer's JSON names
  // the element. Without "element", time alone gives it to element 3, the
  // one that starts there.
  RoundTrip rt = ExportAndImport(doc, &*spec, &*spec, skeleton);
  ASSERT_TRUE(rt.imported);
  std::string text = rt.eaf_text;
  for (size_t at = text.find(",&quot;element&quot;:"); at != std::string::npos;
       at = text.find(",&quot;element&quot;:")) {
    const size_t end = text.find("&quot;", text.find("&quot;", at + 21) + 6);
    text.erase(at, end + 6 - at);
  }
  for (size_t at = text.find(",\"element\":"); at != std::string::npos;
       at = text.find(",\"element\":")) {
    text.erase(at, text.find('"', at + 12) + 1 - at);
  }
  ASSERT_EQ(text.find("element"), std::string::npos);
  const EafDocument stripped = Read(text);
  EafImportOptions options;
  options.spec = &*spec;
  options.skeleton = &skeleton;
  Result<EafImport> by_time = ImportEaf(stripped, options);
  ASSERT_TRUE(by_time) << by_time.error().ToString();
  Result<KeyPoseTrack> two = by_time->annotation.ReadKeyPoses(skeleton, "g", 2, "pose");
  Result<KeyPoseTrack> three = by_time->annotation.ReadKeyPoses(skeleton, "g", 3, "pose");
  ASSERT_TRUE(two && three);
  EXPECT_EQ(two->size(), 2u);
  ASSERT_EQ(three->size(), 2u);
  EXPECT_EQ(three->keys()[0].time_s, 4.0);
  // The keys of 3.0 s still go one to each of elements 1 and 2.
  Result<KeyPoseTrack> one = by_time->annotation.ReadKeyPoses(skeleton, "g", 1, "pose");
  ASSERT_TRUE(one);
  EXPECT_EQ(one->keys().back().time_s, 3.0);
  EXPECT_EQ(two->keys().front().time_s, 3.0);
}

TEST(EafImport, SameTimeKeyPosesOfOneElementSaySoAndTheLastStays) {
  const std::string a = R"({"t":1.5,"joints":{"head":[1,0,0,0]}})";
  const std::string b = R"({"t":1.5,"frame":7,"joints":{"head":[1,0,0,0]}})";
  std::string slots = kSlots;
  slots +=
      R"(<TIME_SLOT TIME_SLOT_ID="p1" TIME_VALUE="1500"/><TIME_SLOT TIME_SLOT_ID="p2" TIME_VALUE="1501"/>)";
  const EafDocument eaf = Read(
      Eaf("  <TIER TIER_ID=\"g\" LINGUISTIC_TYPE_REF=\"free\">" + Aligned("a1", "ts1", "ts2", "x") +
              "</TIER>\n  <TIER TIER_ID=\"g.pose\" LINGUISTIC_TYPE_REF=\"free\">" +
              Aligned("p1", "p1", "p2", a) + Aligned("p2", "p1", "p2", b) + "</TIER>",
          slots));
  const Skeleton skeleton = DefaultHumanoid();
  EafImportOptions options;
  options.skeleton = &skeleton;
  Result<EafImport> imported = ImportEaf(eaf, options);
  ASSERT_TRUE(imported) << imported.error().ToString();
  ASSERT_EQ(imported->warnings.size(), 1u) << Joined(imported->warnings);
  EXPECT_THAT(imported->warnings[0],
              HasSubstr("annotation \"p2\" (line 8) on tier \"g.pose\" (line 8): another key pose "
                        "of the same element has the same time 1.5 s; this one replaces it"));
  EXPECT_EQ(imported->key_poses, 1);
  Result<KeyPoseTrack> keys = imported->annotation.ReadKeyPoses(skeleton, "g", 0, "pose");
  ASSERT_TRUE(keys) << keys.error().ToString();
  ASSERT_EQ(keys->size(), 1u);
  EXPECT_EQ(keys->keys()[0].frame, 7);
}

// A singleton track named like an attribute tier ("T.A" under T) stays a
// track when tiers depend on it, or when its linguistic type says so.
TEST(EafImport, SingletonsNamedLikeAttributesStayTracks) {
  Result<AnvilAnnotation> doc = AnvilAnnotation::Parse(R"(<annotation><head/><body>
    <track name="gesture" type="primary">
      <el index="0" start="1" end="2"><attribute name="a">one</attribute></el>
      <el index="1" start="2" end="3"><attribute name="a">two</attribute></el>
    </track>
    <track name="gesture.detail" type="singleton" ref="gesture">
      <el index="0" ref="1"><attribute name="d">dd</attribute><attribute name="e">ee</attribute></el>
    </track>
    <track name="gesture.note" type="singleton" ref="gesture">
      <el index="0" ref="0"><attribute name="n">nn</attribute></el>
    </track>
  </body></annotation>)",
                                                       "a.anvil");
  ASSERT_TRUE(doc) << doc.error().ToString();
  Result<AnvilSpec> spec = AnvilSpec::Parse(R"(<annotation-spec><body>
    <track-spec name="gesture" type="primary"><attribute name="a"/></track-spec>
    <track-spec name="gesture.detail" type="singleton" ref="gesture">
      <attribute name="d"/><attribute name="e"/>
    </track-spec>
    <track-spec name="gesture.note" type="singleton" ref="gesture"><attribute name="n"/></track-spec>
  </body></annotation-spec>)",
                                            "s.xml");
  ASSERT_TRUE(spec) << spec.error().ToString();
  const Skeleton skeleton = DefaultHumanoid();
  RoundTrip rt = ExportAndImport(*doc, &*spec, nullptr, skeleton);
  ASSERT_TRUE(rt.imported);
  EXPECT_TRUE(rt.imported->warnings.empty()) << Joined(rt.imported->warnings);
  const AnvilAnnotation& back = rt.imported->annotation;
  std::map<std::string, std::string> types;
  for (const AnvilTrackInfo& t : back.Tracks()) types[t.name] = t.type;
  EXPECT_EQ(types, (std::map<std::string, std::string>{{"gesture", "primary"},
                                                       {"gesture.detail", "singleton"},
                                                       {"gesture.note", "singleton"}}));
  const std::vector<ElementValue> detail = Elements(back, "gesture.detail");
  ASSERT_EQ(detail.size(), 1u);
  EXPECT_EQ(detail[0].ref_index, 1);
  EXPECT_EQ(detail[0].attributes.at("value").first, "dd");
  EXPECT_EQ(detail[0].attributes.at("e").first, "ee");
  EXPECT_EQ(Elements(back, "gesture.note").at(0).attributes.at("value").first, "nn");

  // An ELAN-made document: no linguistic type says "singleton", but tier
  // "w.x.y" depends on "w.x", so "w.x" is a track and "y" its attribute.
  const EafDocument eaf = Read(
      Eaf("  <TIER TIER_ID=\"w\" LINGUISTIC_TYPE_REF=\"free\">" + Aligned("a1", "ts1", "ts2", "x") +
              "</TIER>\n  <TIER TIER_ID=\"w.x\" LINGUISTIC_TYPE_REF=\"assoc\" PARENT_REF=\"w\">"
              "<ANNOTATION><REF_ANNOTATION ANNOTATION_ID=\"r1\" ANNOTATION_REF=\"a1\">"
              "<ANNOTATION_VALUE>rx</ANNOTATION_VALUE></REF_ANNOTATION></ANNOTATION></TIER>\n"
              "  <TIER TIER_ID=\"w.x.y\" LINGUISTIC_TYPE_REF=\"assoc\" PARENT_REF=\"w.x\">"
              "<ANNOTATION><REF_ANNOTATION ANNOTATION_ID=\"r2\" ANNOTATION_REF=\"r1\">"
              "<ANNOTATION_VALUE>ry</ANNOTATION_VALUE></REF_ANNOTATION></ANNOTATION></TIER>",
          kSlots));
  Result<EafImport> elan = ImportEaf(eaf, EafImportOptions{});
  ASSERT_TRUE(elan) << elan.error().ToString();
  EXPECT_TRUE(elan->warnings.empty()) << Joined(elan->warnings);
  const std::vector<ElementValue> wx = Elements(elan->annotation, "w.x");
  ASSERT_EQ(wx.size(), 1u);
  EXPECT_EQ(wx[0].ref_index, 0);
  EXPECT_EQ(wx[0].attributes.at("value").first, "rx");
  EXPECT_EQ(wx[0].attributes.at("y").first, "ry");
  EXPECT_EQ(elan->annotation.Tracks().size(), 2u);
}

// Without a spec the value attribute is "value", unless a tier or link set
// "T.value" names another attribute of T so.
TEST(EafImport, TheInventedValueAttributeGivesWayToARealOne) {
  Result<AnvilAnnotation> doc = AnvilAnnotation::Parse(R"(<annotation><head/><body>
    <track name="w" type="primary">
      <el index="0" start="1" end="2">
        <attribute name="token">hi</attribute><attribute name="value">7</attribute>
      </el>
    </track>
  </body></annotation>)",
                                                       "a.anvil");
  ASSERT_TRUE(doc) << doc.error().ToString();
  Result<AnvilSpec> spec = AnvilSpec::Parse(R"(<annotation-spec><body>
    <track-spec name="w" type="primary"><attribute name="token"/><attribute name="value"/></track-spec>
  </body></annotation-spec>)",
                                            "s.xml");
  ASSERT_TRUE(spec) << spec.error().ToString();
  const Skeleton skeleton = DefaultHumanoid();
  RoundTrip rt = ExportAndImport(*doc, &*spec, nullptr, skeleton);
  ASSERT_TRUE(rt.imported);
  const std::vector<ElementValue> w = Elements(rt.imported->annotation, "w");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].attributes.at("value_2").first, "hi");
  EXPECT_EQ(w[0].attributes.at("value").first, "7");
  const AnvilTrackSpec* ws = rt.imported->spec->FindTrack("w");
  ASSERT_NE(ws, nullptr);
  ASSERT_EQ(ws->attributes.size(), 2u);
  EXPECT_EQ(ws->attributes[0].name, "value_2");
  EXPECT_EQ(ws->attributes[1].name, "value");
}

TEST(EafImport, MediaUrlsArePercentDecoded) {
  EXPECT_EQ(PercentDecode("My%20Clip%20(1).mp4"), "My Clip (1).mp4");
  EXPECT_EQ(PercentDecode("100%"), "100%");
  EXPECT_EQ(PercentDecode("%zz%4"), "%zz%4");
  EXPECT_EQ(PercentDecode("%c3%a9"), "\xc3\xa9");
  EXPECT_EQ(FileUrlPath("file:///data/a%20b.mp4"), "/data/a b.mp4");
  EXPECT_EQ(FileUrlPath("file:/data/x.wav"), "/data/x.wav");
  EXPECT_EQ(FileUrlPath("file:///C:/Users/me/My%20Video.mp4"), "C:/Users/me/My Video.mp4");
  EXPECT_EQ(FileUrlPath("file://localhost/srv/v.mp4"), "/srv/v.mp4");
  EXPECT_EQ(FileUrlPath("rtsp://cam/1"), "");
  // Without a relative URL, the video is MEDIA_URL's file name.
  EafDocument eaf = Read(Eaf("  <TIER TIER_ID=\"w\" LINGUISTIC_TYPE_REF=\"free\">" +
                                 Aligned("a1", "ts1", "ts2", "x") + "</TIER>",
                             kSlots));
  eaf.media.push_back(EafMedia{"file:///C:/Users/me/My%20Video.mp4", "", "video/mp4", ""});
  Result<EafImport> imported = ImportEaf(eaf, EafImportOptions{});
  ASSERT_TRUE(imported) << imported.error().ToString();
  EXPECT_EQ(imported->annotation.master_video_src(), "My Video.mp4");
}

// Group links: indices from REF_LINK_NAME within ANVIL's int range, link
// sets of one name merged into one set, and the invented names giving way.
TEST(EafImport, SetElementsKeepIndicesInRangeAndLinkSetsOfOneNameMerge) {
  const std::string links = R"(
  <REF_LINK_SET LINK_SET_ID="rls1" LINK_SET_NAME="S">
    <GROUP_REF_LINK REF_LINK_ID="g1" REF_LINK_NAME="S[2147483647]" REFS="a1">one</GROUP_REF_LINK>
    <GROUP_REF_LINK REF_LINK_ID="g2" REF_LINK_NAME="S[0]" REFS="a1">two</GROUP_REF_LINK>
  </REF_LINK_SET>
  <REF_LINK_SET LINK_SET_ID="rls2" LINK_SET_NAME="S">
    <GROUP_REF_LINK REF_LINK_ID="g3" REF_LINK_NAME="S[0]" REFS="a1">three</GROUP_REF_LINK>
    <GROUP_REF_LINK REF_LINK_ID="g4" REF_LINK_NAME="S[9223372036854775807]" REFS="a1">four</GROUP_REF_LINK>
  </REF_LINK_SET>
  <REF_LINK_SET LINK_SET_ID="rls3" LINK_SET_NAME="S.value">
    <CROSS_REF_LINK REF_LINK_ID="c1" REF1="g2" REF2="a1"/>
  </REF_LINK_SET>)";
  const EafDocument eaf = Read(Eaf("  <TIER TIER_ID=\"w\" LINGUISTIC_TYPE_REF=\"free\">" +
                                       Aligned("a1", "ts1", "ts2", "x") + "</TIER>",
                                   kSlots, links));
  Result<EafImport> imported = ImportEaf(eaf, EafImportOptions{});
  ASSERT_TRUE(imported) << imported.error().ToString();
  EXPECT_TRUE(imported->warnings.empty()) << Joined(imported->warnings);
  ASSERT_EQ(imported->annotation.Tracks().size(), 2u);
  const std::vector<ElementValue> s = Elements(imported->annotation, "S");
  ASSERT_EQ(s.size(), 4u);
  std::map<std::string, int64_t> index_of;
  for (const ElementValue& e : s) index_of[e.attributes.at("value_2").first] = e.index;
  // "three" repeats S[0] and "four" is past 2^31 - 1: they take the lowest
  // free indices, since the next after the largest is past it too.
  EXPECT_EQ(index_of, (std::map<std::string, int64_t>{
                          {"one", 2147483647}, {"two", 0}, {"three", 1}, {"four", 2}}));
  // "S.value" names a link attribute of the set, so the text is value_2;
  // g2's REF a1 is that cross link, not a member.
  for (const ElementValue& e : s) {
    const std::string& text = e.attributes.at("value_2").first;
    if (text == "two") {
      EXPECT_EQ(e.attributes.at("value").second,
                (std::vector<std::pair<std::string, int64_t>>{{"w", 0}}));
      EXPECT_EQ(e.attributes.count("members"), 0u);
    } else {
      EXPECT_EQ(e.attributes.at("members").second,
                (std::vector<std::pair<std::string, int64_t>>{{"w", 0}}));
    }
  }
  const AnvilTrackSpec* set = imported->spec->FindTrack("S");
  ASSERT_NE(set, nullptr);
  EXPECT_EQ(set->FindAttribute("value")->valuetype, "MultiLink");
  EXPECT_EQ(set->FindAttribute("value_2")->valuetype, "String");
}

// A cross link that the spec does not declare is left out, but its REFS
// still do not become members of the group it joins.
TEST(EafImport, CrossLinksTheSpecRejectsStillAreNotMembers) {
  const std::string links = R"(
  <REF_LINK_SET LINK_SET_ID="rls1" LINK_SET_NAME="S">
    <GROUP_REF_LINK REF_LINK_ID="g1" REF_LINK_NAME="S[0]" REFS="a1 a2">one</GROUP_REF_LINK>
  </REF_LINK_SET>
  <REF_LINK_SET LINK_SET_ID="rls2" LINK_SET_NAME="w.x">
    <CROSS_REF_LINK REF_LINK_ID="c1" REF1="a1" REF2="g1"/>
  </REF_LINK_SET>)";
  const EafDocument eaf =
      Read(Eaf("  <TIER TIER_ID=\"w\" LINGUISTIC_TYPE_REF=\"free\">" +
                   Aligned("a1", "ts1", "ts3", "x") + Aligned("a2", "ts4", "ts2", "y") + "</TIER>",
               kSlots, links));
  Result<EafImport> imported = ImportOnto(eaf, R"(<annotation-spec><body>
    <track-spec name="w" type="primary"><attribute name="v"/></track-spec>
    <set-spec name="S"><attribute name="n"/><attribute name="m" valuetype="MultiLink"/></set-spec>
  </body></annotation-spec>)");
  ASSERT_TRUE(imported) << imported.error().ToString();
  ASSERT_EQ(imported->warnings.size(), 1u) << Joined(imported->warnings);
  EXPECT_THAT(imported->warnings[0], HasSubstr("reference link \"c1\" in \"w.x\": the spec "
                                               "declares no link attribute \"x\" of \"w\""));
  const std::vector<ElementValue> s = Elements(imported->annotation, "S");
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].attributes.at("n").first, "one");
  EXPECT_EQ(s[0].attributes.at("m").second,
            (std::vector<std::pair<std::string, int64_t>>{{"w", 1}}));  // a2 only
}

// A subdivision of a subdivision finds its parent among elements that are
// not in start order (a subdivision's are grouped by their parent).
TEST(EafImport, NestedSubdivisionsFindTheInnermostParent) {
  const std::string slots = R"(
    <TIME_SLOT TIME_SLOT_ID="t0" TIME_VALUE="0"/><TIME_SLOT TIME_SLOT_ID="t10" TIME_VALUE="10000"/>
    <TIME_SLOT TIME_SLOT_ID="t5" TIME_VALUE="5000"/><TIME_SLOT TIME_SLOT_ID="t2" TIME_VALUE="2000"/>
    <TIME_SLOT TIME_SLOT_ID="t3" TIME_VALUE="3000"/><TIME_SLOT TIME_SLOT_ID="t25" TIME_VALUE="2500"/>
    <TIME_SLOT TIME_SLOT_ID="t22" TIME_VALUE="2250"/>)";
  const std::string tiers =
      "  <TIER TIER_ID=\"p\" LINGUISTIC_TYPE_REF=\"free\">" + Aligned("p1", "t0", "t10", "long") +
      Aligned("p2", "t2", "t3", "short") +
      "</TIER>\n  <TIER TIER_ID=\"q\" LINGUISTIC_TYPE_REF=\"tsub\" PARENT_REF=\"p\">" +
      Aligned("q1", "t0", "t5", "q1") + Aligned("q2", "t5", "t10", "q2") +
      Aligned("q3", "t2", "t25", "q3") + Aligned("q4", "t25", "t3", "q4") +
      "</TIER>\n  <TIER TIER_ID=\"r\" LINGUISTIC_TYPE_REF=\"tsub\" PARENT_REF=\"q\">" +
      Aligned("r1", "t2", "t22", "r1") + Aligned("r2", "t22", "t25", "r2") + "</TIER>";
  const EafDocument eaf = Read(Eaf(
      tiers, slots,
      R"(<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID="tsub" CONSTRAINTS="Time_Subdivision" TIME_ALIGNABLE="true"/>)"));
  Result<EafImport> imported = ImportEaf(eaf, EafImportOptions{});
  ASSERT_TRUE(imported) << imported.error().ToString();
  EXPECT_TRUE(imported->warnings.empty()) << Joined(imported->warnings);
  // q's elements by parent: q1, q2 under "long" (0); q3, q4 under "short" (1).
  const std::vector<ElementValue> q = Elements(imported->annotation, "q");
  ASSERT_EQ(q.size(), 4u);
  std::map<std::string, int64_t> q_index, q_group;
  for (const ElementValue& e : q) {
    q_index[e.attributes.at("value").first] = e.index;
    q_group[e.attributes.at("value").first] = *e.group_ref;
  }
  EXPECT_EQ(q_group, (std::map<std::string, int64_t>{{"q1", 0}, {"q2", 0}, {"q3", 1}, {"q4", 1}}));
  // r1 and r2 lie in q1 (0 .. 5 s) and in q3 (2 .. 2.5 s): q3, the latest to
  // start, is their parent.
  for (const ElementValue& e : Elements(imported->annotation, "r")) {
    EXPECT_EQ(e.group_ref, q_index.at("q3")) << e;
  }
}

}  // namespace
}  // namespace pb
