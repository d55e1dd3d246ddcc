// Tests for core/formats/eaf_reader.h.
//
// Fixtures: small EAF documents written here for each rule (unaligned slots,
// symbolic subdivisions, EAF 2.7 vocabularies, links, UTF-16) and for each
// error; and the real ELAN-saved ../shared/data/elan/sppas-sample.eaf
// (skipped with a message when absent), whose expected values are read from
// the file with plain pugixml here, never from the reader. The reader is
// also run on every document the EAF writer produces
// (tests/core/formats/eaf_writer_test.cc, "ReadsBack").
#include "core/formats/eaf_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <pugixml.hpp>
#include <string>
#include <vector>

#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using ::testing::HasSubstr;

// A document around `body` (time order, tiers, types, ... as given).
std::string Doc(const std::string& body, const std::string& header = "") {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<ANNOTATION_DOCUMENT AUTHOR=\"\" DATE=\"2026-12-23T00:00:00Z\" FORMAT=\"3.0\" "
         "VERSION=\"3.0\">\n"
         "<HEADER MEDIA_FILE=\"\" TIME_UNITS=\"milliseconds\">" +
         header + "</HEADER>\n" + body + "</ANNOTATION_DOCUMENT>\n";
}

const std::string kTypes =
    "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"free\" TIME_ALIGNABLE=\"true\"/>\n"
    "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"sub\" CONSTRAINTS=\"Time_Subdivision\" "
    "TIME_ALIGNABLE=\"true\"/>\n"
    "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"assoc\" CONSTRAINTS=\"Symbolic_Association\" "
    "TIME_ALIGNABLE=\"false\"/>\n"
    "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"split\" CONSTRAINTS=\"Symbolic_Subdivision\" "
    "TIME_ALIGNABLE=\"false\"/>\n";

std::string Aligned(const std::string& id, const std::string& s1, const std::string& s2,
                    const std::string& value = "", const std::string& extra = "") {
  return "<ANNOTATION><ALIGNABLE_ANNOTATION ANNOTATION_ID=\"" + id + "\" TIME_SLOT_REF1=\"" + s1 +
         "\" TIME_SLOT_REF2=\"" + s2 + "\"" + extra + "><ANNOTATION_VALUE>" + value +
         "</ANNOTATION_VALUE></ALIGNABLE_ANNOTATION></ANNOTATION>\n";
}

std::string Ref(const std::string& id, const std::string& ref, const std::string& value = "",
                const std::string& previous = "") {
  return "<ANNOTATION><REF_ANNOTATION ANNOTATION_ID=\"" + id + "\" ANNOTATION_REF=\"" + ref + "\"" +
         (previous.empty() ? "" : " PREVIOUS_ANNOTATION=\"" + previous + "\"") +
         "><ANNOTATION_VALUE>" + value + "</ANNOTATION_VALUE></REF_ANNOTATION></ANNOTATION>\n";
}

std::string Tier(const std::string& id, const std::string& type, const std::string& parent,
                 const std::string& annotations) {
  return "<TIER TIER_ID=\"" + id + "\" LINGUISTIC_TYPE_REF=\"" + type + "\"" +
         (parent.empty() ? "" : " PARENT_REF=\"" + parent + "\"") + ">\n" + annotations +
         "</TIER>\n";
}

// Slots ts1.. with the given times; a negative time leaves TIME_VALUE out.
std::string Slots(const std::vector<int64_t>& ms) {
  std::string out = "<TIME_ORDER>\n";
  for (size_t i = 0; i < ms.size(); ++i) {
    out += "<TIME_SLOT TIME_SLOT_ID=\"ts" + std::to_string(i + 1) + "\"";
    if (ms[i] >= 0) out += " TIME_VALUE=\"" + std::to_string(ms[i]) + "\"";
    out += "/>\n";
  }
  return out + "</TIME_ORDER>\n";
}

EafDocument Read(const std::string& text) {
  Result<EafDocument> doc = ReadEaf(text, "t.eaf");
  EXPECT_TRUE(doc) << doc.error().ToString();
  return doc ? std::move(*doc) : EafDocument{};
}

// The 1-based line of the first occurrence of `needle` in `text`.
int64_t LineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + std::count(text.begin(), text.begin() + static_cast<ptrdiff_t>(at), '\n');
}

