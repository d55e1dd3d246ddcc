// tests/core/formats/collada_document_test.cc: one parse for every reader.
//
// A ColladaDocument handed to ReadColladaSkeleton, ReadColladaAnimations and
// ReadColladaGeometry gives exactly what those readers give from the bytes:
// on a document our writer makes, on UTF-16 text the document owns, on
// broken input (the same located errors) and on every file of
// ../shared/data/collada. Results are compared through a text summary that
// prints every number with 17 significant digits, so "the same" is bit for
// bit.
#include "core/formats/collada_document.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/animation/key_pose_track.h"
#include "core/formats/collada_animation.h"
#include "core/formats/collada_geometry.h"
#include "core/formats/collada_reader.h"
#include "core/formats/collada_writer.h"
#include "core/formats/internal/anvil_xml.h"
#include "core/io/file.h"
#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/collada_files.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

template <typename Matrix>
std::string Nums(const Matrix& m) {
  std::string out;
  for (Eigen::Index i = 0; i < m.size(); ++i) out += Num(m.data()[i]) + " ";
  return out;
}

std::string Nums(const std::vector<double>& v) {
  std::string out;
  for (double d : v) out += Num(d) + " ";
  return out;
}

std::string Notes(const std::vector<std::string>& notes) {
  std::string out;
  for (const std::string& n : notes) out += "note: " + n + "\n";
  return out;
}

std::string Summary(const Result<ColladaSkeleton>& s) {
  if (!s) return "error: " + s.error().ToString();
  std::string out = s->version + " " + Num(s->unit_m) + " " + s->visual_scene_id + "\n";
  for (const ColladaJoint& j : s->joints) {
    out += j.name + " " + std::to_string(j.parent) + " line " + std::to_string(j.line) +
           " " + Nums(j.model_matrix) + "\n";
  }
  out += std::to_string(s->skins.size()) + " skins, " +
         std::to_string(s->skeleton.chains.size()) + " chains\n";
  return out + Notes(s->notes);
}

std::string Summary(const Result<ColladaAnimations>& a) {
  if (!a) return "error: " + a.error().ToString();
  std::string out = std::to_string(a->nodes.size()) + " nodes, " +
                    std::to_string(a->clips.size()) + " clips\n";
  for (const ColladaChannel& c : a->channels) {
    out += c.target + " line " + std::to_string(c.line) + " t " + Nums(c.times_s) + " v " +
           Nums(c.values) + " in " + Nums(c.in_tangents) + " out " + Nums(c.out_tangents) +
           "\n";
  }
  return out + Notes(a->notes);
}

std::string Summary(const Result<ColladaGeometry>& g) {
  if (!g) return "error: " + g.error().ToString();
  std::string out;
  for (const ColladaMesh& m : g->meshes) {
    out += m.geometry_id + " joint " + std::to_string(m.joint) + " " +
           std::to_string(m.positions.size()) + " positions " +
           std::to_string(m.triangles.size() / 3) + " triangles";
    for (const Eigen::Vector3d& p : m.positions) out += " " + Nums(p);
    out += "\n";
  }
  return out + Notes(g->notes);
}

// Every reader from the bytes and from one document, side by side.
void ExpectSameReads(const std::string& bytes, const std::string& file) {
  auto doc = ColladaDocument::Parse(bytes, file);
  const Result<ColladaSkeleton> from_bytes = ReadColladaSkeleton(bytes, file);
  if (!doc) {
    // The document fails where every reader fails, with the same error.
    ASSERT_FALSE(from_bytes.has_value());
    EXPECT_EQ(doc.error().ToString(), from_bytes.error().ToString());
    return;
  }
  EXPECT_EQ(doc->file(), file);
  const Result<ColladaSkeleton> from_doc = ReadColladaSkeleton(*doc);
  EXPECT_EQ(Summary(from_doc), Summary(from_bytes));
  EXPECT_EQ(Summary(ReadColladaAnimations(*doc)),
            Summary(ReadColladaAnimations(bytes, file)));
  const ColladaSkeleton none;
  const ColladaSkeleton& skeleton = from_bytes ? *from_bytes : none;
  EXPECT_EQ(Summary(ReadColladaGeometry(*doc, skeleton)),
            Summary(ReadColladaGeometry(bytes, file, skeleton)));
}

// The default humanoid waving, as our writer writes it.
std::string HumanoidDocument() {
  const Skeleton humanoid = DefaultHumanoid();
  KeyPoseTrack track;
  for (int k = 0; k < 3; ++k) {
    KeyPose key;
    key.time_s = k;
    key.frame = 25 * k;
    key.pose = Pose::Rest(humanoid);
    key.pose.local_rotations[3] = AxisAngle(Vec3(0, 0, 1), 0.4 * k);
    key.pose.root_translation_m += Vec3(0.1 * k, 0, 0);
    EXPECT_TRUE(track.Insert(humanoid, std::move(key)).has_value());
  }
  ColladaExportOptions options;
  options.fps = 25;
  auto text = WriteColladaAnimation(humanoid, track, options);
  EXPECT_TRUE(text.has_value());
  return text ? *text : std::string();
}

