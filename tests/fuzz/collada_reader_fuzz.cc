// tests/fuzz/collada_reader_fuzz.cc: libFuzzer target for the COLLADA
// skeleton reader (core/formats/collada_reader.h), the animation reader
// (core/formats/collada_animation.h) and the geometry reader
// (core/formats/collada_geometry.h), fed from memory. The input is parsed
// once into a ColladaDocument (core/formats/collada_document.h), as
// callers that want several readers do, and every read below is of that
// document; a parse that fails must fail as the readers fail on the bytes,
// and the skeleton read from the bytes must be the document's.
//
// Any input may fail, but never crash or hang; an error names the file and
// its line (or byte offset) lies within the input. Whatever reads must be a
// skeleton BuildSkeleton() accepts, in the reader's joint order: parents
// before children, unique non-empty names, skin joints in range. Inputs
// that read are read once more with the bind pose as rest pose, and once
// more from their COLLADA 1.5 kinematics models (kinematic axes naming
// joints in range, chains BuildSkeleton() accepts).
//
// Every input also goes through ReadColladaAnimations: whatever reads must
// have consistent channels (node and element in range, one value block and
// interpolation per key, times non-decreasing, clips naming real channels),
// every channel evaluates to finite values at and between its keys, and
// when the skeleton reads too, poses sample (or fail with an error) at a
// few frames.
//
// Every input also goes through ReadColladaGeometry, with the skeleton
// when it reads and with an empty one: whatever reads must be consistent
// (triangle indices within the vertices, one normal per vertex or none,
// unit or zero normals, finite positions, rigid joints and skinned
// influence joints within the skeleton, influence ranges that cover the
// arrays, weights that sum to 1 or 0). An error names the file and a line
// within the input, as above.
//
// The input's bytes are also read as one number list, and each token must
// come out as std::from_chars reads it, bit for bit, with the same tokens
// bad (the readers' own short path for plain decimals must not differ).
//
// The instancing limits are a tenth of the defaults: the reader is linear in
// them, but 200'000 joints under the sanitizers take longer than the 10 s
// timeout, which should flag work that grows faster than that.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include <cmath>

#include "core/formats/collada_animation.h"
#include "core/formats/collada_document.h"
#include "core/formats/collada_geometry.h"
#include "core/formats/collada_reader.h"
#include "core/formats/internal/collada_common.h"
#include "core/skeleton/skeleton_builder.h"

namespace {

void CheckError(const pb::Error& e, std::string_view bytes) {
  if (e.file != "fuzz.dae") std::abort();
  // Every line the decoded text has ends in a '\n' that the input holds in
  // some encoding (one 0x0A byte in UTF-8 and ISO-8859-1, one in each
  // UTF-16 code unit 0x000A).
  const auto lines = static_cast<int64_t>(std::count(bytes.begin(), bytes.end(), '\n')) + 1;
  if (e.line < 0 || e.line > lines) std::abort();
  if (e.line > 0 && e.column < 1) std::abort();
  if (e.byte_offset > static_cast<int64_t>(bytes.size())) std::abort();
}

void CheckNumbers(std::string_view bytes) {
  pb::collada_internal::NumberList got;
  pb::collada_internal::ReadNumberList(bytes, &got);
  size_t i = 0;
  size_t bad = 0;
  for (std::string_view token : pb::collada_internal::Tokens(bytes)) {
    if (i >= got.values.size()) std::abort();
    std::string_view digits = token;
    if (digits[0] == '+') digits.remove_prefix(1);
    double want = 0.0;
    const auto [stop, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), want);
    const bool ok = ec == std::errc() && stop == digits.data() + digits.size() && std::isfinite(want);
    if (ok != !std::isnan(got.values[i])) std::abort();
    if (ok && std::bit_cast<uint64_t>(want) != std::bit_cast<uint64_t>(got.values[i])) std::abort();
    if (!ok && (bad >= got.bad.size() || got.bad[bad++] != token)) std::abort();
    ++i;
  }
  if (i != got.values.size() || bad != got.bad.size()) std::abort();
}

size_t CountRaw(const pb::RawJoint& j) {
  size_t n = 1;
  for (const pb::RawJoint& c : j.children) n += CountRaw(c);
  return n;
}