TEST(EafReader, ReadsTiersAnnotationsAndTheHeader) {
  const std::string text =
      Doc(Slots({100, 900}) +
              Tier("speech", "free", "", Aligned("a1", "ts1", "ts2", "hello &amp; bye")) +
              Tier("gloss", "assoc", "speech", Ref("a2", "a1", "greeting")) + kTypes,
          "<MEDIA_DESCRIPTOR MEDIA_URL=\"file:///v.mp4\" RELATIVE_MEDIA_URL=\"./v.mp4\" "
          "MIME_TYPE=\"video/mp4\"/><PROPERTY NAME=\"lastUsedAnnotationId\">2</PROPERTY>");
  const EafDocument doc = Read(text);
  EXPECT_EQ(doc.format, "3.0");
  ASSERT_EQ(doc.media.size(), 1u);
  EXPECT_EQ(doc.media[0].url, "file:///v.mp4");
  EXPECT_EQ(doc.media[0].relative_url, "./v.mp4");
  EXPECT_EQ(doc.media[0].mime_type, "video/mp4");
  ASSERT_EQ(doc.properties.size(), 1u);
  EXPECT_EQ(doc.properties[0].name, "lastUsedAnnotationId");
  EXPECT_EQ(doc.properties[0].value, "2");
  ASSERT_EQ(doc.tiers.size(), 2u);
  const EafTier* speech = doc.FindTier("speech");
  ASSERT_NE(speech, nullptr);
  EXPECT_EQ(speech->constraint, EafConstraint::kNone);
  EXPECT_EQ(speech->line, LineOf(text, "<TIER TIER_ID=\"speech\""));
  ASSERT_EQ(speech->annotations.size(), 1u);
  const EafAnnotation& a1 = speech->annotations[0];
  EXPECT_EQ(a1.value, "hello & bye");
  EXPECT_EQ(a1.start_ms, 100);
  EXPECT_EQ(a1.end_ms, 900);
  EXPECT_TRUE(a1.start_aligned && a1.end_aligned);
  EXPECT_EQ(a1.line, LineOf(text, "ANNOTATION_ID=\"a1\""));
  const EafTier* gloss = doc.FindTier("gloss");
  ASSERT_NE(gloss, nullptr);
  EXPECT_EQ(gloss->parent, "speech");
  EXPECT_EQ(gloss->constraint, EafConstraint::kSymbolicAssociation);
  ASSERT_EQ(gloss->annotations.size(), 1u);
  EXPECT_FALSE(gloss->annotations[0].alignable);
  EXPECT_EQ(gloss->annotations[0].ref, "a1");
  EXPECT_EQ(gloss->annotations[0].start_ms, 100);
  EXPECT_EQ(gloss->annotations[0].end_ms, 900);
  EXPECT_EQ(doc.FindTier("nope"), nullptr);
  EXPECT_TRUE(doc.notes.empty());
}

// ELAN leaves the inner boundaries of a subdivision unaligned: they are
// spaced evenly between the aligned slots around them, per tier, and a child
// tier's chain then sees its parent's interpolated slots as known.
TEST(EafReader, UnalignedSlotsAreSpacedEvenlyAlongTheirTier) {
  // ts1=0 ts2=? ts3=? ts4=900 (parent a1 0..900 split in three), ts5=?
  // inside a2's first third (a2 0..300 -> a5 0..?, a6 ?..300).
  const std::string text = Doc(
      Slots({0, -1, -1, 900, -1}) + Tier("unit", "free", "", Aligned("a1", "ts1", "ts4")) +
      Tier(
          "phase", "sub", "unit",
          Aligned("a2", "ts1", "ts2") + Aligned("a3", "ts2", "ts3") + Aligned("a4", "ts3", "ts4")) +
      Tier("sub-phase", "sub", "phase", Aligned("a5", "ts1", "ts5") + Aligned("a6", "ts5", "ts2")) +
      kTypes);
  const EafDocument doc = Read(text);
  const EafTier* phase = doc.FindTier("phase");
  ASSERT_NE(phase, nullptr);
  ASSERT_EQ(phase->annotations.size(), 3u);
  EXPECT_EQ(phase->annotations[0].start_ms, 0);
  EXPECT_EQ(phase->annotations[0].end_ms, 300);
  EXPECT_EQ(phase->annotations[1].start_ms, 300);
  EXPECT_EQ(phase->annotations[1].end_ms, 600);
  EXPECT_EQ(phase->annotations[2].start_ms, 600);
  EXPECT_EQ(phase->annotations[2].end_ms, 900);
  EXPECT_TRUE(phase->annotations[0].start_aligned);
  EXPECT_FALSE(phase->annotations[0].end_aligned);
  EXPECT_FALSE(phase->annotations[1].start_aligned);
  EXPECT_TRUE(phase->annotations[2].end_aligned);
  const EafTier* sub = doc.FindTier("sub-phase");
  ASSERT_NE(sub, nullptr);
  ASSERT_EQ(sub->annotations.size(), 2u);
  EXPECT_EQ(sub->annotations[0].end_ms, 150);
  EXPECT_EQ(sub->annotations[1].start_ms, 150);
  EXPECT_EQ(sub->annotations[1].end_ms, 300);
}

// The runs follow TIME_ORDER, not the order the tier lists its annotations
// in (the schema does not require time order there); the list itself stays
// in document order.
TEST(EafReader, UnalignedSlotsFollowTimeOrderWhateverTheTiersOrder) {
  const std::string text = Doc(Slots({0, -1, -1, 300}) +
                               Tier("t", "free", "",
                                    Aligned("a1", "ts1", "ts2") + Aligned("a3", "ts3", "ts4") +
                                        Aligned("a2", "ts2", "ts3")) +
                               kTypes);
  const EafDocument doc = Read(text);
  ASSERT_EQ(doc.tiers.size(), 1u);
  const std::vector<EafAnnotation>& a = doc.tiers[0].annotations;
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].id, "a1");
  EXPECT_EQ(a[1].id, "a3");
  EXPECT_EQ(a[0].end_ms, 100);
  EXPECT_EQ(a[1].start_ms, 200);
  EXPECT_EQ(a[2].start_ms, 100);
  EXPECT_EQ(a[2].end_ms, 200);
  EXPECT_TRUE(doc.notes.empty());
}

// Nor does TIME_ORDER have to be in time order: the unaligned slots of two
// subdivided parents, listed last, are still spaced within their parents.
TEST(EafReader, UnalignedSlotsListedOutOfTimeOrder) {
  const std::string text =
      Doc(Slots({0, 100, 200, 300, -1, -1}) +
          Tier("p", "free", "", Aligned("a1", "ts1", "ts2") + Aligned("a2", "ts3", "ts4")) +
          Tier("c", "sub", "p",
               Aligned("c1", "ts1", "ts5") + Aligned("c2", "ts5", "ts2") +
                   Aligned("c3", "ts3", "ts6") + Aligned("c4", "ts6", "ts4")) +
          kTypes);
  const EafDocument doc = Read(text);
  const EafTier* c = doc.FindTier("c");
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(c->annotations.size(), 4u);
  EXPECT_EQ(c->annotations[0].end_ms, 50);
  EXPECT_EQ(c->annotations[1].start_ms, 50);
  EXPECT_EQ(c->annotations[2].end_ms, 250);
  EXPECT_EQ(c->annotations[3].start_ms, 250);
  EXPECT_TRUE(doc.notes.empty()) << doc.notes.front();
}

