// Tests for core/formats/eaf_writer.h, and for the AnvilAnnotation accessors
// it reads through (ElementDetails, TrackRef, master_video_src).
//
// Fixtures: a small annotation and spec written here that exercise every
// track type, value sets, links, sets, key poses and the cases EAF cannot
// express; the real ANVIL file ../shared/data/anvil/anvil-examples/
// twoPeople.anvil with mySpec.xml (skipped when absent); and
// examples/gestures.anvil with its key poses. Every export is validated
// against the official schema ../shared/data/elan/EAFv3.0.xsd with
// `xmllint --schema` (skipped with a message when xmllint or the schema is
// missing). Expected times and values are derived from the ANVIL input,
// never copied from the writer's output.
#include "core/formats/eaf_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pugixml.hpp>

#include "core/formats/eaf_reader.h"
#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/synth_annotation.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using ::testing::HasSubstr;

// ---------------------------------------------------------------------------
// Helpers.

using testing::FindOnPath;

const std::string kSchema = testing::SharedDataPath("elan/EAFv3.0.xsd");

// Why schema validation cannot run here, or "" when it can.
std::string SchemaCheckUnavailable() {
  if (FindOnPath("xmllint").empty()) return "xmllint not on PATH";
  if (!std::filesystem::exists(kSchema)) return "schema not found: " + kSchema;
  return "";
}

#define PB_REQUIRE_SCHEMA_CHECK()                                                     \
  do {                                                                                \
    const std::string why = SchemaCheckUnavailable();                                 \
    if (!why.empty()) GTEST_SKIP() << why << " (EAF schema validation skipped)"; \
  } while (0)

// Runs xmllint on `text`; returns its exit code and fills `log`.
int Xmllint(const std::string& name, const std::string& text, std::string* log) {
  const std::string dir = testing::TempDir("eaf-xmllint-" + name);
  const std::string path = dir + "/" + name + ".eaf";
  const std::string log_path = dir + "/xmllint.log";
  EXPECT_TRUE(WriteFileAtomic(path, text));
  const std::string command = "xmllint --noout --schema '" + kSchema + "' '" + path +
                              "' > '" + log_path + "' 2>&1";
  const int rc = std::system(command.c_str());
  *log = ReadFile(log_path).value_or("(no log)");
  return rc;
}

