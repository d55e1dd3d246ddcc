// Tests for core/formats/collada_writer.h: document structure, sampled
// matrices against FK of KeyPoseTrack::Sample, the decomposed (Maya) form
// read back with our own COLLADA readers against FK, errors, and validation
// against the official COLLADA 1.4.1 schema (skipped when xmllint or the
// schema from ../shared/data/collada/schema is missing).
#include "core/formats/collada_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <pugixml.hpp>

#include "core/formats/collada_animation.h"
#include "core/formats/collada_reader.h"
#include "core/io/file.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/math/euler.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/collada_tracks.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

int J(const Skeleton& s, const char* name) {
  const std::optional<int> j = s.FindJoint(name);
  EXPECT_TRUE(j.has_value()) << name;
  return j.value_or(0);
}

void SetRotation(Pose& pose, const Skeleton& s, const char* joint,
                 const Vec3& axis, double angle_rad) {
  pose.local_rotations[static_cast<size_t>(J(s, joint))] =
      AxisAngle(axis.normalized(), angle_rad);
}

// Three key poses (0 s, 1 s, 2.2 s) that bend shoulders, elbows and the waist
// and move the root.
KeyPoseTrack GestureTrack(const Skeleton& s) {
  KeyPoseTrack track;
  const double times[] = {0.0, 1.0, 2.2};
  const double amounts[] = {0.0, 1.2, -0.8};
  for (int k = 0; k < 3; ++k) {
    const double a = amounts[k];
    KeyPose key;
    key.time_s = times[k];
    key.frame = static_cast<int64_t>(std::lround(times[k] * 25.0));
    key.pose = Pose::Rest(s);
    SetRotation(key.pose, s, "l_shoulder", Vec3(0, 0, 1), a);
    SetRotation(key.pose, s, "r_shoulder", Vec3(1, 0, 0.3), -a);
    SetRotation(key.pose, s, "l_elbow", Vec3(1, 0, 0), -1.3 * a);
    SetRotation(key.pose, s, "r_elbow", Vec3(1, 1, 0), 0.7 * a);
    SetRotation(key.pose, s, "waist", Vec3(0, 1, 0.2), 0.5 * a);
    key.pose.root_translation_m += Vec3(0.1 * a, -0.05 * a, 0.2 * a);
    EXPECT_TRUE(track.Insert(s, key).has_value());
  }
  return track;
}

std::vector<double> ParseDoubles(const char* text) {
  std::vector<double> out;
  std::istringstream in(text);
  double v = 0;
  while (in >> v) out.push_back(v);
  return out;
}

Eigen::Matrix4d RowMajor(const std::vector<double>& v, size_t offset) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      m(r, c) = v[offset + static_cast<size_t>(4 * r + c)];
    }
  }
  return m;
}

// The source an <input semantic> of a sampler refers to.
pugi::xml_node SamplerSource(pugi::xml_node animation, pugi::xml_node sampler,
                             const char* semantic) {
  const pugi::xml_node input =
      sampler.find_child_by_attribute("input", "semantic", semantic);
  const std::string ref = input.attribute("source").value();
  EXPECT_EQ(ref.substr(0, 1), "#");
  return animation.find_child_by_attribute("source", "id",
                                           ref.substr(1).c_str());
}

struct Parsed {
  pugi::xml_document doc;
  pugi::xml_node root;
};

void Parse(const std::string& text, Parsed& out) {
  const pugi::xml_parse_result r = out.doc.load_string(text.c_str());
  ASSERT_TRUE(r) << r.description();
  out.root = out.doc.child("COLLADA");
  ASSERT_TRUE(out.root);
}

TEST(ColladaWriterTest, AssetUnitsAndComment) {
  const Skeleton s = DefaultHumanoid();
  ColladaExportOptions options;
  options.source_comment = "gesture.anvil, track \"pose\" <1> & more";
  Result<std::string> text = WriteColladaAnimation(s, GestureTrack(s), options);
  ASSERT_TRUE(text) << text.error().ToString();
  Parsed p;
  Parse(*text, p);
  EXPECT_STREQ(p.root.attribute("version").value(), "1.4.1");
  EXPECT_STREQ(p.root.attribute("xmlns").value(),
               "http://www.collada.org/2005/11/COLLADASchema");
  const pugi::xml_node asset = p.root.child("asset");
  EXPECT_STREQ(asset.child("unit").attribute("meter").value(), "1");
  EXPECT_STREQ(asset.child("unit").attribute("name").value(), "meter");
  EXPECT_STREQ(asset.child("up_axis").text().get(), "Y_UP");
  EXPECT_EQ(
      std::string(asset.child("contributor").child("comments").text().get()),
      options.source_comment);
  EXPECT_STRNE(asset.child("created").text().get(), "");
  // No empty <library_*> (the schema requires at least one child).
  for (pugi::xml_node child : p.root.children()) {
    if (std::string(child.name()).rfind("library_", 0) == 0) {
      EXPECT_TRUE(child.first_child()) << child.name() << " is empty";
    }
  }
  EXPECT_STREQ(p.root.child("scene")
                   .child("instance_visual_scene")
                   .attribute("url")
                   .value(),
               "#Scene");
}