// A zero-length annotation inside a run counts its one slot once.
TEST(EafReader, AZeroLengthAnnotationInARun) {
  const std::string text = Doc(Slots({0, -1, 100}) +
                               Tier("t", "free", "",
                                    Aligned("a1", "ts1", "ts2") + Aligned("a2", "ts2", "ts2") +
                                        Aligned("a3", "ts2", "ts3")) +
                               kTypes);
  const EafDocument doc = Read(text);
  ASSERT_EQ(doc.tiers.size(), 1u);
  const std::vector<EafAnnotation>& a = doc.tiers[0].annotations;
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].end_ms, 50);
  EXPECT_EQ(a[1].start_ms, 50);
  EXPECT_EQ(a[1].end_ms, 50);
  EXPECT_EQ(a[2].start_ms, 50);
}

TEST(EafReader, AnUnalignedSlotWithoutAnAlignedNeighbourIsNoted) {
  const std::string text =
      Doc(Slots({100, -1}) + Tier("t", "free", "", Aligned("a1", "ts1", "ts2")) + kTypes);
  const EafDocument doc = Read(text);
  ASSERT_EQ(doc.tiers.size(), 1u);
  EXPECT_EQ(doc.tiers[0].annotations[0].end_ms, 100);
  ASSERT_EQ(doc.notes.size(), 1u);
  EXPECT_THAT(doc.notes[0], HasSubstr("t.eaf:" + std::to_string(LineOf(text, "\"ts2\""))));
  EXPECT_THAT(doc.notes[0], HasSubstr("\"ts2\" has no time"));
}

// Symbolic subdivision: the parent's interval split evenly, in the
// PREVIOUS_ANNOTATION order, whatever the document order.
TEST(EafReader, SymbolicSubdivisionsFollowTheirPreviousAnnotationChain) {
  const std::string text =
      Doc(Slots({1000, 1900, 2000, 2100}) +
          Tier("words", "free", "", Aligned("w1", "ts1", "ts2") + Aligned("w2", "ts3", "ts4")) +
          Tier("morphs", "split", "words",
               Ref("m3", "w1", "c", "m2") + Ref("m1", "w1", "a") + Ref("m2", "w1", "b", "m1") +
                   Ref("m4", "w2", "only")) +
          Tier("gloss", "assoc", "morphs", Ref("g1", "m3", "third")) + kTypes);
  const EafDocument doc = Read(text);
  const EafTier* morphs = doc.FindTier("morphs");
  ASSERT_NE(morphs, nullptr);
  ASSERT_EQ(morphs->annotations.size(), 4u);
  const std::vector<std::string> order = {morphs->annotations[0].id, morphs->annotations[1].id,
                                          morphs->annotations[2].id, morphs->annotations[3].id};
  EXPECT_EQ(order, (std::vector<std::string>{"m1", "m2", "m3", "m4"}));
  EXPECT_EQ(morphs->annotations[0].start_ms, 1000);
  EXPECT_EQ(morphs->annotations[0].end_ms, 1300);
  EXPECT_EQ(morphs->annotations[1].start_ms, 1300);
  EXPECT_EQ(morphs->annotations[1].end_ms, 1600);
  EXPECT_EQ(morphs->annotations[2].start_ms, 1600);
  EXPECT_EQ(morphs->annotations[2].end_ms, 1900);
  EXPECT_TRUE(morphs->annotations[0].start_aligned);
  EXPECT_FALSE(morphs->annotations[0].end_aligned);
  EXPECT_TRUE(morphs->annotations[2].end_aligned);
  EXPECT_EQ(morphs->annotations[3].start_ms, 2000);
  EXPECT_EQ(morphs->annotations[3].end_ms, 2100);
  // The association below follows the reordered subdivision.
  const EafTier* gloss = doc.FindTier("gloss");
  ASSERT_NE(gloss, nullptr);
  EXPECT_EQ(gloss->annotations[0].start_ms, 1600);
  EXPECT_EQ(gloss->annotations[0].end_ms, 1900);
}