void CheckSkeleton(const pb::ColladaSkeleton& s) {
  const size_t n = s.joints.size();
  if (n == 0) std::abort();
  std::unordered_set<std::string> names;
  size_t roots = 0;
  for (size_t j = 0; j < n; ++j) {
    const pb::ColladaJoint& joint = s.joints[j];
    if (joint.name.empty() || !names.insert(joint.name).second) std::abort();
    if (joint.parent != pb::Skeleton::kNoParent &&
        (joint.parent < 0 || static_cast<size_t>(joint.parent) >= j)) {
      std::abort();
    }
    if (joint.parent == pb::Skeleton::kNoParent) ++roots;
  }
  if (s.roots.size() != roots || s.skeleton.roots.size() != roots) std::abort();
  size_t raw = 0;
  for (const pb::RawJoint& r : s.skeleton.roots) raw += CountRaw(r);
  if (raw != n) std::abort();
  for (const pb::ColladaSkin& skin : s.skins) {
    if (skin.joints.size() != skin.joint_names.size()) std::abort();
    for (int j : skin.joints) {
      if (j < -1 || j >= static_cast<int>(n)) std::abort();
    }
  }
  // Limits a solver can use: ranges in order, within a turn.
  std::vector<const pb::RawJoint*> stack;
  for (const pb::RawJoint& r : s.skeleton.roots) stack.push_back(&r);
  while (!stack.empty()) {
    const pb::RawJoint* j = stack.back();
    stack.pop_back();
    const pb::JointLimit& l = j->limit;
    if (l.type == pb::JointType::kHinge &&
        !(l.min_rad <= l.max_rad && l.min_rad >= -4.0 && l.max_rad <= 4.0)) {
      std::abort();
    }
    if (l.type == pb::JointType::kBall &&
        !(l.twist_min_rad <= l.twist_max_rad && l.swing_a_neg_rad >= 0 && l.swing_a_pos_rad >= 0 &&
          l.swing_b_neg_rad >= 0 && l.swing_b_pos_rad >= 0)) {
      std::abort();
    }
    for (const pb::RawJoint& c : j->children) stack.push_back(&c);
  }
  for (const pb::ColladaKinematicAxis& axis : s.kinematic_axes) {
    if (axis.joint < 0 || static_cast<size_t>(axis.joint) >= n) std::abort();
    if (!(std::abs(axis.axis.norm() - 1.0) < 1e-9)) std::abort();
  }
  // Chains (from kinematics models) must name joints on one branch, which
  // BuildSkeleton checks.
  auto built = pb::BuildSkeleton(s.skeleton);
  if (!built || static_cast<size_t>(built->num_joints()) != n) std::abort();
  for (size_t j = 0; j < n; ++j) {
    const int i = static_cast<int>(j);
    if (built->name(i) != s.joints[j].name) std::abort();
    if (built->parent(i) != s.joints[j].parent) std::abort();
  }
}