TEST(ColladaWriterTest, JointHierarchyMatchesSkeleton) {
  const Skeleton s = DefaultHumanoid();
  Result<std::string> text = WriteColladaAnimation(s, GestureTrack(s), {});
  ASSERT_TRUE(text) << text.error().ToString();
  Parsed p;
  Parse(*text, p);
  const pugi::xml_node scene =
      p.root.child("library_visual_scenes").child("visual_scene");
  const pugi::xpath_node_set joints = scene.select_nodes(".//node");
  ASSERT_EQ(joints.size(), static_cast<size_t>(s.num_joints()));
  for (const pugi::xpath_node& x : joints) {
    const pugi::xml_node node = x.node();
    EXPECT_STREQ(node.attribute("type").value(), "JOINT");
    const std::string id = node.attribute("id").value();
    EXPECT_EQ(id, node.attribute("name").value());
    EXPECT_EQ(id, node.attribute("sid").value());
    const std::optional<int> j = s.FindJoint(id);
    ASSERT_TRUE(j.has_value()) << id;
    const int parent = s.parent(*j);
    if (parent == Skeleton::kNoParent) {
      EXPECT_EQ(node.parent(), scene);
    } else {
      EXPECT_EQ(std::string(node.parent().attribute("id").value()),
                s.name(parent));
    }
    // Exactly one transform element: <matrix sid="transform">, the rest.
    int transforms = 0;
    for (pugi::xml_node c : node.children()) {
      if (std::string(c.name()) != "node") ++transforms;
    }
    EXPECT_EQ(transforms, 1) << id;
    const pugi::xml_node matrix = node.child("matrix");
    EXPECT_STREQ(matrix.attribute("sid").value(), "transform");
    const std::vector<double> v = ParseDoubles(matrix.text().get());
    ASSERT_EQ(v.size(), 16u);
    EXPECT_TRUE(RowMajor(v, 0).isApprox(
        s.rest_locals()[static_cast<size_t>(*j)].ToMatrix(), 1e-15))
        << id;
  }
}

TEST(ColladaWriterTest, ChannelsTargetEveryJointWithLinearSamples) {
  const Skeleton s = DefaultHumanoid();
  Result<std::string> text = WriteColladaAnimation(s, GestureTrack(s), {});
  ASSERT_TRUE(text) << text.error().ToString();
  Parsed p;
  Parse(*text, p);
  // 0 s .. 2.2 s at 25 fps: frames 0..55.
  constexpr size_t kSamples = 56;
  std::set<std::string> targets;
  std::set<std::string> ids;
  for (const pugi::xpath_node& x : p.doc.select_nodes("//*[@id]")) {
    EXPECT_TRUE(ids.insert(x.node().attribute("id").value()).second)
        << "duplicate id " << x.node().attribute("id").value();
  }
  const pugi::xml_node library = p.root.child("library_animations");
  for (pugi::xml_node animation : library.children("animation")) {
    const pugi::xml_node sampler = animation.child("sampler");
    const pugi::xml_node channel = animation.child("channel");
    EXPECT_EQ(std::string(channel.attribute("source").value()),
              std::string("#") + sampler.attribute("id").value());
    targets.insert(channel.attribute("target").value());

    const pugi::xml_node input = SamplerSource(animation, sampler, "INPUT");
    const pugi::xml_node output = SamplerSource(animation, sampler, "OUTPUT");
    const pugi::xml_node interp =
        SamplerSource(animation, sampler, "INTERPOLATION");
    ASSERT_TRUE(input && output && interp);
    struct Expect {
      pugi::xml_node source;
      const char* param;
      const char* type;
      int stride;
    };
    for (const Expect& e : {Expect{input, "TIME", "float", 1},
                            Expect{output, "TRANSFORM", "float4x4", 16},
                            Expect{interp, "INTERPOLATION", "Name", 1}}) {
      const pugi::xml_node accessor =
          e.source.child("technique_common").child("accessor");
      EXPECT_EQ(accessor.attribute("count").as_ullong(), kSamples);
      EXPECT_EQ(accessor.attribute("stride").as_int(), e.stride);
      EXPECT_STREQ(accessor.child("param").attribute("name").value(), e.param);
      EXPECT_STREQ(accessor.child("param").attribute("type").value(), e.type);
      const pugi::xml_node array = e.source.first_child();
      EXPECT_EQ(std::string(accessor.attribute("source").value()),
                std::string("#") + array.attribute("id").value());
      EXPECT_EQ(array.attribute("count").as_ullong(),
                kSamples * static_cast<size_t>(e.stride));
    }
    EXPECT_EQ(ParseDoubles(input.child("float_array").text().get()).size(),
              kSamples);
    EXPECT_EQ(ParseDoubles(output.child("float_array").text().get()).size(),
              16 * kSamples);
    std::istringstream names(interp.child("Name_array").text().get());
    std::string name;
    size_t count = 0;
    while (names >> name) {
      EXPECT_EQ(name, "LINEAR");
      ++count;
    }
    EXPECT_EQ(count, kSamples);
  }
  std::set<std::string> expected;
  for (const std::string& n : s.names()) expected.insert(n + "/transform");
  EXPECT_EQ(targets, expected);
}