void ExpectValid(const std::string& name, const std::string& text) {
  std::string log;
  EXPECT_EQ(Xmllint(name, text, &log), 0) << log;
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

// The exported document, indexed for assertions.
struct Ann {
  std::string id, tier, value, cve_ref, parent_id, slot1, slot2;
  int64_t begin_ms = -1, end_ms = -1;  // -1 for reference annotations
  bool aligned = false;
};

struct Eaf {
  pugi::xml_document xml;
  std::map<std::string, int64_t> slots;
  std::map<std::string, pugi::xml_node> tiers;
  std::vector<std::string> tier_order;
  std::map<std::string, Ann> by_id;
  std::map<std::string, std::vector<Ann>> by_tier;
  std::map<std::string, pugi::xml_node> types;   // by LINGUISTIC_TYPE_ID
  std::map<std::string, pugi::xml_node> cvs;     // by CV_ID
  std::map<std::string, pugi::xml_node> link_sets;  // by LINK_SET_NAME
  std::map<std::string, pugi::xml_node> links;      // by REF_LINK_ID

  pugi::xml_node type_of(const std::string& tier) const {
    return types.at(tiers.at(tier).attribute("LINGUISTIC_TYPE_REF").value());
  }
  // The annotation of `tier` that starts and ends at the given times.
  const Ann* Find(const std::string& tier, int64_t begin_ms, int64_t end_ms) const {
    const auto it = by_tier.find(tier);
    if (it == by_tier.end()) return nullptr;
    for (const Ann& a : it->second) {
      if (a.begin_ms == begin_ms && a.end_ms == end_ms) return &a;
    }
    return nullptr;
  }
  // The CVE_VALUE of entry `cve_id` in CV `cv`.
  std::string CvValue(const std::string& cv, const std::string& cve_id) const {
    for (pugi::xml_node e : cvs.at(cv).children("CV_ENTRY_ML")) {
      if (cve_id == e.attribute("CVE_ID").value()) return e.child("CVE_VALUE").text().get();
    }
    return "";
  }
  std::vector<std::string> CvLabels(const std::string& cv) const {
    std::vector<std::string> labels;
    for (pugi::xml_node e : cvs.at(cv).children("CV_ENTRY_ML")) {
      labels.push_back(e.child("CVE_VALUE").text().get());
    }
    return labels;
  }
};

void Index(const std::string& text, Eaf* eaf) {
  ASSERT_TRUE(eaf->xml.load_string(text.c_str()));
  const pugi::xml_node root = eaf->xml.child("ANNOTATION_DOCUMENT");
  ASSERT_TRUE(root);
  for (pugi::xml_node s : root.child("TIME_ORDER").children("TIME_SLOT")) {
    eaf->slots[s.attribute("TIME_SLOT_ID").value()] = s.attribute("TIME_VALUE").as_llong();
  }
  for (pugi::xml_node t : root.children("TIER")) {
    const std::string id = t.attribute("TIER_ID").value();
    EXPECT_EQ(eaf->tiers.count(id), 0u) << "tier " << id << " twice";
    eaf->tiers[id] = t;
    eaf->tier_order.push_back(id);
    eaf->by_tier[id];
    for (pugi::xml_node a : t.children("ANNOTATION")) {
      Ann ann;
      ann.tier = id;
      pugi::xml_node inner = a.child("ALIGNABLE_ANNOTATION");
      if (inner) {
        ann.aligned = true;
        ann.slot1 = inner.attribute("TIME_SLOT_REF1").value();
        ann.slot2 = inner.attribute("TIME_SLOT_REF2").value();
        ann.begin_ms = eaf->slots.at(ann.slot1);
        ann.end_ms = eaf->slots.at(ann.slot2);
      } else {
        inner = a.child("REF_ANNOTATION");
        ann.parent_id = inner.attribute("ANNOTATION_REF").value();
      }
      ann.id = inner.attribute("ANNOTATION_ID").value();
      ann.cve_ref = inner.attribute("CVE_REF").value();
      ann.value = inner.child("ANNOTATION_VALUE").text().get();
      eaf->by_id[ann.id] = ann;
      eaf->by_tier[id].push_back(ann);
    }
  }
  for (pugi::xml_node t : root.children("LINGUISTIC_TYPE")) {
    eaf->types[t.attribute("LINGUISTIC_TYPE_ID").value()] = t;
  }
  for (pugi::xml_node c : root.children("CONTROLLED_VOCABULARY")) {
    eaf->cvs[c.attribute("CV_ID").value()] = c;
  }
  for (pugi::xml_node s : root.children("REF_LINK_SET")) {
    eaf->link_sets[s.attribute("LINK_SET_NAME").value()] = s;
    for (pugi::xml_node l : s.children()) eaf->links[l.attribute("REF_LINK_ID").value()] = l;
  }
}

int64_t Ms(double t_s) { return std::llround(t_s * 1000.0); }

// ReadEaf (core/formats/eaf_reader.h) reads the export back as the plain
// index above sees it: every tier, annotation, value, time and link.
void ExpectReadsBack(const std::string& text, const Eaf& eaf) {
  Result<EafDocument> doc = ReadEaf(text, "export.eaf");
  ASSERT_TRUE(doc) << doc.error().ToString();
  ASSERT_EQ(doc->tiers.size(), eaf.tier_order.size());
  for (size_t i = 0; i < doc->tiers.size(); ++i) {
    const EafTier& tier = doc->tiers[i];
    EXPECT_EQ(tier.id, eaf.tier_order[i]);
    EXPECT_EQ(tier.parent, eaf.tiers.at(tier.id).attribute("PARENT_REF").value());
    const std::vector<Ann>& expected = eaf.by_tier.at(tier.id);
    ASSERT_EQ(tier.annotations.size(), expected.size()) << tier.id;
    for (size_t k = 0; k < expected.size(); ++k) {
      const EafAnnotation& a = tier.annotations[k];
      const Ann& e = expected[k];
      EXPECT_EQ(a.id, e.id);
      EXPECT_EQ(a.value, e.value) << a.id;
      EXPECT_EQ(a.cve_ref, e.cve_ref) << a.id;
      EXPECT_EQ(a.alignable, e.aligned) << a.id;
      EXPECT_EQ(a.ref, e.parent_id) << a.id;
      // A referring annotation has the times of the one it refers to.
      const Ann* timed = &e;
      while (!timed->aligned) timed = &eaf.by_id.at(timed->parent_id);
      EXPECT_EQ(a.start_ms, timed->begin_ms) << a.id;
      EXPECT_EQ(a.end_ms, timed->end_ms) << a.id;
      EXPECT_TRUE(a.start_aligned && a.end_aligned) << a.id;
    }
  }
  size_t links = 0;
  for (const EafRefLinkSet& set : doc->link_sets) {
    for (const EafRefLink& link : set.links) {
      ++links;
      const pugi::xml_node l = eaf.links.at(link.id);
      EXPECT_EQ(link.group, std::string_view(l.name()) == "GROUP_REF_LINK");
      EXPECT_EQ(link.ref1, l.attribute("REF1").value());
      EXPECT_EQ(link.ref2, l.attribute("REF2").value());
      std::string refs;
      for (const std::string& r : link.refs) refs += (refs.empty() ? "" : " ") + r;
      EXPECT_EQ(refs, l.attribute("REFS").value());
      EXPECT_EQ(link.type, l.attribute("REF_TYPE").value());
      EXPECT_EQ(link.value, l.text().get());
    }
  }
  EXPECT_EQ(links, eaf.links.size());
  EXPECT_EQ(doc->vocabularies.size(), eaf.cvs.size());
  EXPECT_TRUE(doc->notes.empty()) << doc->notes.front();
}

// ---------------------------------------------------------------------------
// The synthetic fixture.

struct Synth {
  AnvilAnnotation doc;
  AnvilSpec spec;
};

Synth LoadSynth() {
  Result<AnvilAnnotation> doc = AnvilAnnotation::Parse(testing::kSynthAnnotation, "synth.anvil");
  Result<AnvilSpec> spec = AnvilSpec::Parse(testing::kSynthSpec, "synth-spec.xml");
  EXPECT_TRUE(doc) << doc.error().ToString();
  EXPECT_TRUE(spec) << spec.error().ToString();
  return Synth{std::move(*doc), std::move(*spec)};
}

EafExportOptions Options(const Skeleton* skeleton) {
  EafExportOptions o;
  o.skeleton = skeleton;
  o.date = std::chrono::sys_days{std::chrono::year{2026} / 12 / 13} + std::chrono::hours{12} +
           std::chrono::minutes{5} + std::chrono::seconds{4};
  o.author = "eaf_writer_test";
  return o;
}

class SynthEafTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<EafExport> out = WriteEaf(synth_.doc, &synth_.spec, Options(&skeleton_));
    ASSERT_TRUE(out) << out.error().ToString();
    out_ = std::move(*out);
    ASSERT_NO_FATAL_FAILURE(Index(out_.text, &eaf_));
    warnings_ = Joined(out_.warnings);
  }
  const Skeleton skeleton_ = DefaultHumanoid();
  Synth synth_ = LoadSynth();
  EafExport out_;
  Eaf eaf_;
  std::string warnings_;
};

// ---------------------------------------------------------------------------
// AnvilAnnotation accessors.

TEST_F(SynthEafTest, AccessorsReportValuesLinksAndReferences) {
  const AnvilAnnotation& doc = synth_.doc;
  EXPECT_EQ(doc.master_video_src(), "clip one.mp4");
  EXPECT_EQ(doc.TrackRef("g.phases"), "g.phrase");
  EXPECT_EQ(doc.TrackRef("words"), "");
  EXPECT_EQ(doc.TrackRef("props"), "");
  EXPECT_EQ(doc.TrackRef("nope"), "");
  EXPECT_EQ(doc.ElementDetails("nope").error().code, ErrorCode::kNotFound);

  Result<std::vector<AnvilElementDetail>> words = doc.ElementDetails("words");
  ASSERT_TRUE(words);
  ASSERT_EQ(words->size(), 5u);
  const AnvilElementDetail& w2 = (*words)[2];
  EXPECT_EQ(w2.info.index, 2);
  EXPECT_EQ(w2.info.start_s, 3.0);
  ASSERT_EQ(w2.attributes.size(), 3u);
  EXPECT_EQ(w2.attributes[0].name, "token");
  EXPECT_EQ(w2.attributes[0].text, "again");
  EXPECT_TRUE(w2.attributes[2].text.empty());
  ASSERT_EQ(w2.attributes[2].links.size(), 3u);
  EXPECT_EQ(w2.attributes[2].links[1].track, "props");
  EXPECT_EQ(w2.attributes[2].links[1].index, 0);
  EXPECT_FALSE(w2.attributes[2].has_other_elements);
  EXPECT_TRUE((*words)[0].attributes[2].has_other_elements);  // <pose>s

  Result<std::vector<AnvilElementDetail>> span = doc.ElementDetails("g.phrase");
  ASSERT_TRUE(span);
  EXPECT_EQ((*span)[1].start_index, 2);
  EXPECT_EQ((*span)[1].end_index, 2);
  EXPECT_EQ((*span)[0].ref_index, std::nullopt);
  Result<std::vector<AnvilElementDetail>> single = doc.ElementDetails("g.check");
  ASSERT_TRUE(single);
  EXPECT_EQ((*single)[0].ref_index, 1);
  Result<std::vector<AnvilElementDetail>> sub = doc.ElementDetails("g.phases");
  ASSERT_TRUE(sub);
  ASSERT_EQ(sub->size(), 6u);
  EXPECT_EQ((*sub)[0].group_ref, 0);
  EXPECT_EQ((*sub)[4].group_ref, 1);
  EXPECT_EQ((*sub)[1].info.start_s, 1.6);
  EXPECT_FALSE((*sub)[0].info.start_s.has_value());
  Result<std::vector<AnvilElementDetail>> set = doc.ElementDetails("props");
  ASSERT_TRUE(set);
  EXPECT_EQ((*set)[1].attributes[0].text, "spoon");
  EXPECT_EQ((*set)[1].group_ref, std::nullopt);
}