void CheckAnimations(const pb::ColladaAnimations& a) {
  for (const pb::ColladaChannel& c : a.channels) {
    if (c.node < 0 || static_cast<size_t>(c.node) >= a.nodes.size()) std::abort();
    const pb::ColladaNode& node = a.nodes[static_cast<size_t>(c.node)];
    if (c.element < 0 || static_cast<size_t>(c.element) >= node.elements.size()) std::abort();
    const pb::ColladaTransformElement& e = node.elements[static_cast<size_t>(c.element)];
    if (e.first < 0 || e.count < 0 ||
        static_cast<size_t>(e.first) + static_cast<size_t>(e.count) > node.values.size()) {
      std::abort();
    }
    const auto count = static_cast<size_t>(e.count);
    if (c.value_count < 1 || c.first_value < 0 ||
        static_cast<size_t>(c.first_value + c.value_count) > count) {
      std::abort();
    }
    const size_t keys = c.times_s.size();
    const auto vc = static_cast<size_t>(c.value_count);
    if (c.values.size() != keys * vc || c.interpolations.size() != keys) std::abort();
    if (!c.in_tangents.empty() && c.in_tangents.size() != 2 * keys * vc) std::abort();
    if (!c.out_tangents.empty() && c.out_tangents.size() != 2 * keys * vc) std::abort();
    for (size_t k = 0; k + 1 < keys; ++k) {
      if (!(c.times_s[k] <= c.times_s[k + 1])) std::abort();
    }
    // Values at and half way between the first keys are numbers (the
    // inputs are finite and, below 1e100, cannot overflow in the cubics).
    // A few keys only: the fuzzer's time limit is for the reader.
    double largest = 0.0;
    for (const std::vector<double>* v : {&c.times_s, &c.values, &c.in_tangents, &c.out_tangents}) {
      for (double x : *v) largest = std::max(largest, std::abs(x));
    }
    for (size_t k = 0; largest < 1e100 && k < keys && k < 4; ++k) {
      for (double t : {c.times_s[k], k + 1 < keys ? 0.5 * (c.times_s[k] + c.times_s[k + 1])
                                                  : c.times_s[k] + 1.0}) {
        for (double v : pb::EvaluateChannel(c, t)) {
          if (std::isnan(v)) std::abort();
        }
      }
    }
  }
  for (const pb::ColladaClip& clip : a.clips) {
    if (!(clip.start_s <= clip.end_s)) std::abort();
    for (int ch : clip.channels) {
      if (ch < 0 || static_cast<size_t>(ch) >= a.channels.size()) std::abort();
    }
  }
}

void CheckPoses(const pb::ColladaSkeleton& s, const pb::ColladaAnimations& a,
                std::string_view bytes) {
  auto built = pb::BuildSkeleton(s.skeleton);
  if (!built) std::abort();
  pb::ColladaSampleOptions options;
  options.fps = 4.0;
  options.end_s = a.start_s + 1.0;  // at most 5 frames
  options.start_s = a.start_s;
  auto sampled = pb::SampleColladaAnimation(s, *built, a, options);
  if (!sampled) {
    if (sampled.error().line > 0) CheckError(sampled.error(), bytes);
    return;
  }
  if (sampled->poses.size() != sampled->times_s.size()) std::abort();
  for (const pb::Pose& p : sampled->poses) {
    if (p.local_rotations.size() != s.joints.size()) std::abort();
    for (const pb::Quat& q : p.local_rotations) {
      if (!pb::IsUnit(q, 1e-6)) std::abort();
    }
  }
}

void CheckGeometry(const pb::ColladaGeometry& g, const pb::ColladaSkeleton& s) {
  const auto joints = static_cast<int>(s.joints.size());
  for (const pb::ColladaMesh& m : g.meshes) {
    const size_t n = m.positions.size();
    if (m.source_vertices.size() != n) std::abort();
    if (!m.normals.empty() && m.normals.size() != n) std::abort();
    if (m.triangles.size() % 3 != 0) std::abort();
    for (uint32_t i : m.triangles) {
      if (i >= n) std::abort();
    }
    for (const Eigen::Vector3d& p : m.positions) {
      if (!p.allFinite()) std::abort();
    }
    for (const Eigen::Vector3d& v : m.normals) {
      if (!v.isZero() && std::abs(v.norm() - 1.0) > 1e-9) std::abort();
    }
    int64_t triangles = 0;
    for (const pb::ColladaPrimitiveGroup& gr : m.groups) {
      if (gr.first_triangle != triangles || gr.triangle_count < 0) std::abort();
      triangles += gr.triangle_count;
    }
    if (static_cast<size_t>(triangles) * 3 != m.triangles.size()) std::abort();
    if (m.kind == pb::ColladaMeshKind::kRigid) {
      if (m.joint < -1 || m.joint >= joints) std::abort();
      continue;
    }
    if (m.influence_begin.size() != n + 1 || m.influence_begin.front() != 0) std::abort();
    const size_t count = m.influence_joints.size();
    if (m.influence_entries.size() != count || m.influence_weights.size() != count ||
        m.influence_begin.back() != count) {
      std::abort();
    }
    for (size_t v = 0; v < n; ++v) {
      if (m.influence_begin[v] > m.influence_begin[v + 1]) std::abort();
      double sum = 0.0;
      for (uint32_t i = m.influence_begin[v]; i < m.influence_begin[v + 1]; ++i) {
        sum += m.influence_weights[i];
      }
      // Normalised, unless the total was not positive (then as written).
      if (std::isfinite(sum) && sum > 0.0 && std::abs(sum - 1.0) > 1e-9) {
        bool written = false;
        for (uint32_t i = m.influence_begin[v]; i < m.influence_begin[v + 1]; ++i) {
          written = written || m.influence_weights[i] < 0.0;
        }
        if (!written) std::abort();
      }
    }
    for (size_t i = 0; i < count; ++i) {
      if (m.influence_joints[i] < -1 || m.influence_joints[i] >= joints) std::abort();
      if (m.influence_entries[i] < -1 ||
          m.influence_entries[i] >= static_cast<int>(m.inverse_bind_model.size())) {
        std::abort();
      }
    }
  }
}