// Composes the exported local matrices along the hierarchy at every sample
// and compares them with FK of KeyPoseTrack::Sample at the same time.
void ExpectSamplesMatchFk(const Skeleton& s, const KeyPoseTrack& track,
                          const ColladaExportOptions& options,
                          int64_t first_frame, size_t num_samples) {
  Result<std::string> text = WriteColladaAnimation(s, track, options);
  ASSERT_TRUE(text) << text.error().ToString();
  Parsed p;
  Parse(*text, p);
  const auto n = static_cast<size_t>(s.num_joints());
  std::vector<std::vector<double>> matrices(n);
  std::vector<double> times;
  for (pugi::xml_node animation :
       p.root.child("library_animations").children("animation")) {
    const pugi::xml_node sampler = animation.child("sampler");
    std::string target = animation.child("channel").attribute("target").value();
    target = target.substr(0, target.find('/'));
    const std::optional<int> j = s.FindJoint(target);
    ASSERT_TRUE(j.has_value()) << target;
    matrices[static_cast<size_t>(*j)] =
        ParseDoubles(SamplerSource(animation, sampler, "OUTPUT")
                         .child("float_array")
                         .text()
                         .get());
    times = ParseDoubles(SamplerSource(animation, sampler, "INPUT")
                             .child("float_array")
                             .text()
                             .get());
  }
  ASSERT_EQ(times.size(), num_samples);
  std::vector<Transform> fk(n);
  std::vector<Eigen::Matrix4d> model(n);
  for (size_t i = 0; i < num_samples; ++i) {
    const double t =
        static_cast<double>(first_frame + static_cast<int64_t>(i)) /
        options.fps;
    EXPECT_EQ(times[i], t) << "sample " << i;
    Result<Pose> pose = track.Sample(s, t, options.interpolation);
    ASSERT_TRUE(pose);
    ASSERT_TRUE(LocalToModel(s, *pose, fk));
    for (size_t j = 0; j < n; ++j) {
      ASSERT_EQ(matrices[j].size(), 16 * num_samples);
      const Eigen::Matrix4d local = RowMajor(matrices[j], 16 * i);
      const int parent = s.parent(static_cast<int>(j));
      model[j] =
          parent == Skeleton::kNoParent
              ? local
              : Eigen::Matrix4d(model[static_cast<size_t>(parent)] * local);
      EXPECT_LE((model[j] - fk[j].ToMatrix()).cwiseAbs().maxCoeff(), 1e-12)
          << s.name(static_cast<int>(j)) << " at t=" << t;
    }
  }
}

TEST(ColladaWriterTest, SampledMatricesAreFkOfTrackSamples) {
  const Skeleton s = DefaultHumanoid();
  ExpectSamplesMatchFk(s, GestureTrack(s), {}, 0, 56);
}

TEST(ColladaWriterTest, RangeCoversStartAndEndWithWholeFrames) {
  const Skeleton s = DefaultHumanoid();
  ColladaExportOptions options;
  options.fps = 25.0;
  options.start_s = 0.3;  // frame 7.5 -> starts at frame 7 (0.28 s)
  options.end_s = 0.81;   // frame 20.25 -> ends at frame 21 (0.84 s)
  ExpectSamplesMatchFk(s, GestureTrack(s), options, 7, 15);

  // Frames that land on an integer up to floating-point noise stay put:
  // 0.28 * 25 = 7.000000000000001 still starts at frame 7.
  options.start_s = 0.28;
  options.end_s = 0.84;
  ExpectSamplesMatchFk(s, GestureTrack(s), options, 7, 15);

  // Beyond the keys the track holds its first and last pose.
  options.fps = 30.0;
  options.start_s = -0.5;
  options.end_s = 3.0;
  ExpectSamplesMatchFk(s, GestureTrack(s), options, -15, 106);

  // A single instant is one sample.
  options.start_s = 1.0;
  options.end_s = 1.0;
  ExpectSamplesMatchFk(s, GestureTrack(s), options, 30, 1);
}

TEST(ColladaWriterTest, SingleKeyTrackGivesOneSample) {
  const Skeleton s = DefaultHumanoid();
  KeyPoseTrack track;
  KeyPose key;
  key.time_s = 0.5;
  key.pose = Pose::Rest(s);
  SetRotation(key.pose, s, "l_elbow", Vec3(1, 0, 0), -0.7);
  ASSERT_TRUE(track.Insert(s, key));
  ExpectSamplesMatchFk(s, track, {}, 12, 2);  // 0.5 s * 25 = frame 12.5
}

TEST(ColladaWriterTest, Errors) {
  const Skeleton s = DefaultHumanoid();
  const KeyPoseTrack track = GestureTrack(s);
  auto expect_invalid = [&](const KeyPoseTrack& t,
                            const ColladaExportOptions& o, const char* what) {
    Result<std::string> r = WriteColladaAnimation(s, t, o);
    ASSERT_FALSE(r) << what;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument) << what;
    EXPECT_NE(r.error().message.find("COLLADA"), std::string::npos)
        << r.error().message;
  };
  expect_invalid(KeyPoseTrack{}, {}, "empty track");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double fps : {0.0, -25.0, nan, inf}) {
    ColladaExportOptions o;
    o.fps = fps;
    expect_invalid(track, o, "bad fps");
  }
  ColladaExportOptions o;
  o.start_s = 2.0;
  o.end_s = 1.0;
  expect_invalid(track, o, "end before start");
  o.start_s = nan;
  expect_invalid(track, o, "start NaN");
  o.start_s = 0.0;
  o.end_s = inf;
  expect_invalid(track, o, "end infinite");
  o = {};
  o.fps = 1e7;  // 2.2e7 samples x 17 joints
  expect_invalid(track, o, "too many samples");
  o.fps = 1e300;  // frame numbers beyond any integer type
  expect_invalid(track, o, "absurd fps");
  o = {};
  o.start_s = -1e300;
  expect_invalid(track, o, "absurd range");
  o.start_s = 1e18;  // 2.5e19 frames: beyond int64_t
  o.end_s = 1e18;
  expect_invalid(track, o, "far-away instant");

  // A track made for another skeleton.
  RawSkeleton raw;
  raw.roots.push_back(RawJoint{"only", Transform::Identity(), {}});
  Result<Skeleton> other = BuildSkeleton(raw);
  ASSERT_TRUE(other);
  Result<std::string> r = WriteColladaAnimation(*other, track, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("COLLADA export: "), std::string::npos);
}