// ---------------------------------------------------------------------------
// The mapping, on the synthetic fixture.

TEST_F(SynthEafTest, ReadsBack) { ExpectReadsBack(out_.text, eaf_); }

TEST_F(SynthEafTest, ValidatesAgainstTheEaf30Schema) {
  PB_REQUIRE_SCHEMA_CHECK();
  ExpectValid("synth", out_.text);
}

TEST_F(SynthEafTest, DocumentHeaderTimesAreMillisecondsAndTheDateIsTheCallers) {
  const pugi::xml_node root = eaf_.xml.child("ANNOTATION_DOCUMENT");
  EXPECT_STREQ(root.attribute("FORMAT").value(), "3.0");
  EXPECT_STREQ(root.attribute("VERSION").value(), "3.0");
  EXPECT_STREQ(root.attribute("DATE").value(), "2026-12-13T12:05:04Z");
  EXPECT_STREQ(root.attribute("AUTHOR").value(), "eaf_writer_test");
  const pugi::xml_node header = root.child("HEADER");
  EXPECT_STREQ(header.attribute("TIME_UNITS").value(), "milliseconds");
  const pugi::xml_node media = header.child("MEDIA_DESCRIPTOR");
  EXPECT_STREQ(media.attribute("MEDIA_URL").value(), "clip%20one.mp4");
  EXPECT_STREQ(media.attribute("RELATIVE_MEDIA_URL").value(), "./clip%20one.mp4");
  EXPECT_STREQ(media.attribute("MIME_TYPE").value(), "video/mp4");
  // lastUsedAnnotationId is the largest "aN".
  int64_t max_id = 0;
  for (const auto& [id, ann] : eaf_.by_id) max_id = std::max<int64_t>(max_id, std::stoll(id.substr(1)));
  EXPECT_EQ(header.find_child_by_attribute("PROPERTY", "NAME", "lastUsedAnnotationId")
                .text()
                .as_llong(),
            max_id);
  EXPECT_EQ(out_.annotations, eaf_.by_id.size());
  EXPECT_EQ(out_.tiers, eaf_.tiers.size());
  // The slots are in time order.
  int64_t last = -1;
  for (pugi::xml_node s : root.child("TIME_ORDER").children("TIME_SLOT")) {
    EXPECT_GE(s.attribute("TIME_VALUE").as_llong(), last);
    last = s.attribute("TIME_VALUE").as_llong();
  }

  EafExportOptions with_dir = Options(&skeleton_);
  with_dir.annotation_dir = "/data/my clips";
  Result<EafExport> again = WriteEaf(synth_.doc, &synth_.spec, with_dir);
  ASSERT_TRUE(again);
  Eaf eaf2;
  ASSERT_NO_FATAL_FAILURE(Index(again->text, &eaf2));
  EXPECT_STREQ(eaf2.xml.child("ANNOTATION_DOCUMENT")
                   .child("HEADER")
                   .child("MEDIA_DESCRIPTOR")
                   .attribute("MEDIA_URL")
                   .value(),
               "file:///data/my%20clips/clip%20one.mp4");
  // Deterministic: the same input gives the same bytes.
  EXPECT_EQ(WriteEaf(synth_.doc, &synth_.spec, Options(&skeleton_))->text, out_.text);
}

TEST_F(SynthEafTest, PrimaryElementsAreAlignedWithTheirFirstTextAttribute) {
  ASSERT_EQ(eaf_.tiers.count("words"), 1u);
  EXPECT_FALSE(eaf_.tiers["words"].attribute("PARENT_REF"));
  const std::vector<Ann>& words = eaf_.by_tier["words"];
  ASSERT_EQ(words.size(), 3u);  // elements 3 (negative) and 4 (no end) left out
  const Result<std::vector<AnvilElementDetail>> details = synth_.doc.ElementDetails("words");
  for (size_t i = 0; i < 3; ++i) {
    const AnvilElementDetail& e = (*details)[i];
    const Ann* a = eaf_.Find("words", Ms(*e.info.start_s), Ms(*e.info.end_s));
    ASSERT_NE(a, nullptr) << "element " << e.info.index;
    EXPECT_EQ(a->value, e.attributes[0].text);
  }
  EXPECT_THAT(warnings_, HasSubstr("track \"words\": element 3 lies outside 0 .. 2^32 ms"));
  EXPECT_THAT(warnings_, HasSubstr("track \"words\": element 4 lacks a start or an end"));
  // The second text attribute is a Symbolic_Association child tier, with an
  // annotation only where the element has the attribute.
  ASSERT_EQ(eaf_.tiers.count("words.lang"), 1u);
  EXPECT_STREQ(eaf_.tiers["words.lang"].attribute("PARENT_REF").value(), "words");
  EXPECT_STREQ(eaf_.type_of("words.lang").attribute("CONSTRAINTS").value(), "Symbolic_Association");
  EXPECT_STREQ(eaf_.type_of("words.lang").attribute("TIME_ALIGNABLE").value(), "false");
  const std::vector<Ann>& lang = eaf_.by_tier["words.lang"];
  ASSERT_EQ(lang.size(), 2u);
  EXPECT_EQ(lang[0].value, "en");
  EXPECT_EQ(eaf_.by_id[lang[0].parent_id].begin_ms, 1000);
  EXPECT_EQ(lang[1].value, "de");
  EXPECT_EQ(eaf_.by_id[lang[1].parent_id].begin_ms, 3000);
}