TEST(EafReader, VocabulariesOfEaf27AndMultilingualOnes) {
  const std::string text = Doc(
      Slots({0, 10}) +
      Tier("phase", "phases", "", Aligned("a1", "ts1", "ts2", "stroke", " CVE_REF=\"cve2\"")) +
      "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"phases\" CONTROLLED_VOCABULARY_REF=\"ml\"/>\n"
      "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"old\" CONTROLLED_VOCABULARY_REF=\"v27\"/>\n"
      "<CONTROLLED_VOCABULARY CV_ID=\"v27\" DESCRIPTION=\"old style\">"
      "<CV_ENTRY DESCRIPTION=\"getting ready\">prep</CV_ENTRY><CV_ENTRY>hold</CV_ENTRY>"
      "</CONTROLLED_VOCABULARY>\n"
      "<CONTROLLED_VOCABULARY CV_ID=\"ml\"><DESCRIPTION LANG_REF=\"eng\">phases</DESCRIPTION>"
      "<CV_ENTRY_ML CVE_ID=\"cve1\"><CVE_VALUE LANG_REF=\"eng\">prep</CVE_VALUE>"
      "<CVE_VALUE LANG_REF=\"nld\" DESCRIPTION=\"voorbereiding\">voorb</CVE_VALUE></CV_ENTRY_ML>"
      "<CV_ENTRY_ML CVE_ID=\"cve2\"><CVE_VALUE LANG_REF=\"eng\">stroke</CVE_VALUE></CV_ENTRY_ML>"
      "</CONTROLLED_VOCABULARY>\n"
      "<CONTROLLED_VOCABULARY CV_ID=\"ext\" EXT_REF=\"er1\"/>\n");
  const EafDocument doc = Read(text);
  ASSERT_EQ(doc.vocabularies.size(), 3u);
  const EafVocabulary* v27 = doc.FindVocabulary("v27");
  ASSERT_NE(v27, nullptr);
  EXPECT_EQ(v27->description, "old style");
  ASSERT_EQ(v27->entries.size(), 2u);
  EXPECT_EQ(v27->entries[0].value, "prep");
  EXPECT_EQ(v27->entries[0].values[0].description, "getting ready");
  EXPECT_EQ(v27->entries[1].value, "hold");
  const EafVocabulary* ml = doc.FindVocabulary("ml");
  ASSERT_NE(ml, nullptr);
  EXPECT_EQ(ml->description, "phases");
  ASSERT_EQ(ml->entries.size(), 2u);
  EXPECT_EQ(ml->entries[0].id, "cve1");
  EXPECT_EQ(ml->entries[0].value, "prep");
  ASSERT_EQ(ml->entries[0].values.size(), 2u);
  EXPECT_EQ(ml->entries[0].values[1].language, "nld");
  EXPECT_EQ(ml->entries[0].values[1].value, "voorb");
  EXPECT_EQ(ml->entries[0].values[1].description, "voorbereiding");
  const EafVocabulary* ext = doc.FindVocabulary("ext");
  ASSERT_NE(ext, nullptr);
  EXPECT_TRUE(ext->external);
  ASSERT_EQ(doc.notes.size(), 1u);
  EXPECT_THAT(doc.notes[0], HasSubstr("\"ext\" is external"));
  EXPECT_EQ(doc.tiers[0].vocabulary, "ml");
  EXPECT_EQ(doc.tiers[0].annotations[0].cve_ref, "cve2");
}

TEST(EafReader, ReferenceLinkSets) {
  const std::string text = Doc(
      Slots({0, 10, 20}) +
      Tier("t", "free", "", Aligned("a1", "ts1", "ts2") + Aligned("a2", "ts2", "ts3")) + kTypes +
      "<REF_LINK_SET LINK_SET_ID=\"ls1\" LINK_SET_NAME=\"t.links\">"
      "<CROSS_REF_LINK REF_LINK_ID=\"rl1\" REF1=\"a1\" REF2=\"a2\" "
      "DIRECTIONALITY=\"unidirectional\" "
      "REF_TYPE=\"MultiLink\">why</CROSS_REF_LINK>"
      "<GROUP_REF_LINK REF_LINK_ID=\"rl2\" REF_LINK_NAME=\"S[0]\" REFS=\" a1  a2\trl1 \">g"
      "</GROUP_REF_LINK></REF_LINK_SET>\n");
  const EafDocument doc = Read(text);
  ASSERT_EQ(doc.link_sets.size(), 1u);
  const EafRefLinkSet& set = doc.link_sets[0];
  EXPECT_EQ(set.id, "ls1");
  EXPECT_EQ(set.name, "t.links");
  ASSERT_EQ(set.links.size(), 2u);
  EXPECT_FALSE(set.links[0].group);
  EXPECT_EQ(set.links[0].ref1, "a1");
  EXPECT_EQ(set.links[0].ref2, "a2");
  EXPECT_EQ(set.links[0].directionality, "unidirectional");
  EXPECT_EQ(set.links[0].type, "MultiLink");
  EXPECT_EQ(set.links[0].value, "why");
  EXPECT_TRUE(set.links[1].group);
  EXPECT_EQ(set.links[1].name, "S[0]");
  EXPECT_EQ(set.links[1].refs, (std::vector<std::string>{"a1", "a2", "rl1"}));
}

// ELAN saves UTF-8; a UTF-16 file with a byte-order mark reads the same.
TEST(EafReader, Utf16WithAByteOrderMarkReadsTheSame) {
  const std::string text =
      Doc(Slots({0, 10}) +
          Tier("t\xC3\xA9", "free", "", Aligned("a1", "ts1", "ts2", "\xE2\x86\x92")) + kTypes);
  std::string utf16 = "\xFE\xFF";
  for (size_t i = 0; i < text.size();) {
    // The text is ASCII but for two code points of at most three bytes.
    const auto byte = [&text](size_t k) -> uint32_t { return static_cast<unsigned char>(text[k]); };
    uint32_t cp = byte(i);
    size_t n = 1;
    if (cp >= 0xE0u) {
      cp = ((cp & 0x0Fu) << 12) | ((byte(i + 1) & 0x3Fu) << 6) | (byte(i + 2) & 0x3Fu);
      n = 3;
    } else if (cp >= 0xC0u) {
      cp = ((cp & 0x1Fu) << 6) | (byte(i + 1) & 0x3Fu);
      n = 2;
    }
    utf16 += static_cast<char>(cp >> 8);
    utf16 += static_cast<char>(cp & 0xFF);
    i += n;
  }
  const EafDocument doc = Read(utf16);
  ASSERT_EQ(doc.tiers.size(), 1u);
  EXPECT_EQ(doc.tiers[0].id, "t\xC3\xA9");
  EXPECT_EQ(doc.tiers[0].annotations[0].value, "\xE2\x86\x92");
}