// A skeleton whose names are not XML NCNames: ids, sids and names are made
// valid and unique, and the channels still target their own joint.
Skeleton OddlyNamedSkeleton() {
  RawSkeleton raw;
  RawJoint root{"1 root", Transform::Identity(), {}};
  root.rest_local.translation_m = Vec3(0, 1, 0);
  RawJoint a{"left arm", Transform::Identity(), {}};
  a.rest_local.translation_m = Vec3(0.2, 0.1, 0);
  RawJoint b{"left_arm", Transform::Identity(), {}};
  b.rest_local.translation_m = Vec3(0, -0.3, 0);
  RawJoint c{"Schulter_\xc3\xb6/x", Transform::Identity(), {}};
  c.rest_local.translation_m = Vec3(0, -0.2, 0.1);
  RawJoint d{"Scene", Transform::Identity(), {}};
  d.rest_local.translation_m = Vec3(0, 0, 0.1);
  b.children.push_back(c);
  a.children.push_back(b);
  root.children.push_back(a);
  root.children.push_back(d);
  raw.roots.push_back(root);
  Result<Skeleton> s = BuildSkeleton(raw);
  EXPECT_TRUE(s) << s.error().ToString();
  return std::move(s).value();
}

KeyPoseTrack TwoKeys(const Skeleton& s) {
  KeyPoseTrack track;
  for (int k = 0; k < 2; ++k) {
    KeyPose key;
    key.time_s = 0.4 * k;
    key.pose = Pose::Rest(s);
    for (auto& q : key.pose.local_rotations) {
      q = AxisAngle(Vec3(0, 0, 1), 0.5 * k);
    }
    EXPECT_TRUE(track.Insert(s, key));
  }
  return track;
}

TEST(ColladaWriterTest, NamesBecomeUniqueNcNames) {
  const Skeleton s = OddlyNamedSkeleton();
  Result<std::string> text = WriteColladaAnimation(s, TwoKeys(s), {});
  ASSERT_TRUE(text) << text.error().ToString();
  Parsed p;
  Parse(*text, p);
  std::vector<std::string> ids;
  for (const pugi::xpath_node& x :
       p.root.select_nodes("library_visual_scenes/visual_scene//node")) {
    ids.push_back(x.node().attribute("id").value());
  }
  EXPECT_EQ(ids, (std::vector<std::string>{"_1_root", "left_arm", "left_arm_2",
                                           "Schulter___x", "Scene_2"}));
  std::set<std::string> all_ids;
  for (const pugi::xpath_node& x : p.doc.select_nodes("//*[@id]")) {
    EXPECT_TRUE(all_ids.insert(x.node().attribute("id").value()).second);
  }
  std::set<std::string> targets;
  for (const pugi::xpath_node& x :
       p.root.select_nodes("library_animations/animation/channel")) {
    targets.insert(x.node().attribute("target").value());
  }
  EXPECT_EQ(targets.size(), ids.size());
  for (const std::string& id : ids) {
    EXPECT_EQ(targets.count(id + "/transform"), 1u) << id;
  }
}

TEST(ColladaWriterTest, SaveWritesTheFileAndKeepsItOnError) {
  const Skeleton s = DefaultHumanoid();
  const std::string dir = testing::TempDir("collada-save");
  const std::string path = dir + "/out.dae";
  ASSERT_TRUE(SaveColladaAnimation(path, s, GestureTrack(s), {}));
  Result<std::string> written = ReadFile(path);
  ASSERT_TRUE(written);
  EXPECT_NE(written->find("<COLLADA"), std::string::npos);

  Result<void> failed = SaveColladaAnimation(path, s, KeyPoseTrack{}, {});
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(failed.error().file, path);
  EXPECT_EQ(ReadFile(path).value_or(""), *written);

  Result<void> no_dir =
      SaveColladaAnimation(dir + "/missing/out.dae", s, GestureTrack(s), {});
  ASSERT_FALSE(no_dir);
  EXPECT_EQ(no_dir.error().code, ErrorCode::kIo);
}

// --- the decomposed (Maya) form -----------------------------------------

using testing::GimbalTrack;
using testing::kDeg;
using testing::SpinTrack;
using testing::TwistedHumanoid;

ColladaExportOptions MayaOptions() {
  ColladaExportOptions options;
  options.transform_form = ColladaTransformForm::kDecomposedRotations;
  return options;
}