TEST(ColladaDocumentTest, ReadersGiveWhatTheyGiveFromTheBytes) {
  const std::string bytes = HumanoidDocument();
  ExpectSameReads(bytes, "humanoid.dae");
  auto doc = ColladaDocument::Parse(bytes, "humanoid.dae");
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  EXPECT_EQ(doc->version(), "1.4.1");
  auto skeleton = ReadColladaSkeleton(*doc);
  ASSERT_TRUE(skeleton.has_value()) << skeleton.error().ToString();
  EXPECT_EQ(skeleton->joints.size(), 17u);
  auto animations = ReadColladaAnimations(*doc);
  ASSERT_TRUE(animations.has_value()) << animations.error().ToString();
  EXPECT_EQ(animations->channels.size(), 17u);
  // One document serves any number of reads, with other options too.
  ColladaReadOptions bind;
  bind.rest_pose = ColladaRestPose::kBindPose;
  EXPECT_EQ(Summary(ReadColladaSkeleton(*doc, bind)),
            Summary(ReadColladaSkeleton(bytes, "humanoid.dae", bind)));
}

TEST(ColladaDocumentTest, MovedDocumentStillReads) {
  auto parsed = ColladaDocument::Parse(HumanoidDocument(), "humanoid.dae");
  ASSERT_TRUE(parsed.has_value());
  const std::string before = Summary(ReadColladaSkeleton(*parsed));
  ColladaDocument moved = std::move(parsed).value();
  EXPECT_EQ(Summary(ReadColladaSkeleton(moved)), before);
}

TEST(ColladaDocumentTest, OwnsDecodedUtf16Text) {
  const std::string utf8 = HumanoidDocument();
  anvil_internal::TextEncoding utf16;
  utf16.kind = anvil_internal::TextEncoding::Kind::kUtf16Be;
  utf16.bom = true;
  utf16.crlf = true;
  std::string bytes = anvil_internal::EncodeFromUtf8(utf8, utf16);
  ASSERT_EQ(bytes.substr(0, 2), std::string("\xFE\xFF"));
  ExpectSameReads(bytes, "utf16.dae");
  // The document outlives the caller's buffer: it keeps the decoded text.
  Result<ColladaDocument> doc = ColladaDocument::Parse(std::move(bytes), "utf16.dae");
  bytes.assign(100, 'x');
  ASSERT_TRUE(doc.has_value()) << doc.error().ToString();
  auto skeleton = ReadColladaSkeleton(*doc);
  ASSERT_TRUE(skeleton.has_value()) << skeleton.error().ToString();
  EXPECT_EQ(skeleton->joints.size(), 17u);
  EXPECT_EQ(Summary(ReadColladaAnimations(*doc)),
            Summary(ReadColladaAnimations(utf8, "utf16.dae")));
}

TEST(ColladaDocumentTest, BrokenInputFailsAsTheReadersFail) {
  const std::string cases[] = {
      "<?xml version=\"1.0\"?>\n<COLLADA>\n  <asset>\n</COLLADA>\n",  // malformed
      "<?xml version=\"1.0\"?>\n<scene/>\n",                          // not COLLADA
      std::string("PK\x03\x04rest", 8),                                // a .zae
      "<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" "
      "version=\"1.4.1\"><asset><up_axis>W_UP</up_axis></asset></COLLADA>",
      "",
  };
  for (const std::string& bytes : cases) {
    SCOPED_TRACE(bytes);
    auto doc = ColladaDocument::Parse(bytes, "broken.dae");
    ASSERT_FALSE(doc.has_value());
    EXPECT_EQ(doc.error().file, "broken.dae");
    ExpectSameReads(bytes, "broken.dae");
  }
  auto malformed = ColladaDocument::Parse(cases[0], "broken.dae");
  EXPECT_EQ(malformed.error().code, ErrorCode::kParse);
  EXPECT_EQ(malformed.error().line, 4);
}

TEST(ColladaDocumentTest, LoadNamesTheMissingFile) {
  const std::string path = testing::TempDir("collada-document") + "/missing.dae";
  auto doc = ColladaDocument::Load(path);
  ASSERT_FALSE(doc.has_value());
  EXPECT_EQ(doc.error().file, path);
  EXPECT_EQ(doc.error().ToString(), LoadColladaSkeleton(path).error().ToString());
}

TEST(ColladaDocumentTest, SeveralThreadsReadOneDocument) {
  const std::string bytes = HumanoidDocument();
  auto parsed = ColladaDocument::Parse(bytes, "humanoid.dae");
  ASSERT_TRUE(parsed.has_value());
  const ColladaDocument& doc = *parsed;
  const std::string skeleton = Summary(ReadColladaSkeleton(bytes, "humanoid.dae"));
  const std::string animations = Summary(ReadColladaAnimations(bytes, "humanoid.dae"));
  // The first reads race to build the document's line index.
  std::vector<std::string> got(8);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < got.size(); ++t) {
    threads.emplace_back([&doc, &got, t] {
      got[t] = t % 2 == 0 ? Summary(ReadColladaAnimations(doc))
                          : Summary(ReadColladaSkeleton(doc));
    });
  }
  for (std::thread& t : threads) t.join();
  for (size_t t = 0; t < got.size(); ++t) EXPECT_EQ(got[t], t % 2 == 0 ? animations : skeleton);
}

TEST(ColladaDocumentConformanceTest, EveryFileReadsTheSameFromOneParse) {
  PB_REQUIRE_SHARED_DATA("collada");
  const std::vector<std::string> files = testing::SharedColladaFiles(/*with_zae=*/false);
  ASSERT_FALSE(files.empty());
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const std::string path = testing::SharedDataPath("collada/" + f);
    auto bytes = ReadFile(path);
    ASSERT_TRUE(bytes.has_value()) << bytes.error().ToString();
    ExpectSameReads(*bytes, path);
  }
}

}  // namespace
}  // namespace pb