// Each broken document fails with its own message, at the element's line.
struct BadCase {
  const char* name;
  std::string text;
  ErrorCode code;
  std::string message;  // a part of the message
  std::string at;       // text on the line the error names ("" for none)
};

std::vector<BadCase> BadCases() {
  const std::string slots = Slots({0, 100, 200});
  const std::string free_tier = Tier("t", "free", "", Aligned("a1", "ts1", "ts2"));
  return {
      {"NotEaf", "<?xml version=\"1.0\"?>\n<annotation/>\n", ErrorCode::kParse,
       "the root element is <annotation>, not <ANNOTATION_DOCUMENT>", "<annotation/>"},
      {"MalformedXml", Doc(slots + "<TIER>"), ErrorCode::kParse, "", ""},
      {"FrameUnits",
       "<ANNOTATION_DOCUMENT><HEADER TIME_UNITS=\"PAL-frames\"/></ANNOTATION_DOCUMENT>",
       ErrorCode::kUnsupported, "TIME_UNITS=\"PAL-frames\": posebridge reads times in milliseconds",
       "<HEADER"},
      {"BadTimeValue",
       Doc("<TIME_ORDER>\n<TIME_SLOT TIME_SLOT_ID=\"ts1\" TIME_VALUE=\"-5\"/>\n</TIME_ORDER>"),
       ErrorCode::kParse, "time slot \"ts1\": TIME_VALUE=\"-5\" is not a whole number", "\"ts1\""},
      {"DuplicateSlot",
       Doc("<TIME_ORDER>\n<TIME_SLOT TIME_SLOT_ID=\"ts1\"/>\n<TIME_SLOT TIME_SLOT_ID=\"ts1\" "
           "TIME_VALUE=\"4\"/>\n</TIME_ORDER>"),
       ErrorCode::kParse, "time slot \"ts1\" is declared twice", "TIME_VALUE=\"4\""},
      {"UnknownSlot", Doc(slots + Tier("t", "free", "", Aligned("a1", "ts1", "ts9")) + kTypes),
       ErrorCode::kNotFound, "annotation \"a1\": TIME_SLOT_REF2=\"ts9\" names no <TIME_SLOT>",
       "\"a1\""},
      {"UnknownType", Doc(slots + Tier("t", "nope", "", "")), ErrorCode::kNotFound,
       "tier \"t\": LINGUISTIC_TYPE_REF=\"nope\" names no <LINGUISTIC_TYPE>", "<TIER"},
      {"UnknownConstraint",
       Doc("<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"x\" CONSTRAINTS=\"Sideways\"/>\n"),
       ErrorCode::kUnsupported, "linguistic type \"x\": CONSTRAINTS=\"Sideways\" is none of",
       "Sideways"},
      {"UnknownVocabulary",
       Doc("<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"x\" CONTROLLED_VOCABULARY_REF=\"cv\"/>\n"),
       ErrorCode::kNotFound, "CONTROLLED_VOCABULARY_REF=\"cv\" names no <CONTROLLED_VOCABULARY>",
       "LINGUISTIC_TYPE_ID=\"x\""},
      {"DuplicateTier", Doc(slots + free_tier + Tier("t", "free", "", "") + kTypes),
       ErrorCode::kParse, "tier \"t\" is declared twice",
       "<TIER TIER_ID=\"t\" LINGUISTIC_TYPE_REF=\"free\">\n</TIER>"},
      {"UnknownParent", Doc(slots + Tier("c", "assoc", "p", "") + kTypes), ErrorCode::kNotFound,
       "tier \"c\": PARENT_REF=\"p\" names no <TIER>", "<TIER"},
      {"ParentCycle",
       Doc(slots + Tier("a", "assoc", "b", "") + Tier("b", "assoc", "c", "") +
           Tier("c", "assoc", "a", "") + kTypes),
       ErrorCode::kParse, "tier \"a\": its PARENT_REFs form a cycle back to it",
       "<TIER TIER_ID=\"a\""},
      {"DuplicateAnnotation",
       Doc(slots +
           Tier("t", "free", "", Aligned("a1", "ts1", "ts2") + Aligned("a1", "ts2", "ts3")) +
           kTypes),
       ErrorCode::kParse, "annotation \"a1\" is declared twice", "TIME_SLOT_REF1=\"ts2\""},
      {"EndBeforeStart", Doc(slots + Tier("t", "free", "", Aligned("a1", "ts3", "ts2")) + kTypes),
       ErrorCode::kParse,
       "annotation \"a1\" ends (\"ts2\", 100 ms) before it starts (\"ts3\", 200 ms)", "\"a1\""},
      {"RefOnIndependentTier",
       Doc(slots + free_tier + Tier("u", "free", "", Ref("a2", "a1")) + kTypes), ErrorCode::kParse,
       "annotation \"a2\" is a <REF_ANNOTATION> on tier \"u\", which has no PARENT_REF", "\"a2\""},
      {"RefToNothing", Doc(slots + free_tier + Tier("g", "assoc", "t", Ref("a2", "a9")) + kTypes),
       ErrorCode::kNotFound, "annotation \"a2\": ANNOTATION_REF=\"a9\" names no annotation",
       "\"a2\""},
      {"RefNotIntoParent",
       Doc(slots + free_tier + Tier("u", "free", "", Aligned("a3", "ts2", "ts3")) +
           Tier("g", "assoc", "t", Ref("a2", "a3")) + kTypes),
       ErrorCode::kParse,
       "annotation \"a2\" refers to \"a3\" on tier \"u\", not on its parent tier \"t\"", "\"a2\""},
      {"TwoFirsts",
       Doc(slots + free_tier + Tier("s", "split", "t", Ref("m1", "a1") + Ref("m2", "a1")) + kTypes),
       ErrorCode::kParse, "annotation \"m2\" and \"m1\" both come first under \"a1\"", "\"m2\""},
      {"PreviousElsewhere",
       Doc(slots + free_tier +
           Tier("s", "split", "t", Ref("m1", "a1") + Ref("m2", "a1", "", "a1")) + kTypes),
       ErrorCode::kNotFound,
       "annotation \"m2\": PREVIOUS_ANNOTATION=\"a1\" names no annotation under", "\"m2\""},
      {"PreviousUnderAnotherParent",
       Doc(slots +
           Tier("t", "free", "", Aligned("a1", "ts1", "ts2") + Aligned("a2", "ts2", "ts3")) +
           Tier("s", "split", "t", Ref("m1", "a1") + Ref("m2", "a2") + Ref("m3", "a2", "", "m1")) +
           kTypes),
       ErrorCode::kNotFound,
       "annotation \"m3\": PREVIOUS_ANNOTATION=\"m1\" names no annotation under \"a2\"",
       "ANNOTATION_ID=\"m3\""},
      {"BranchingChain",
       Doc(slots + free_tier +
           Tier("s", "split", "t",
                Ref("m1", "a1") + Ref("m2", "a1", "", "m1") + Ref("m3", "a1", "", "m1")) +
           kTypes),
       ErrorCode::kParse, "annotation \"m3\" and \"m2\" both follow \"m1\"", "\"m3\""},
      {"ChainLoop",
       Doc(slots + free_tier +
           Tier("s", "split", "t",
                Ref("m1", "a1") + Ref("m2", "a1", "", "m3") + Ref("m3", "a1", "", "m2")) +
           kTypes),
       ErrorCode::kParse, "form no single chain from a first one", "ANNOTATION_ID=\"m2\""},
      {"CveRefWithoutVocabulary",
       Doc(slots + Tier("t", "free", "", Aligned("a1", "ts1", "ts2", "", " CVE_REF=\"c1\"")) +
           kTypes),
       ErrorCode::kNotFound, "annotation \"a1\": CVE_REF=\"c1\", but tier \"t\" has no controlled",
       "\"a1\""},
      {"CveRefToNoEntry",
       Doc(slots + Tier("t", "v", "", Aligned("a1", "ts1", "ts2", "", " CVE_REF=\"c9\"")) +
           "<LINGUISTIC_TYPE LINGUISTIC_TYPE_ID=\"v\" CONTROLLED_VOCABULARY_REF=\"cv\"/>\n"
           "<CONTROLLED_VOCABULARY CV_ID=\"cv\"><CV_ENTRY_ML CVE_ID=\"c1\"><CVE_VALUE "
           "LANG_REF=\"und\">x</CVE_VALUE></CV_ENTRY_ML></CONTROLLED_VOCABULARY>\n"),
       ErrorCode::kNotFound, "CVE_REF=\"c9\" names no entry of controlled vocabulary \"cv\"",
       "\"a1\""},
      {"DuplicateEntry",
       Doc("<CONTROLLED_VOCABULARY CV_ID=\"cv\">\n<CV_ENTRY_ML CVE_ID=\"c1\"><CVE_VALUE "
           "LANG_REF=\"und\">x</CVE_VALUE></CV_ENTRY_ML>\n<CV_ENTRY_ML CVE_ID=\"c1\"><CVE_VALUE "
           "LANG_REF=\"und\">y</CVE_VALUE></CV_ENTRY_ML></CONTROLLED_VOCABULARY>\n"),
       ErrorCode::kParse, "controlled vocabulary \"cv\": entry \"c1\" is declared twice", ">y<"},
      {"LinkToNothing",
       Doc(slots + free_tier + kTypes +
           "<REF_LINK_SET LINK_SET_ID=\"s\">\n<CROSS_REF_LINK REF_LINK_ID=\"r1\" REF1=\"a1\" "
           "REF2=\"a7\"/>\n</REF_LINK_SET>\n"),
       ErrorCode::kNotFound, "link \"r1\": REF2 \"a7\" names no annotation or link", "\"r1\""},
      {"GroupLinkToNothing",
       Doc(slots + free_tier + kTypes +
           "<REF_LINK_SET LINK_SET_ID=\"s\">\n<GROUP_REF_LINK REF_LINK_ID=\"r1\" REFS=\"a1 "
           "zz\"/>\n</REF_LINK_SET>\n"),
       ErrorCode::kNotFound, "link \"r1\": REFS \"zz\" names no annotation or link", "\"r1\""},
      {"LinkIdIsAnAnnotationId",
       Doc(slots + free_tier + kTypes +
           "<REF_LINK_SET LINK_SET_ID=\"s\">\n<GROUP_REF_LINK REF_LINK_ID=\"a1\" "
           "REFS=\"a1\"/>\n</REF_LINK_SET>\n"),
       ErrorCode::kParse, "REF_LINK_ID=\"a1\" is used twice", "REF_LINK_ID=\"a1\""},
  };
}

class EafReaderBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(EafReaderBadInput, FailsWithALocatedMessage) {
  const BadCase& c = GetParam();
  Result<EafDocument> doc = ReadEaf(c.text, "bad.eaf");
  ASSERT_FALSE(doc) << c.name;
  EXPECT_EQ(doc.error().code, c.code) << doc.error().ToString();
  EXPECT_EQ(doc.error().file, "bad.eaf");
  EXPECT_THAT(doc.error().message, HasSubstr(c.message));
  EXPECT_GT(doc.error().line, 0) << doc.error().ToString();
  if (!c.at.empty()) {
    EXPECT_EQ(doc.error().line, LineOf(c.text, c.at)) << doc.error().ToString();
    EXPECT_FALSE(doc.error().element_path.empty()) << doc.error().ToString();
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, EafReaderBadInput, ::testing::ValuesIn(BadCases()),
                         [](const ::testing::TestParamInfo<BadCase>& c) {
                           return std::string(c.param.name);
                         });

TEST(EafReader, LoadNamesAMissingFile) {
  Result<EafDocument> doc = LoadEaf("/nonexistent/x.eaf");
  ASSERT_FALSE(doc);
  EXPECT_EQ(doc.error().code, ErrorCode::kNotFound);
  EXPECT_THAT(doc.error().ToString(), HasSubstr("/nonexistent/x.eaf"));
}

// A chain of 100,000 tiers, each the parent of the next, listed child
// first: no recursion (a stack overflow) and no walk per tier.
TEST(EafReader, DeeplyNestedTiersRead) {
  constexpr int kTiers = 100000;
  std::string tiers;
  for (int i = kTiers - 1; i >= 1; --i) {
    tiers += "<TIER TIER_ID=\"t" + std::to_string(i) +
             "\" LINGUISTIC_TYPE_REF=\"assoc\" "
             "PARENT_REF=\"t" +
             std::to_string(i - 1) + "\"/>\n";
  }
  tiers += "<TIER TIER_ID=\"t0\" LINGUISTIC_TYPE_REF=\"free\"/>\n";
  const EafDocument doc = Read(Doc(tiers + kTypes));
  ASSERT_EQ(doc.tiers.size(), static_cast<size_t>(kTiers));
  EXPECT_EQ(doc.tiers.front().parent, "t" + std::to_string(kTiers - 2));
}

// The fuzz target's seeds (tests/fuzz/seeds: one written by hand, one by
// `posebridge export examples/gestures.anvil --eaf`) read, so the fuzzer
// starts from documents that get past the first error.
TEST(EafReader, TheFuzzSeedsRead) {
  size_t seeds = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(testing::SourcePath("tests/fuzz/seeds"))) {
    if (entry.path().extension() != ".eaf") continue;
    ++seeds;
    Result<EafDocument> doc = LoadEaf(entry.path().string());
    ASSERT_TRUE(doc) << doc.error().ToString();
    EXPECT_FALSE(doc->tiers.empty()) << entry.path();
  }
  EXPECT_GE(seeds, 2u);
}