struct MayaChannel {
  std::string target;
  std::vector<double> times;
  std::vector<double> values;
  int stride = 0;
};

// Every channel of a decomposed export, checked for the sampler structure.
std::map<std::string, MayaChannel> MayaChannels(const Parsed& p, size_t samples) {
  std::map<std::string, MayaChannel> out;
  for (pugi::xml_node animation :
       p.root.child("library_animations").children("animation")) {
    const pugi::xml_node sampler = animation.child("sampler");
    const pugi::xml_node channel = animation.child("channel");
    EXPECT_EQ(std::string(channel.attribute("source").value()),
              std::string("#") + sampler.attribute("id").value());
    MayaChannel c;
    c.target = channel.attribute("target").value();
    const pugi::xml_node input = SamplerSource(animation, sampler, "INPUT");
    const pugi::xml_node output = SamplerSource(animation, sampler, "OUTPUT");
    const pugi::xml_node interp = SamplerSource(animation, sampler, "INTERPOLATION");
    EXPECT_TRUE(input && output && interp) << c.target;
    c.times = ParseDoubles(input.child("float_array").text().get());
    c.values = ParseDoubles(output.child("float_array").text().get());
    const pugi::xml_node accessor = output.child("technique_common").child("accessor");
    c.stride = accessor.attribute("stride").as_int();
    EXPECT_EQ(accessor.attribute("count").as_ullong(), samples) << c.target;
    std::vector<std::string> params;
    for (pugi::xml_node param : accessor.children("param")) {
      EXPECT_STREQ(param.attribute("type").value(), "float") << c.target;
      params.push_back(param.attribute("name").value());
    }
    if (c.target.ends_with(".ANGLE")) {
      EXPECT_EQ(c.stride, 1) << c.target;
      EXPECT_EQ(params, std::vector<std::string>{"ANGLE"}) << c.target;
    } else {
      EXPECT_EQ(c.stride, 3) << c.target;
      EXPECT_EQ(params, (std::vector<std::string>{"X", "Y", "Z"})) << c.target;
    }
    EXPECT_EQ(c.times.size(), samples) << c.target;
    EXPECT_EQ(c.values.size(), samples * static_cast<size_t>(c.stride)) << c.target;
    std::istringstream names(interp.child("Name_array").text().get());
    std::string name;
    size_t count = 0;
    while (names >> name) {
      EXPECT_EQ(name, "LINEAR") << c.target;
      ++count;
    }
    EXPECT_EQ(count, samples) << c.target;
    EXPECT_TRUE(out.emplace(c.target, c).second) << "two channels for " << c.target;
  }
  return out;
}

TEST(ColladaWriterMayaTest, FormNamesParse) {
  for (ColladaTransformForm form :
       {ColladaTransformForm::kMatrix, ColladaTransformForm::kDecomposedRotations}) {
    Result<ColladaTransformForm> parsed =
        ParseColladaTransformForm(ColladaTransformFormName(form));
    ASSERT_TRUE(parsed);
    EXPECT_EQ(*parsed, form);
  }
  EXPECT_EQ(ColladaTransformFormName(ColladaTransformForm::kDecomposedRotations), "maya");
  for (const char* bad : {"", "Maya", "euler", "matrix "}) {
    Result<ColladaTransformForm> parsed = ParseColladaTransformForm(bad);
    ASSERT_FALSE(parsed) << bad;
    EXPECT_EQ(parsed.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(parsed.error().message.find("matrix, maya"), std::string::npos)
        << parsed.error().message;
  }
  EXPECT_EQ(ColladaExportOptions{}.transform_form, ColladaTransformForm::kMatrix);
}

TEST(ColladaWriterMayaTest, AnUnknownFormIsAnError) {
  const Skeleton s = DefaultHumanoid();
  ColladaExportOptions options;
  options.transform_form = static_cast<ColladaTransformForm>(7);
  Result<std::string> r = WriteColladaAnimation(s, GestureTrack(s), options);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("COLLADA export: unknown transform form 7"),
            std::string::npos)
      << r.error().message;
}