TEST_F(SynthEafTest, SpansGetTheResolvedTimesOnAnIndependentTier) {
  EXPECT_FALSE(eaf_.tiers["g.phrase"].attribute("PARENT_REF"));
  EXPECT_FALSE(eaf_.type_of("g.phrase").attribute("CONSTRAINTS"));
  const std::vector<Ann>& spans = eaf_.by_tier["g.phrase"];
  ASSERT_EQ(spans.size(), 2u);
  // Element 0 spans words 0..1 (1 s .. 2.25 s); element 1 word 2 (3 .. 4 s).
  const Ann* a = eaf_.Find("g.phrase", 1000, 2250);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->value, "a");
  EXPECT_EQ(eaf_.CvValue("g.phrase.kind", a->cve_ref), "a");
  const Ann* b = eaf_.Find("g.phrase", 3000, 4000);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->value, "zzz");
  EXPECT_TRUE(b->cve_ref.empty());  // not in the value set
  EXPECT_THAT(warnings_, HasSubstr("track \"g.phrase\": element 2 spans elements 1..9"));
  // A span over a point track ends 1 ms after its last point.
  const Ann* run = eaf_.Find("beatrun", 500, 3001);
  ASSERT_NE(run, nullptr);
  EXPECT_EQ(run->value, "run");
}

TEST_F(SynthEafTest, PointsAreOneMillisecondAnnotations) {
  const std::vector<Ann>& beats = eaf_.by_tier["beats"];
  ASSERT_EQ(beats.size(), 3u);
  for (const double t : {0.5, 2.0004, 2.9996}) {
    EXPECT_NE(eaf_.Find("beats", Ms(t), Ms(t) + 1), nullptr) << t;
  }
  EXPECT_EQ(eaf_.Find("beats", 500, 501)->value, "x");
}

TEST_F(SynthEafTest, SingletonsAreSymbolicAssociationsOfTheirReference) {
  EXPECT_STREQ(eaf_.tiers["g.check"].attribute("PARENT_REF").value(), "words");
  EXPECT_STREQ(eaf_.type_of("g.check").attribute("CONSTRAINTS").value(), "Symbolic_Association");
  const std::vector<Ann>& checks = eaf_.by_tier["g.check"];
  ASSERT_EQ(checks.size(), 2u);  // element 2 repeats element 1's reference
  EXPECT_EQ(checks[0].value, "true");
  EXPECT_EQ(eaf_.by_id[checks[0].parent_id].begin_ms, 1500);  // words 1
  EXPECT_EQ(checks[1].value, "false");
  EXPECT_EQ(eaf_.by_id[checks[1].parent_id].begin_ms, 3000);  // words 2
  EXPECT_THAT(warnings_, HasSubstr("track \"g.check\": element 2 refers to element 2"));
  // Its second attribute hangs below it.
  EXPECT_STREQ(eaf_.tiers["g.check.note"].attribute("PARENT_REF").value(), "g.check");
  ASSERT_EQ(eaf_.by_tier["g.check.note"].size(), 1u);
  EXPECT_EQ(eaf_.by_tier["g.check.note"][0].parent_id, checks[0].id);
}

TEST_F(SynthEafTest, SubdivisionsShareTheirParentsOuterSlots) {
  EXPECT_STREQ(eaf_.tiers["g.phases"].attribute("PARENT_REF").value(), "g.phrase");
  EXPECT_STREQ(eaf_.type_of("g.phases").attribute("CONSTRAINTS").value(), "Time_Subdivision");
  EXPECT_STREQ(eaf_.type_of("g.phases").attribute("CONTROLLED_VOCABULARY_REF").value(),
               "phaseType");
  const std::vector<Ann>& phases = eaf_.by_tier["g.phases"];
  ASSERT_EQ(phases.size(), 3u);  // the group of span 1 is out of order
  const Ann* parent = eaf_.Find("g.phrase", 1000, 2250);
  ASSERT_NE(parent, nullptr);
  const int64_t bounds[] = {1000, 1600, 2000, 2250};
  const char* values[] = {"prep", "stroke", "hold"};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(phases[i].begin_ms, bounds[i]);
    EXPECT_EQ(phases[i].end_ms, bounds[i + 1]);
    EXPECT_EQ(phases[i].value, values[i]);
    EXPECT_EQ(eaf_.CvValue("phaseType", phases[i].cve_ref), values[i]);
    if (i > 0) {
      EXPECT_EQ(phases[i].slot1, phases[i - 1].slot2);
    }
  }
  EXPECT_EQ(phases.front().slot1, parent->slot1);
  EXPECT_EQ(phases.back().slot2, parent->slot2);
  EXPECT_THAT(warnings_, HasSubstr("the group of element 1 of \"g.phrase\" cannot be a time "
                                   "subdivision"));
  // A subdivision of a subdivision nests the same way.
  EXPECT_STREQ(eaf_.tiers["g.sub2"].attribute("PARENT_REF").value(), "g.phases");
  const std::vector<Ann>& sub2 = eaf_.by_tier["g.sub2"];
  ASSERT_EQ(sub2.size(), 2u);
  EXPECT_EQ(sub2[0].slot1, phases[1].slot1);
  EXPECT_EQ(sub2[0].end_ms, 1800);
  EXPECT_EQ(sub2[1].slot2, phases[1].slot2);
  // Below a Symbolic_Association the times are resolved instead.
  EXPECT_FALSE(eaf_.tiers["g.checksub"].attribute("PARENT_REF"));
  EXPECT_NE(eaf_.Find("g.checksub", 1500, 1900), nullptr);
  EXPECT_NE(eaf_.Find("g.checksub", 1900, 2250), nullptr);
  EXPECT_THAT(warnings_, HasSubstr("subdivides the singleton track \"g.check\""));
}

TEST_F(SynthEafTest, ValueSetsBecomeControlledVocabularies) {
  ASSERT_EQ(eaf_.cvs.count("phaseType"), 1u);
  EXPECT_EQ(eaf_.CvLabels("phaseType"), synth_.spec.FindTrack("g.phases")->attributes[0].values);
  EXPECT_EQ(eaf_.CvLabels("g.phrase.kind"), (std::vector<std::string>{"a", "b"}));
  // The declared but empty track shares the head valueset.
  ASSERT_EQ(eaf_.tiers.count("empty"), 1u);
  EXPECT_TRUE(eaf_.by_tier["empty"].empty());
  EXPECT_STREQ(eaf_.type_of("empty").attribute("CONTROLLED_VOCABULARY_REF").value(), "phaseType");
  EXPECT_EQ(eaf_.tiers.count("wave"), 0u);
  EXPECT_EQ(eaf_.tiers.count("props"), 0u);
  // Every CVE_VALUE names the declared language.
  const pugi::xml_node root = eaf_.xml.child("ANNOTATION_DOCUMENT");
  EXPECT_STREQ(root.child("LANGUAGE").attribute("LANG_ID").value(), "und");
}