// ---------------------------------------------------------------------------
// The real ELAN file. Expected values come from the file through pugixml.

class SppasSampleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(path_)) {
      GTEST_SKIP() << "conformance data not found: " << path_ << " (skipped)";
    }
    ASSERT_TRUE(xml_.load_file(path_.c_str()));
    Result<EafDocument> doc = LoadEaf(path_);
    ASSERT_TRUE(doc) << doc.error().ToString();
    doc_ = std::move(*doc);
    const pugi::xml_node root = xml_.child("ANNOTATION_DOCUMENT");
    for (pugi::xml_node s : root.child("TIME_ORDER").children("TIME_SLOT")) {
      if (s.attribute("TIME_VALUE")) {
        slots_[s.attribute("TIME_SLOT_ID").value()] = s.attribute("TIME_VALUE").as_llong();
      }
    }
  }
  const std::string path_ = testing::SharedDataPath("elan/sppas-sample.eaf");
  pugi::xml_document xml_;
  EafDocument doc_;
  std::map<std::string, int64_t> slots_;
};

TEST_F(SppasSampleTest, EveryTierAndAnnotationAsInTheFile) {
  const pugi::xml_node root = xml_.child("ANNOTATION_DOCUMENT");
  EXPECT_EQ(doc_.format, root.attribute("FORMAT").value());
  std::vector<pugi::xml_node> tiers;
  for (pugi::xml_node t : root.children("TIER")) tiers.push_back(t);
  ASSERT_EQ(doc_.tiers.size(), tiers.size());
  size_t alignable = 0, referring = 0;
  for (size_t i = 0; i < tiers.size(); ++i) {
    const EafTier& tier = doc_.tiers[i];
    EXPECT_EQ(tier.id, tiers[i].attribute("TIER_ID").value());
    EXPECT_EQ(tier.parent, tiers[i].attribute("PARENT_REF").value());
    const pugi::xml_node type = root.find_child_by_attribute(
        "LINGUISTIC_TYPE", "LINGUISTIC_TYPE_ID", tiers[i].attribute("LINGUISTIC_TYPE_REF").value());
    EXPECT_EQ(EafConstraintName(tier.constraint), type.attribute("CONSTRAINTS").value());
    EXPECT_EQ(tier.vocabulary, type.attribute("CONTROLLED_VOCABULARY_REF").value());
    std::map<std::string, pugi::xml_node> in_file;
    for (pugi::xml_node a : tiers[i].children("ANNOTATION")) {
      const pugi::xml_node inner = a.first_child();
      in_file[inner.attribute("ANNOTATION_ID").value()] = inner;
    }
    ASSERT_EQ(tier.annotations.size(), in_file.size()) << tier.id;
    for (const EafAnnotation& a : tier.annotations) {
      const pugi::xml_node inner = in_file.at(a.id);
      EXPECT_EQ(a.value, inner.child("ANNOTATION_VALUE").text().get()) << a.id;
      EXPECT_EQ(a.alignable, std::string_view(inner.name()) == "ALIGNABLE_ANNOTATION");
      if (a.alignable) {
        ++alignable;
        const auto s1 = slots_.find(inner.attribute("TIME_SLOT_REF1").value());
        const auto s2 = slots_.find(inner.attribute("TIME_SLOT_REF2").value());
        EXPECT_EQ(a.start_aligned, s1 != slots_.end()) << a.id;
        EXPECT_EQ(a.end_aligned, s2 != slots_.end()) << a.id;
        if (s1 != slots_.end()) {
          EXPECT_EQ(a.start_ms, s1->second) << a.id;
        }
        if (s2 != slots_.end()) {
          EXPECT_EQ(a.end_ms, s2->second) << a.id;
        }
      } else {
        ++referring;
        EXPECT_EQ(a.ref, inner.attribute("ANNOTATION_REF").value());
      }
    }
  }
  // What SOURCES.md counts.
  EXPECT_EQ(alignable, xml_.select_nodes("//ALIGNABLE_ANNOTATION").size());
  EXPECT_EQ(referring, xml_.select_nodes("//REF_ANNOTATION").size());
  EXPECT_GT(referring, 0u);
  ASSERT_EQ(doc_.media.size(), 2u);
  EXPECT_FALSE(doc_.media[1].extracted_from.empty());
}