TEST(ColladaWriterMayaTest, NodesHoldTheMayaJointStack) {
  const Skeleton s = TwistedHumanoid();
  Result<std::string> text = WriteColladaAnimation(s, GestureTrack(s), MayaOptions());
  ASSERT_TRUE(text) << text.error().ToString();
  Parsed p;
  Parse(*text, p);
  const pugi::xpath_node_set joints =
      p.root.select_nodes("library_visual_scenes/visual_scene//node");
  ASSERT_EQ(joints.size(), static_cast<size_t>(s.num_joints()));
  const char* const sids[] = {"translate", "jointOrientZ", "jointOrientY", "jointOrientX",
                              "rotateZ",   "rotateY",      "rotateX"};
  const char* const axes[] = {"", "0 0 1", "0 1 0", "1 0 0", "0 0 1", "0 1 0", "1 0 0"};
  for (const pugi::xpath_node& x : joints) {
    const pugi::xml_node node = x.node();
    const std::string id = node.attribute("id").value();
    const std::optional<int> j = s.FindJoint(id);
    ASSERT_TRUE(j.has_value()) << id;
    const Transform& rest = s.rest_locals()[static_cast<size_t>(*j)];
    std::vector<pugi::xml_node> elements;
    for (pugi::xml_node c : node.children()) {
      if (std::string(c.name()) != "node") elements.push_back(c);
    }
    ASSERT_EQ(elements.size(), 7u) << id;
    Quat orient = Quat::Identity();
    for (size_t e = 0; e < 7; ++e) {
      EXPECT_STREQ(elements[e].name(), e == 0 ? "translate" : "rotate") << id;
      EXPECT_STREQ(elements[e].attribute("sid").value(), sids[e]) << id;
      const std::vector<double> v = ParseDoubles(elements[e].text().get());
      if (e == 0) {
        ASSERT_EQ(v.size(), 3u);
        EXPECT_EQ(Vec3(v[0], v[1], v[2]), rest.translation_m) << id;
        continue;
      }
      ASSERT_EQ(v.size(), 4u);
      EXPECT_EQ(std::string(elements[e].text().get()).rfind(axes[e], 0), 0u) << id;
      if (e <= 3) {
        orient = orient * AxisAngle(Vec3(v[0], v[1], v[2]), v[3] * kDeg);
      } else {
        EXPECT_EQ(v[3], 0.0) << id << " " << sids[e] << ": the rest pose is 0";
      }
    }
    EXPECT_QUAT_NEAR(rest.rotation, orient, 1e-14) << id;
  }
}

TEST(ColladaWriterMayaTest, ChannelsAreAnglesPerJointAndTheMovingRoot) {
  const Skeleton s = DefaultHumanoid();
  Result<std::string> text = WriteColladaAnimation(s, GestureTrack(s), MayaOptions());
  ASSERT_TRUE(text) << text.error().ToString();
  Parsed p;
  Parse(*text, p);
  std::set<std::string> ids;
  for (const pugi::xpath_node& x : p.doc.select_nodes("//*[@id]")) {
    EXPECT_TRUE(ids.insert(x.node().attribute("id").value()).second)
        << "duplicate id " << x.node().attribute("id").value();
  }
  const std::map<std::string, MayaChannel> channels = MayaChannels(p, 56);
  std::set<std::string> expected;
  for (const std::string& n : s.names()) {
    for (const char* a : {"rotateZ", "rotateY", "rotateX"}) {
      expected.insert(n + "/" + a + ".ANGLE");
    }
  }
  expected.insert(s.name(0) + "/translate");  // GestureTrack moves the root
  std::set<std::string> targets;
  for (const auto& [target, c] : channels) targets.insert(target);
  EXPECT_EQ(targets, expected);
  // The translate channel holds the root's sampled translation.
  const KeyPoseTrack track = GestureTrack(s);
  const MayaChannel& translate = channels.at(s.name(0) + "/translate");
  for (size_t i = 0; i < 56; ++i) {
    Result<Pose> pose = track.Sample(s, static_cast<double>(i) / 25.0);
    ASSERT_TRUE(pose);
    EXPECT_EQ(Vec3(translate.values[3 * i], translate.values[3 * i + 1],
                   translate.values[3 * i + 2]),
              pose->root_translation_m)
        << "sample " << i;
  }

  // A track that leaves the root where it rests has no translate channel.
  text = WriteColladaAnimation(s, TwoKeys(s), MayaOptions());
  ASSERT_TRUE(text);
  Parsed q;
  Parse(*text, q);
  const std::map<std::string, MayaChannel> still = MayaChannels(q, 11);
  EXPECT_EQ(still.size(), 3 * static_cast<size_t>(s.num_joints()));
  for (const auto& [target, c] : still) {
    EXPECT_TRUE(target.ends_with(".ANGLE")) << target;
  }
}

// Writes the decomposed form, reads it back with ReadColladaSkeleton and
// ReadColladaAnimations, samples it at the export's frames and compares
// every joint's model position with posebridge FK of KeyPoseTrack::Sample
// (1e-9 m). Fills `channels` (when given) and returns the largest error, m.
double ExpectReadBackMatchesFk(const Skeleton& s, const KeyPoseTrack& track,
                               size_t expected_samples,
                               std::map<std::string, MayaChannel>* channels) {
  constexpr double kFail = std::numeric_limits<double>::infinity();
  ColladaExportOptions options = MayaOptions();
  Result<std::string> text = WriteColladaAnimation(s, track, options);
  EXPECT_TRUE(text) << text.error().ToString();
  if (!text) return kFail;
  Parsed p;
  Parse(*text, p);
  if (channels != nullptr) *channels = MayaChannels(p, expected_samples);

  Result<ColladaSkeleton> collada = ReadColladaSkeleton(*text, "maya.dae");
  EXPECT_TRUE(collada) << collada.error().ToString();
  Result<ColladaAnimations> animations = ReadColladaAnimations(*text, "maya.dae");
  EXPECT_TRUE(animations) << animations.error().ToString();
  if (!collada || !animations) return kFail;
  Result<Skeleton> read = BuildSkeleton(collada->skeleton);
  EXPECT_TRUE(read) << read.error().ToString();
  if (!read) return kFail;
  EXPECT_EQ(read->num_joints(), s.num_joints());
  std::vector<size_t> ours(static_cast<size_t>(read->num_joints()));
  for (int j = 0; j < read->num_joints(); ++j) {
    const std::optional<int> o = s.FindJoint(read->name(j));
    EXPECT_TRUE(o.has_value()) << read->name(j);
    ours[static_cast<size_t>(j)] = static_cast<size_t>(o.value_or(0));
  }
  ColladaSampleOptions sample_options;
  sample_options.fps = options.fps;
  Result<ColladaSampledPoses> sampled =
      SampleColladaAnimation(*collada, *read, *animations, sample_options);
  EXPECT_TRUE(sampled) << sampled.error().ToString();
  if (!sampled) return kFail;
  EXPECT_EQ(sampled->times_s.size(), expected_samples);

  const auto n = static_cast<size_t>(s.num_joints());
  std::vector<Transform> fk(n), back(n);
  double max_error_m = 0.0;
  const double first_frame = std::floor(track.keys().front().time_s * options.fps + 1e-9);
  for (size_t i = 0; i < sampled->times_s.size(); ++i) {
    const double t = sampled->times_s[i];
    EXPECT_NEAR(t, (first_frame + static_cast<double>(i)) / options.fps, 1e-12);
    Result<Pose> pose = track.Sample(s, t, options.interpolation);
    EXPECT_TRUE(pose);
    if (!pose || !LocalToModel(s, *pose, fk) ||
        !LocalToModel(*read, sampled->poses[i], back)) {
      ADD_FAILURE() << "no FK at t=" << t;
      return kFail;
    }
    for (size_t j = 0; j < back.size(); ++j) {
      const Vec3& expected = fk[ours[j]].translation_m;
      const double error_m = (back[j].translation_m - expected).norm();
      max_error_m = std::max(max_error_m, error_m);
      EXPECT_LE(error_m, 1e-9) << read->name(static_cast<int>(j)) << " at t=" << t;
    }
  }
  return max_error_m;
}