TEST_F(SynthEafTest, LinksBecomeCrossReferencesAndSetElementsGroups) {
  ASSERT_EQ(eaf_.link_sets.count("words.refs"), 1u);
  const pugi::xml_node refs = eaf_.link_sets["words.refs"];
  std::vector<pugi::xml_node> cross;
  for (pugi::xml_node l : refs.children("CROSS_REF_LINK")) cross.push_back(l);
  ASSERT_EQ(cross.size(), 2u);  // the link to words 77 has no target
  const Ann* source = eaf_.Find("words", 3000, 4000);
  ASSERT_NE(source, nullptr);
  EXPECT_EQ(cross[0].attribute("REF1").value(), source->id);
  EXPECT_EQ(cross[0].attribute("REF2").value(), eaf_.Find("g.phrase", 3000, 4000)->id);
  EXPECT_STREQ(cross[0].attribute("REF_TYPE").value(), "MultiLink");
  EXPECT_STREQ(cross[0].attribute("DIRECTIONALITY").value(), "unidirectional");
  // The link into the set points at the set element's group link.
  const pugi::xml_node group = eaf_.links.at(cross[1].attribute("REF2").value());
  EXPECT_STREQ(group.name(), "GROUP_REF_LINK");
  EXPECT_STREQ(group.text().get(), "cup");
  EXPECT_STREQ(group.attribute("REF_LINK_NAME").value(), "props[0]");
  EXPECT_EQ(group.attribute("REFS").value(), source->id);
  EXPECT_THAT(warnings_, HasSubstr("1 link(s) of attribute \"refs\""));
  // The set's own link attribute, and the element with no relation.
  ASSERT_EQ(eaf_.link_sets.count("props.uses"), 1u);
  const pugi::xml_node uses = eaf_.link_sets["props.uses"].child("CROSS_REF_LINK");
  EXPECT_EQ(uses.attribute("REF1").value(), std::string(group.attribute("REF_LINK_ID").value()));
  EXPECT_EQ(uses.attribute("REF2").value(), source->id);
  EXPECT_STREQ(uses.attribute("REF_TYPE").value(), "ReciprocalLink");
  EXPECT_THAT(warnings_, HasSubstr("set \"props\": element 1 is linked to nothing"));
  EXPECT_THAT(warnings_, HasSubstr("set \"props\": attribute \"colour\" is not exported"));
  EXPECT_EQ(out_.ref_links, eaf_.links.size());
}

TEST_F(SynthEafTest, KeyPosesAreOneMillisecondAnnotationsHoldingThePose) {
  ASSERT_EQ(eaf_.tiers.count("words.pose"), 1u);
  EXPECT_FALSE(eaf_.tiers["words.pose"].attribute("PARENT_REF"));
  const std::vector<Ann>& poses = eaf_.by_tier["words.pose"];
  ASSERT_EQ(poses.size(), 2u);  // element 1's pose names an unknown joint
  EXPECT_THAT(warnings_, HasSubstr("the key poses of element 1 are left out"));
  EXPECT_THAT(warnings_, HasSubstr("unknown joint \"tail\""));
  Result<KeyPoseTrack> keys = synth_.doc.ReadKeyPoses(skeleton_, "words", 0);
  ASSERT_TRUE(keys);
  for (size_t k = 0; k < 2; ++k) {
    const KeyPose& key = keys->keys()[k];
    EXPECT_EQ(poses[k].begin_ms, Ms(key.time_s));
    EXPECT_EQ(poses[k].end_ms, Ms(key.time_s) + 1);
    const nlohmann::json j = nlohmann::json::parse(poses[k].value);
    EXPECT_EQ(j.at("t").get<double>(), key.time_s);
    EXPECT_EQ(j.at("frame").get<int64_t>(), key.frame);
    EXPECT_EQ(j.at("root").at(1).get<double>(), key.pose.root_translation_m.y());
    EXPECT_EQ(j.at("joints").size(), static_cast<size_t>(skeleton_.num_joints()));
    const nlohmann::json& elbow = j.at("joints").at("l_elbow");
    const Quat& q = key.pose.local_rotations[static_cast<size_t>(*skeleton_.FindJoint("l_elbow"))];
    EXPECT_EQ(elbow.at(0).get<double>(), q.w());
    EXPECT_EQ(elbow.at(1).get<double>(), q.x());
  }
  // Without a skeleton the poses are left out, and said so.
  Result<EafExport> no_skeleton = WriteEaf(synth_.doc, &synth_.spec, Options(nullptr));
  ASSERT_TRUE(no_skeleton);
  EXPECT_THAT(Joined(no_skeleton->warnings), HasSubstr("holds key poses, but no skeleton"));
  Eaf eaf2;
  ASSERT_NO_FATAL_FAILURE(Index(no_skeleton->text, &eaf2));
  EXPECT_EQ(eaf2.tiers.count("words.pose"), 0u);
}

TEST_F(SynthEafTest, WithoutASpecItInfersAndSaysSo) {
  Result<EafExport> out = WriteEaf(synth_.doc, nullptr, Options(&skeleton_));
  ASSERT_TRUE(out) << out.error().ToString();
  EXPECT_THAT(Joined(out->warnings), HasSubstr("no specification"));
  Eaf eaf;
  ASSERT_NO_FATAL_FAILURE(Index(out->text, &eaf));
  EXPECT_TRUE(eaf.cvs.empty());
  // Structure still comes from the file: the track refs and the content.
  EXPECT_STREQ(eaf.tiers["g.phases"].attribute("PARENT_REF").value(), "g.phrase");
  EXPECT_EQ(eaf.by_tier["words.pose"].size(), 2u);
  EXPECT_EQ(eaf.link_sets.count("words.refs"), 1u);
  EXPECT_EQ(eaf.tiers.count("empty"), 0u);  // only the spec declares it
  if (SchemaCheckUnavailable().empty()) ExpectValid("synth-nospec", out->text);
}