// Symbolic associations have the times of the annotation they refer to.
TEST_F(SppasSampleTest, AssociationsHaveTheirParentsTimes) {
  std::map<std::string, const EafAnnotation*> by_id;
  for (const EafTier& t : doc_.tiers) {
    for (const EafAnnotation& a : t.annotations) by_id[a.id] = &a;
  }
  size_t checked = 0;
  for (const EafTier& t : doc_.tiers) {
    if (t.constraint != EafConstraint::kSymbolicAssociation) continue;
    for (const EafAnnotation& a : t.annotations) {
      const EafAnnotation* parent = by_id.at(a.ref);
      EXPECT_EQ(a.start_ms, parent->start_ms) << a.id;
      EXPECT_EQ(a.end_ms, parent->end_ms) << a.id;
      ++checked;
    }
  }
  EXPECT_EQ(checked, xml_.select_nodes("//REF_ANNOTATION").size());
}

// The file's one unaligned slot lies between two aligned ones on its tier's
// chain of words: it gets their midpoint.
TEST_F(SppasSampleTest, TheUnalignedSlotGetsTheMidpointOfItsNeighbours) {
  const pugi::xpath_node_set unaligned = xml_.select_nodes("//TIME_SLOT[not(@TIME_VALUE)]");
  ASSERT_EQ(unaligned.size(), 1u);
  const std::string id = unaligned.first().node().attribute("TIME_SLOT_ID").value();
  const pugi::xml_node ending =
      xml_.select_node(("//ALIGNABLE_ANNOTATION[@TIME_SLOT_REF2='" + id + "']").c_str()).node();
  const pugi::xml_node starting =
      xml_.select_node(("//ALIGNABLE_ANNOTATION[@TIME_SLOT_REF1='" + id + "']").c_str()).node();
  ASSERT_TRUE(ending && starting);
  const int64_t before = slots_.at(ending.attribute("TIME_SLOT_REF1").value());
  const int64_t after = slots_.at(starting.attribute("TIME_SLOT_REF2").value());
  const std::string tier = ending.parent().parent().attribute("TIER_ID").value();
  const EafTier* t = doc_.FindTier(tier);
  ASSERT_NE(t, nullptr);
  int found = 0;
  for (const EafAnnotation& a : t->annotations) {
    if (a.id == ending.attribute("ANNOTATION_ID").value()) {
      EXPECT_EQ(a.end_ms, (before + after) / 2);
      EXPECT_FALSE(a.end_aligned);
      ++found;
    }
    if (a.id == starting.attribute("ANNOTATION_ID").value()) {
      EXPECT_EQ(a.start_ms, (before + after) / 2);
      EXPECT_FALSE(a.start_aligned);
      ++found;
    }
  }
  EXPECT_EQ(found, 2);
  EXPECT_TRUE(doc_.notes.empty());
}

TEST_F(SppasSampleTest, MultilingualVocabularies) {
  const pugi::xml_node root = xml_.child("ANNOTATION_DOCUMENT");
  std::vector<pugi::xml_node> cvs;
  for (pugi::xml_node c : root.children("CONTROLLED_VOCABULARY")) cvs.push_back(c);
  ASSERT_EQ(doc_.vocabularies.size(), cvs.size());
  for (size_t i = 0; i < cvs.size(); ++i) {
    const EafVocabulary& v = doc_.vocabularies[i];
    EXPECT_EQ(v.id, cvs[i].attribute("CV_ID").value());
    std::vector<std::string> ids, values;
    for (pugi::xml_node e : cvs[i].children("CV_ENTRY_ML")) {
      ids.push_back(e.attribute("CVE_ID").value());
      values.push_back(e.child("CVE_VALUE").text().get());
    }
    std::vector<std::string> read_ids, read_values;
    for (const EafVocabularyEntry& e : v.entries) {
      read_ids.push_back(e.id);
      read_values.push_back(e.value);
      ASSERT_FALSE(e.values.empty());
      EXPECT_EQ(e.values[0].language, "und");
    }
    EXPECT_EQ(read_ids, ids);
    EXPECT_EQ(read_values, values);
  }
}

}  // namespace
}  // namespace pb