// The largest change of an angle channel from one sample to the next, deg.
double MaxAngleStepDeg(const std::map<std::string, MayaChannel>& channels,
                       const std::string& target) {
  const MayaChannel& c = channels.at(target);
  double step = 0.0;
  for (size_t i = 1; i < c.values.size(); ++i) {
    step = std::max(step, std::abs(c.values[i] - c.values[i - 1]));
  }
  return step;
}

TEST(ColladaWriterMayaTest, ReadBackJointPositionsAreFkOfTheTrack) {
  const Skeleton s = DefaultHumanoid();
  std::map<std::string, MayaChannel> channels;
  const double e = ExpectReadBackMatchesFk(s, GestureTrack(s), 56, &channels);
  std::cout << "humanoid gesture: max joint error " << e << " m\n";
  // Not vacuous: the elbows bend.
  EXPECT_GT(MaxAngleStepDeg(channels, "l_elbow/rotateX.ANGLE"), 1.0);

  const Skeleton twisted = TwistedHumanoid();
  const double e2 = ExpectReadBackMatchesFk(twisted, GestureTrack(twisted), 56, nullptr);
  std::cout << "twisted rest rotations: max joint error " << e2 << " m\n";
}

TEST(ColladaWriterMayaTest, AnglesTurnPast180DegreesWithoutJumps) {
  for (const Skeleton& s : {DefaultHumanoid(), TwistedHumanoid()}) {
    std::map<std::string, MayaChannel> channels;
    const double e = ExpectReadBackMatchesFk(s, SpinTrack(s), 101, &channels);
    std::cout << "spin: max joint error " << e << " m\n";
    // 100 deg/s at 25 fps is 4 deg per frame about the tilted axis; no
    // angle may jump by 360 (or by 180, a family flip).
    for (const char* a : {"rotateZ", "rotateY", "rotateX"}) {
      const std::string target = std::string("l_shoulder/") + a + ".ANGLE";
      EXPECT_LT(MaxAngleStepDeg(channels, target), 10.0) << target;
      for (double v : channels.at(target).values) ASSERT_TRUE(std::isfinite(v));
    }
    // The waist turns about Y alone: rotateY goes 0 -> -300 deg steadily.
    const MayaChannel& waist = channels.at("waist/rotateY.ANGLE");
    EXPECT_NEAR(waist.values.back(), -300.0, 1e-9);
    EXPECT_LT(MaxAngleStepDeg(channels, "waist/rotateY.ANGLE"), 3.01);
    // The shoulder's Z angle ends beyond 360 deg: it turned more than
    // once about an axis near Z.
    const MayaChannel& z = channels.at("l_shoulder/rotateZ.ANGLE");
    EXPECT_GT(*std::max_element(z.values.begin(), z.values.end()), 360.0);
  }
}