TEST(EafWriter, RejectsAnAnnotationWithoutTracksAndSavesAtomically) {
  const AnvilAnnotation empty = AnvilAnnotation::Create("spec.xml", "v.mp4");
  EXPECT_EQ(WriteEaf(empty, nullptr, {}).error().code, ErrorCode::kInvalidArgument);
  const std::string dir = testing::TempDir("eaf-save");
  const std::string path = dir + "/out.eaf";
  ASSERT_TRUE(WriteFileAtomic(path, "old"));
  Result<EafExport> failed = SaveEaf(path, empty, nullptr, {});
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().file, path);
  EXPECT_EQ(*ReadFile(path), "old");
  Synth synth = LoadSynth();
  Result<EafExport> saved = SaveEaf(path, synth.doc, &synth.spec, {});
  ASSERT_TRUE(saved) << saved.error().ToString();
  EXPECT_EQ(*ReadFile(path), saved->text);
}

TEST(EafWriter, RepeatedWarningsAreCountedAfterTen) {
  std::string text = "<annotation><body><track name=\"beats\" type=\"primarypoint\">";
  for (int i = 0; i < 15; ++i) text += "<el index=\"" + std::to_string(i) + "\"/>";
  text += "<el index=\"15\" time=\"1.5\"/></track></body></annotation>";
  Result<AnvilAnnotation> doc = AnvilAnnotation::Parse(text, "many.anvil");
  ASSERT_TRUE(doc) << doc.error().ToString();
  Result<EafExport> out = WriteEaf(*doc, nullptr, {});
  ASSERT_TRUE(out);
  size_t no_time = 0;
  for (const std::string& w : out->warnings) {
    if (w.find("has no time; left out") != std::string::npos) ++no_time;
  }
  EXPECT_EQ(no_time, 10u);
  EXPECT_THAT(Joined(out->warnings), HasSubstr("track \"beats\": 5 more warnings"));
  EXPECT_EQ(out->annotations, 1u);
}

// The check itself can fail: a document that breaks the schema is refused.
TEST(EafWriter, SchemaCheckRejectsABrokenDocument) {
  PB_REQUIRE_SCHEMA_CHECK();
  Synth synth = LoadSynth();
  Result<EafExport> out = WriteEaf(synth.doc, &synth.spec, {});
  ASSERT_TRUE(out);
  std::string broken = out->text;
  const size_t slot = broken.find("<TIME_SLOT ");
  ASSERT_NE(slot, std::string::npos);
  broken.erase(slot, broken.find('>', slot) + 1 - slot);  // a referenced slot goes
  std::string log;
  EXPECT_NE(Xmllint("broken", broken, &log), 0) << log;
}

// ---------------------------------------------------------------------------
// Real files.

class TwoPeopleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/twoPeople.anvil");
    PB_REQUIRE_SHARED_DATA("anvil/anvil-examples/mySpec.xml");
    Result<AnvilAnnotation> doc =
        AnvilAnnotation::Load(testing::SharedDataPath("anvil/anvil-examples/twoPeople.anvil"));
    ASSERT_TRUE(doc) << doc.error().ToString();
    Result<AnvilSpec> spec =
        AnvilSpec::Load(testing::SharedDataPath("anvil/anvil-examples/mySpec.xml"));
    ASSERT_TRUE(spec) << spec.error().ToString();
    doc_.emplace(std::move(*doc));
    spec_.emplace(std::move(*spec));
    Result<EafExport> out = WriteEaf(*doc_, &*spec_, Options(&skeleton_));
    ASSERT_TRUE(out) << out.error().ToString();
    out_ = std::move(*out);
    ASSERT_NO_FATAL_FAILURE(Index(out_.text, &eaf_));
    std::cout << "twoPeople: " << out_.tiers << " tiers, " << out_.annotations
              << " annotations, " << out_.ref_links << " ref links; warnings:\n"
              << Joined(out_.warnings);
  }
  // The track's first text attribute in spec order (the element tier value).
  std::string MainAttribute(const std::string& track) const {
    for (const AnvilAttributeSpec& a : spec_->FindTrack(track)->attributes) {
      if (a.valuetype.rfind("MultiLink", 0) != 0 && a.valuetype.rfind("ReciprocalLink", 0) != 0) {
        return a.name;
      }
    }
    return "";
  }
  // The annotation id of element `index` of `track` (found by its times).
  std::string IdOf(const std::string& track, int64_t index) {
    for (const AnvilTrackInfo& t : doc_->Tracks()) {
      if (t.name != track) continue;
      for (const AnvilElementInfo& e : t.elements) {
        if (e.index != index) continue;
        const Ann* a = t.type == "primarypoint"
                           ? eaf_.Find(track, Ms(*e.time_s), Ms(*e.time_s) + 1)
                           : eaf_.Find(track, Ms(*e.start_s), Ms(*e.end_s));
        return a ? a->id : "";
      }
    }
    return "";
  }

  const Skeleton skeleton_ = DefaultHumanoid();
  std::optional<AnvilAnnotation> doc_;
  std::optional<AnvilSpec> spec_;
  EafExport out_;
  Eaf eaf_;
};

TEST_F(TwoPeopleTest, ReadsBack) { ExpectReadsBack(out_.text, eaf_); }

TEST_F(TwoPeopleTest, ValidatesAgainstTheEaf30Schema) {
  PB_REQUIRE_SCHEMA_CHECK();
  ExpectValid("twoPeople", out_.text);
}