void RunGeometry(const pb::ColladaDocument& doc, std::string_view bytes,
                 const pb::ColladaSkeleton& s) {
  pb::ColladaGeometryOptions options;
  options.max_scene_nodes = 20'000;
  options.max_vertices = 1'000'000;
  options.max_triangles = 2'000'000;
  options.max_indices = 10'000'000;
  options.max_meshes = 10'000;
  options.max_groups = 100'000;
  auto g = pb::ReadColladaGeometry(doc, s, options);
  if (!g) {
    CheckError(g.error(), bytes);
    return;
  }
  CheckGeometry(*g, s);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  CheckNumbers(bytes);
  auto parsed = pb::ColladaDocument::Parse(std::string(bytes), "fuzz.dae");
  if (!parsed) {
    CheckError(parsed.error(), bytes);
    // The readers' own parse gives the same error (it is the same code;
    // this checks that nothing but the parse failed).
    auto direct = pb::ReadColladaSkeleton(bytes, "fuzz.dae");
    if (direct || direct.error().ToString() != parsed.error().ToString()) std::abort();
    return 0;
  }
  const pb::ColladaDocument& doc = *parsed;
  pb::ColladaReadOptions options;
  options.max_scene_nodes = 20'000;
  options.max_skin_joints = 20'000;
  pb::ColladaAnimationOptions animation_options;
  animation_options.max_channels = 10'000;
  animation_options.max_keys = 2'000'000;
  auto animations = pb::ReadColladaAnimations(doc, animation_options);
  if (!animations) {
    CheckError(animations.error(), bytes);
  } else {
    CheckAnimations(*animations);
  }
  RunGeometry(doc, bytes, pb::ColladaSkeleton{});
  // The kinematics models on their own, whatever the visual scene holds
  // (without a model, a kNotFound error at once).
  {
    pb::ColladaReadOptions kinematics = options;
    kinematics.source = pb::ColladaSkeletonSource::kKinematicsModels;
    auto model = pb::ReadColladaSkeleton(doc, kinematics);
    if (!model) {
      CheckError(model.error(), bytes);
    } else {
      CheckSkeleton(*model);
    }
  }
  auto scene = pb::ReadColladaSkeleton(doc, options);
  // The byte path (its own private parse) gives the same skeleton or error.
  {
    auto direct = pb::ReadColladaSkeleton(bytes, "fuzz.dae", options);
    if (direct.has_value() != scene.has_value()) std::abort();
    if (!direct && direct.error().ToString() != scene.error().ToString()) std::abort();
    if (direct && (direct->joints.size() != scene->joints.size() ||
                   direct->notes != scene->notes)) {
      std::abort();
    }
  }
  if (!scene) {
    CheckError(scene.error(), bytes);
    return 0;
  }
  CheckSkeleton(*scene);
  RunGeometry(doc, bytes, *scene);
  if (animations) CheckPoses(*scene, *animations, bytes);
  pb::ColladaReadOptions bind = options;
  bind.rest_pose = pb::ColladaRestPose::kBindPose;
  auto bound = pb::ReadColladaSkeleton(doc, bind);
  if (!bound) {
    CheckError(bound.error(), bytes);
    return 0;
  }
  CheckSkeleton(*bound);
  return 0;
}