TEST(ColladaWriterMayaTest, GimbalLockGivesFiniteContinuousAngles) {
  for (const Skeleton& s : {DefaultHumanoid(), TwistedHumanoid()}) {
    std::map<std::string, MayaChannel> channels;
    const double e = ExpectReadBackMatchesFk(s, GimbalTrack(s), 51, &channels);
    std::cout << "gimbal: max joint error " << e << " m\n";
    for (const auto& [target, c] : channels) {
      for (double v : c.values) ASSERT_TRUE(std::isfinite(v)) << target;
    }
    // At the key (sample 25) r_shoulder sits at rotateY = 90 deg exactly
    // and l_hip too; r_hip at -90.
    EXPECT_NEAR(channels.at("r_shoulder/rotateY.ANGLE").values[25], 90.0, 1e-9);
    EXPECT_NEAR(channels.at("l_hip/rotateY.ANGLE").values[25], 90.0, 1e-9);
    EXPECT_NEAR(channels.at("r_hip/rotateY.ANGLE").values[25], -90.0, 1e-9);
    // A turn about Y alone stays about Y through the lock: rotateY goes
    // on to 180 (no flip to Z = X = 180 with Y coming back down), and
    // rotateZ/rotateX stay 0.
    EXPECT_NEAR(channels.at("l_hip/rotateY.ANGLE").values[50], 180.0, 1e-9);
    EXPECT_LT(MaxAngleStepDeg(channels, "l_hip/rotateY.ANGLE"), 3.61);
    for (const char* t : {"l_hip/rotateZ.ANGLE", "l_hip/rotateX.ANGLE",
                          "r_hip/rotateZ.ANGLE", "r_hip/rotateX.ANGLE"}) {
      EXPECT_LT(MaxAngleStepDeg(channels, t), 1e-9) << t;
    }
    // Whatever r_shoulder does near the lock, nothing spins by 360.
    for (const char* a : {"rotateZ", "rotateY", "rotateX"}) {
      const std::string target = std::string("r_shoulder/") + a + ".ANGLE";
      EXPECT_LT(MaxAngleStepDeg(channels, target), 180.0) << target;
    }
  }
}

// --- schema validation --------------------------------------------------

// Validates `dae` with xmllint against the official 1.4.1 schema, offline
// through the catalog next to it. Empty when valid, else xmllint's output.
std::string SchemaErrors(const std::string& dae, const std::string& log) {
  const std::string schema_dir = testing::SharedDataPath("collada/schema");
  const std::string command =
      "XML_CATALOG_FILES='" + schema_dir + "/catalog.xml' xmllint --nonet " +
      "--noout --schema '" + schema_dir + "/collada_schema_1_4_1.xsd' '" + dae +
      "' > '" + log + "' 2>&1";
  const int rc = std::system(command.c_str());
  if (rc == 0) return "";
  return "exit " + std::to_string(rc) + ":\n" + ReadFile(log).value_or("");
}

class ColladaSchemaTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (testing::FindOnPath("xmllint").empty()) {
      GTEST_SKIP() << "xmllint not on PATH (apt install libxml2-utils): "
                      "schema validation skipped";
    }
    PB_REQUIRE_SHARED_DATA("collada/schema/collada_schema_1_4_1.xsd");
    PB_REQUIRE_SHARED_DATA("collada/schema/catalog.xml");
    dir_ = testing::TempDir("collada-schema");
  }
  std::string dir_;
};

TEST_F(ColladaSchemaTest, HumanoidExportValidates) {
  const Skeleton s = DefaultHumanoid();
  ColladaExportOptions options;
  options.source_comment = "from a test & <with> markup";
  const std::string path = dir_ + "/humanoid.dae";
  ASSERT_TRUE(SaveColladaAnimation(path, s, GestureTrack(s), options));
  EXPECT_EQ(SchemaErrors(path, dir_ + "/humanoid.log"), "");
}

TEST_F(ColladaSchemaTest, SanitizedNamesValidate) {
  const Skeleton s = OddlyNamedSkeleton();
  const std::string path = dir_ + "/odd.dae";
  ASSERT_TRUE(SaveColladaAnimation(path, s, TwoKeys(s), {}));
  EXPECT_EQ(SchemaErrors(path, dir_ + "/odd.log"), "");
}

TEST_F(ColladaSchemaTest, MayaFormValidates) {
  const Skeleton s = TwistedHumanoid();
  ColladaExportOptions options = MayaOptions();
  options.source_comment = "maya form";
  std::string path = dir_ + "/maya.dae";
  ASSERT_TRUE(SaveColladaAnimation(path, s, GestureTrack(s), options));
  EXPECT_NE(ReadFile(path).value_or("").find("/translate\""), std::string::npos);
  EXPECT_EQ(SchemaErrors(path, dir_ + "/maya.log"), "");
  path = dir_ + "/maya-gimbal.dae";
  ASSERT_TRUE(SaveColladaAnimation(path, s, GimbalTrack(s), options));
  EXPECT_EQ(SchemaErrors(path, dir_ + "/maya-gimbal.log"), "");
  const Skeleton odd = OddlyNamedSkeleton();
  path = dir_ + "/maya-odd.dae";
  ASSERT_TRUE(SaveColladaAnimation(path, odd, TwoKeys(odd), options));
  EXPECT_EQ(SchemaErrors(path, dir_ + "/maya-odd.log"), "");
}

TEST_F(ColladaSchemaTest, ValidatorRejectsABrokenDocument) {
  // Guards the guard: a document with an empty <library_animations> must fail.
  const Skeleton s = DefaultHumanoid();
  Result<std::string> text = WriteColladaAnimation(s, GestureTrack(s), {});
  ASSERT_TRUE(text);
  Parsed p;
  Parse(*text, p);
  pugi::xml_node library = p.root.child("library_animations");
  while (library.first_child()) library.remove_child(library.first_child());
  const std::string path = dir_ + "/broken.dae";
  ASSERT_TRUE(p.doc.save_file(path.c_str()));
  EXPECT_NE(SchemaErrors(path, dir_ + "/broken.log"), "");
}

}  // namespace
}  // namespace pb