TEST_F(TwoPeopleTest, EveryTimedElementIsAnAnnotationWithItsValue) {
  size_t checked = 0;
  for (const AnvilTrackInfo& t : doc_->Tracks()) {
    if (t.type != "primary" && t.type != "primarypoint") continue;
    ASSERT_EQ(eaf_.tiers.count(t.name), 1u) << t.name;
    EXPECT_EQ(eaf_.by_tier[t.name].size(), t.elements.size()) << t.name;
    const std::string main = MainAttribute(t.name);
    const Result<std::vector<AnvilElementDetail>> details = doc_->ElementDetails(t.name);
    for (const AnvilElementDetail& e : *details) {
      const bool point = t.type == "primarypoint";
      const int64_t begin = Ms(point ? *e.info.time_s : *e.info.start_s);
      const int64_t end = point ? begin + 1 : Ms(*e.info.end_s);
      const Ann* a = eaf_.Find(t.name, begin, end);
      ASSERT_NE(a, nullptr) << t.name << " element " << e.info.index;
      std::string value;
      for (const AnvilAttributeValue& v : e.attributes) {
        if (v.name == main) value = v.text;
      }
      EXPECT_EQ(a->value, value) << t.name << " element " << e.info.index;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2u + 2u + 4u + 2u + 2u + 5u);  // words .. gesture phrase, beats
  // Group-qualified names stay as they are.
  EXPECT_EQ(eaf_.tiers.count("hands.left"), 1u);
  // The spec's span track "hands.right" has no elements: an empty tier.
  ASSERT_EQ(eaf_.tiers.count("hands.right"), 1u);
  EXPECT_TRUE(eaf_.by_tier["hands.right"].empty());
  EXPECT_EQ(eaf_.tiers.size(), 8u);  // 7 tracks with elements, hands.right
}

TEST_F(TwoPeopleTest, TheSubdivisionTilesItsParent) {
  EXPECT_STREQ(eaf_.tiers["subdiv"].attribute("PARENT_REF").value(), "gesture phrase");
  EXPECT_STREQ(eaf_.type_of("subdiv").attribute("CONSTRAINTS").value(), "Time_Subdivision");
  const Result<std::vector<AnvilElementDetail>> sub = doc_->ElementDetails("subdiv");
  ASSERT_TRUE(sub);
  ASSERT_EQ(sub->size(), 4u);
  const int64_t group = *(*sub)[0].group_ref;
  const Ann& parent = eaf_.by_id[IdOf("gesture phrase", group)];
  std::vector<int64_t> bounds{parent.begin_ms};
  for (size_t i = 1; i < sub->size(); ++i) bounds.push_back(Ms(*(*sub)[i].info.start_s));
  bounds.push_back(parent.end_ms);
  const std::vector<Ann>& children = eaf_.by_tier["subdiv"];
  ASSERT_EQ(children.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(children[i].begin_ms, bounds[i]);
    EXPECT_EQ(children[i].end_ms, bounds[i + 1]);
  }
  EXPECT_EQ(children.front().slot1, parent.slot1);
  EXPECT_EQ(children.back().slot2, parent.slot2);
  EXPECT_EQ(children[0].value, "stroke");
  EXPECT_EQ(children[2].value, "");  // element 2 has no attribute
  EXPECT_EQ(eaf_.CvValue("phaseType", children[1].cve_ref), "preparation");
}

TEST_F(TwoPeopleTest, ValueSetsAreVocabularies) {
  std::vector<std::string> phase_type = spec_->FindTrack("gesture phase")->attributes[0].values;
  EXPECT_EQ(eaf_.CvLabels("phaseType"), phase_type);
  EXPECT_EQ(eaf_.CvLabels("movement.type"), (std::vector<std::string>{"up", "down"}));
  EXPECT_EQ(eaf_.CvLabels("beats.intensity"), (std::vector<std::string>{"high", "low"}));
  const Ann& hold = eaf_.by_id[IdOf("gesture phase", 0)];
  EXPECT_EQ(hold.value, "hold");
  EXPECT_EQ(eaf_.CvValue("phaseType", hold.cve_ref), "hold");
}

TEST_F(TwoPeopleTest, MultiLinksAndTheSetBecomeReferenceLinks) {
  // Every <value-link> of the gesture phrases is one CROSS_REF_LINK from
  // the phrase to the linked element.
  const Result<std::vector<AnvilElementDetail>> phrases = doc_->ElementDetails("gesture phrase");
  ASSERT_TRUE(phrases);
  std::map<std::string, std::multiset<std::pair<std::string, std::string>>> expected;
  for (const AnvilElementDetail& e : *phrases) {
    for (const AnvilAttributeValue& v : e.attributes) {
      for (const AnvilValueLink& l : v.links) {
        if (l.track == "objects") continue;  // checked below
        expected["gesture phrase." + v.name].insert(
            {IdOf("gesture phrase", e.info.index), IdOf(l.track, l.index)});
      }
    }
  }
  ASSERT_EQ(expected.size(), 3u);  // word, segment, reference
  for (const auto& [name, pairs] : expected) {
    ASSERT_EQ(eaf_.link_sets.count(name), 1u) << name;
    std::multiset<std::pair<std::string, std::string>> got;
    for (pugi::xml_node l : eaf_.link_sets[name].children("CROSS_REF_LINK")) {
      const std::string ref2 = l.attribute("REF2").value();
      if (std::string(eaf_.links[ref2].name()) == "GROUP_REF_LINK") continue;
      got.insert({l.attribute("REF1").value(), ref2});
    }
    EXPECT_EQ(got, pairs) << name;
  }
  // objects[1] ("person 2") groups what it links to and what links to it.
  const pugi::xml_node objects = eaf_.link_sets["objects"];
  ASSERT_TRUE(objects);
  std::vector<pugi::xml_node> groups;
  for (pugi::xml_node g : objects.children("GROUP_REF_LINK")) groups.push_back(g);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_STREQ(groups[0].text().get(), "person 2");
  std::set<std::string> refs;
  std::istringstream ids(groups[0].attribute("REFS").value());
  for (std::string id; ids >> id;) refs.insert(id);
  const std::set<std::string> want{IdOf("movement", 0), IdOf("movement", 1),
                                   IdOf("gesture phrase", 1), IdOf("movement", 3)};
  EXPECT_EQ(refs, want);
  // gesture phrase 1's "reference" link to objects 1 targets the group.
  bool found = false;
  for (pugi::xml_node l : eaf_.link_sets["gesture phrase.reference"].children("CROSS_REF_LINK")) {
    found = found || (l.attribute("REF2").value() ==
                          std::string(groups[0].attribute("REF_LINK_ID").value()) &&
                      l.attribute("REF1").value() == IdOf("gesture phrase", 1));
  }
  EXPECT_TRUE(found);
  // objects[0] ("person 1") has no relation at all: left out, and said so.
  EXPECT_THAT(Joined(out_.warnings), HasSubstr("set \"objects\": element 0 is linked to nothing"));
}

TEST_F(TwoPeopleTest, WithoutTheSpecStillValid) {
  Result<EafExport> out = WriteEaf(*doc_, nullptr, Options(&skeleton_));
  ASSERT_TRUE(out);
  Eaf eaf;
  ASSERT_NO_FATAL_FAILURE(Index(out->text, &eaf));
  EXPECT_TRUE(eaf.cvs.empty());
  EXPECT_EQ(eaf.by_tier["subdiv"].size(), 4u);
  EXPECT_EQ(eaf.link_sets.count("gesture phrase.segment"), 1u);
  if (SchemaCheckUnavailable().empty()) ExpectValid("twoPeople-nospec", out->text);
}

TEST(EafWriterExample, TheRelativeMediaUrlLeadsFromWhereTheEafGoes) {
  Result<AnvilAnnotation> doc = AnvilAnnotation::Parse(testing::kSynthAnnotation, "synth.anvil");
  ASSERT_TRUE(doc) << doc.error().ToString();
  auto relative_url = [&](const std::string& eaf_dir) {
    EafExportOptions o;
    o.annotation_dir = "/data/anvil";
    o.eaf_dir = eaf_dir;
    Result<EafExport> out = WriteEaf(*doc, nullptr, o);
    EXPECT_TRUE(out) << out.error().ToString();
    Result<EafDocument> eaf = ReadEaf(out ? out->text : "", "out.eaf");
    EXPECT_TRUE(eaf);
    if (!eaf || eaf->media.empty()) return std::pair<std::string, std::string>();
    return std::pair(eaf->media[0].url, eaf->media[0].relative_url);
  };
  // ELAN resolves RELATIVE_MEDIA_URL against the EAF's own directory.
  EXPECT_EQ(relative_url("").first, "file:///data/anvil/clip%20one.mp4");
  EXPECT_EQ(relative_url("").second, "./clip%20one.mp4");
  EXPECT_EQ(relative_url("/data/anvil").second, "./clip%20one.mp4");
  EXPECT_EQ(relative_url("/data/elan").second, "../anvil/clip%20one.mp4");
  EXPECT_EQ(relative_url("/data/anvil/eaf").second, "../clip%20one.mp4");
  EXPECT_EQ(relative_url("/data/elan").first, "file:///data/anvil/clip%20one.mp4");
}

TEST(EafWriterExample, TheCoderIsTheAuthorUnlessTheCallerNamesOne) {
  Result<AnvilAnnotation> doc = AnvilAnnotation::Load(testing::SourcePath("examples/gestures.anvil"));
  ASSERT_TRUE(doc) << doc.error().ToString();
  ASSERT_EQ(doc->HeadInfo("coder"), "posebridge");
  EXPECT_EQ(doc->HeadInfo("encoding"), "UTF8");
  EXPECT_EQ(doc->HeadInfo("nothing"), "");
  EafExportOptions o;
  Result<EafExport> out = WriteEaf(*doc, nullptr, o);
  ASSERT_TRUE(out) << out.error().ToString();
  Result<EafDocument> eaf = ReadEaf(out->text, "out.eaf");
  ASSERT_TRUE(eaf) << eaf.error().ToString();
  EXPECT_EQ(eaf->author, "posebridge");
  o.author = "someone else";
  out = WriteEaf(*doc, nullptr, o);
  ASSERT_TRUE(out) << out.error().ToString();
  eaf = ReadEaf(out->text, "out.eaf");
  ASSERT_TRUE(eaf) << eaf.error().ToString();
  EXPECT_EQ(eaf->author, "someone else");
}

TEST(EafWriterExample, GestureKeyPosesBitForBit) {
  Result<AnvilAnnotation> doc = AnvilAnnotation::Load(testing::SourcePath("examples/gestures.anvil"));
  ASSERT_TRUE(doc) << doc.error().ToString();
  Result<AnvilSpec> spec = AnvilSpec::Load(testing::SourcePath("examples/gesture-spec.xml"));
  ASSERT_TRUE(spec) << spec.error().ToString();
  const Skeleton skeleton = DefaultHumanoid();
  Result<EafExport> out = WriteEaf(*doc, &*spec, Options(&skeleton));
  ASSERT_TRUE(out) << out.error().ToString();
  EXPECT_TRUE(out->warnings.empty()) << Joined(out->warnings);
  Eaf eaf;
  ASSERT_NO_FATAL_FAILURE(Index(out->text, &eaf));
  std::vector<KeyPose> keys;
  for (const AnvilTrackInfo& t : doc->Tracks()) {
    for (const AnvilElementInfo& e : t.elements) {
      Result<KeyPoseTrack> k = doc->ReadKeyPoses(skeleton, t.name, e.index);
      ASSERT_TRUE(k) << k.error().ToString();
      keys.insert(keys.end(), k->keys().begin(), k->keys().end());
      // The element itself, with its phase from the CV.
      ASSERT_NE(eaf.Find(t.name, Ms(*e.start_s), Ms(*e.end_s)), nullptr);
    }
  }
  const std::vector<Ann>& poses = eaf.by_tier["gesture.pose"];
  ASSERT_EQ(poses.size(), keys.size());
  ASSERT_GT(keys.size(), 2u);
  for (size_t k = 0; k < keys.size(); ++k) {
    EXPECT_EQ(poses[k].begin_ms, Ms(keys[k].time_s));
    EXPECT_EQ(poses[k].end_ms, poses[k].begin_ms + 1);
    const nlohmann::json j = nlohmann::json::parse(poses[k].value);
    EXPECT_EQ(j.at("t").get<double>(), keys[k].time_s);
    EXPECT_EQ(j.at("frame").get<int64_t>(), keys[k].frame);
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(j.at("root").at(static_cast<size_t>(a)).get<double>(),
                keys[k].pose.root_translation_m[a]);
    }
    for (int jt = 0; jt < skeleton.num_joints(); ++jt) {
      const nlohmann::json& q = j.at("joints").at(skeleton.name(jt));
      const Quat& want = keys[k].pose.local_rotations[static_cast<size_t>(jt)];
      EXPECT_EQ(q.at(0).get<double>(), want.w());
      EXPECT_EQ(q.at(1).get<double>(), want.x());
      EXPECT_EQ(q.at(2).get<double>(), want.y());
      EXPECT_EQ(q.at(3).get<double>(), want.z());
    }
  }
  EXPECT_STREQ(eaf.type_of("gesture").attribute("CONTROLLED_VOCABULARY_REF").value(),
               "phaseType");
  if (SchemaCheckUnavailable().empty()) ExpectValid("gestures", out->text);
}

// The convention the writer follows for Time_Subdivision (children share
// the parent's outer time slots) is ELAN's own: so it is in a file ELAN
// saved.
TEST(EafWriterConformance, ElanSharesOuterSlotsInTimeSubdivisions) {
  PB_REQUIRE_SHARED_DATA("elan/sppas-sample.eaf");
  Result<std::string> text = ReadFile(testing::SharedDataPath("elan/sppas-sample.eaf"));
  ASSERT_TRUE(text);
  Eaf eaf;
  ASSERT_NO_FATAL_FAILURE(Index(*text, &eaf));
  const std::vector<Ann>& units = eaf.by_tier["W-RGU"];
  const std::vector<Ann>& phases = eaf.by_tier["W-RGph"];
  ASSERT_FALSE(units.empty());
  ASSERT_FALSE(phases.empty());
  EXPECT_STREQ(eaf.type_of("W-RGph").attribute("CONSTRAINTS").value(), "Time_Subdivision");
  EXPECT_EQ(phases.front().slot1, units.front().slot1);
  for (size_t i = 1; i < phases.size(); ++i) {
    if (phases[i].begin_ms < units.front().end_ms) {
      EXPECT_EQ(phases[i].slot1, phases[i - 1].slot2);
    }
  }
}

}  // namespace
}  // namespace pb
