#include "core/formats/collada_writer.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <numbers>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <pugixml.hpp>

#include "core/io/file.h"
#include "core/math/euler.h"

namespace pb {
namespace {

constexpr const char* kColladaNamespace =
    "http://www.collada.org/2005/11/COLLADASchema";
constexpr const char* kCollada15Namespace =
    "http://www.collada.org/2008/03/COLLADASchema";
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// Frame-number rounding slack: start_s * fps that lands 1e-9 above an integer
// through floating-point noise (0.28 * 25 = 7.000000000000001) still starts at
// that frame rather than the next one.
constexpr double kFrameEpsilon = 1e-9;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

void AppendNumber(std::string& out, double value) {
  // Shortest text that reads back as the same double: exact round trip, and
  // far below the 1e-6 m the importers need.
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  if (ec != std::errc()) {
    out += '0';  // Unreachable: 32 chars hold any double.
    return;
  }
  out.append(buffer, end);
}

// COLLADA matrices are row-major text.
void AppendMatrix(std::string& out, const Transform& t) {
  const Eigen::Matrix4d m = t.ToMatrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (r != 0 || c != 0) out += ' ';
      AppendNumber(out, m(r, c));
    }
  }
}

// Rewrites `name` into an XML NCName: ASCII letters, digits, '_', '-', '.',
// not starting with a digit, '-' or '.'. Each other character (each UTF-8
// code point, not each byte) becomes one '_'.
std::string ToNcName(std::string_view name) {
  std::string out;
  out.reserve(name.size() + 1);
  for (size_t i = 0; i < name.size(); ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    const bool ascii_ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                          (c >= '0' && c <= '9') || c == '_' || c == '-' ||
                          c == '.';
    if (ascii_ok) {
      out += static_cast<char>(c);
    } else if ((c & 0xC0) != 0x80) {  // Not a UTF-8 continuation byte.
      out += '_';
    }
  }
  if (out.empty() || !((out[0] >= 'a' && out[0] <= 'z') ||
                       (out[0] >= 'A' && out[0] <= 'Z') || out[0] == '_')) {
    out.insert(out.begin(), '_');
  }
  return out;
}

// Hands out document-unique ids: the wanted one, or with "_2", "_3", ...
class IdAllocator {
 public:
  std::string Take(const std::string& wanted) {
    std::string id = wanted;
    for (int n = 2; !used_.insert(id).second; ++n) {
      id = wanted + "_" + std::to_string(n);
    }
    return id;
  }

 private:
  std::unordered_set<std::string> used_;
};

std::string UtcNowIso8601() {
  using namespace std::chrono;
  const auto now = floor<seconds>(system_clock::now());
  const auto day = floor<days>(now);
  const year_month_day ymd{day};
  const hh_mm_ss<seconds> hms{now - day};
  char buffer[32];
  std::snprintf(
      buffer, sizeof(buffer), "%04d-%02u-%02uT%02ld:%02ld:%02ldZ",
      static_cast<int>(ymd.year()), static_cast<unsigned>(ymd.month()),
      static_cast<unsigned>(ymd.day()), static_cast<long>(hms.hours().count()),
      static_cast<long>(hms.minutes().count()),
      static_cast<long>(hms.seconds().count()));
  return buffer;
}

pugi::xml_node Child(pugi::xml_node parent, const char* name) {
  return parent.append_child(name);
}

void SetText(pugi::xml_node node, const std::string& text) {
  node.append_child(pugi::node_pcdata).set_value(text.c_str());
}

struct Param {
  const char* name;
  const char* type;
};

// <source id> with one array and an accessor of `count` elements of `stride`
// values, described by named <param>s (Blender skips unnamed params).
void AppendSource(pugi::xml_node animation, IdAllocator& ids,
                  const std::string& id, const char* array_element,
                  const std::string& values, size_t count, int stride,
                  std::initializer_list<Param> params) {
  pugi::xml_node source = Child(animation, "source");
  source.append_attribute("id") = id.c_str();
  const std::string array_id = ids.Take(id + "-array");
  pugi::xml_node array = Child(source, array_element);
  array.append_attribute("id") = array_id.c_str();
  array.append_attribute("count") =
      std::to_string(count * static_cast<size_t>(stride)).c_str();
  SetText(array, values);
  pugi::xml_node accessor =
      Child(Child(source, "technique_common"), "accessor");
  accessor.append_attribute("source") = ("#" + array_id).c_str();
  accessor.append_attribute("count") = std::to_string(count).c_str();
  accessor.append_attribute("stride") = std::to_string(stride).c_str();
  for (const Param& p : params) {
    pugi::xml_node param = Child(accessor, "param");
    param.append_attribute("name") = p.name;
    param.append_attribute("type") = p.type;
  }
}

// Ids of one <animation>: its own, and "<prefix>-time",
// "<prefix>-<output>", "<prefix>-interpolation", "<prefix>-sampler" for its
// parts (taken in that order).
struct AnimationIds {
  std::string animation, prefix, output;
};

// One <animation> in `library` with TIME, output and INTERPOLATION
// sources, a sampler and a channel to `target`.
void AppendAnimation(pugi::xml_node library, IdAllocator& ids, const AnimationIds& names,
                     const std::string& times, const std::string& values,
                     const std::string& interpolations, size_t num_samples,
                     int stride, std::initializer_list<Param> params,
                     const std::string& target) {
  pugi::xml_node animation = Child(library, "animation");
  animation.append_attribute("id") = ids.Take(names.animation).c_str();
  const std::string input_id = ids.Take(names.prefix + "-time");
  const std::string output_id = ids.Take(names.prefix + "-" + names.output);
  const std::string interp_id = ids.Take(names.prefix + "-interpolation");
  const std::string sampler_id = ids.Take(names.prefix + "-sampler");
  AppendSource(animation, ids, input_id, "float_array", times, num_samples, 1,
               {{"TIME", "float"}});
  AppendSource(animation, ids, output_id, "float_array", values, num_samples,
               stride, params);
  AppendSource(animation, ids, interp_id, "Name_array", interpolations,
               num_samples, 1, {{"INTERPOLATION", "Name"}});
  pugi::xml_node sampler = Child(animation, "sampler");
  sampler.append_attribute("id") = sampler_id.c_str();
  const std::pair<const char*, const std::string*> inputs[] = {
      {"INPUT", &input_id},
      {"OUTPUT", &output_id},
      {"INTERPOLATION", &interp_id}};
  for (const auto& [semantic, id] : inputs) {
    pugi::xml_node input = Child(sampler, "input");
    input.append_attribute("semantic") = semantic;
    input.append_attribute("source") = ("#" + *id).c_str();
  }
  pugi::xml_node channel = Child(animation, "channel");
  channel.append_attribute("source") = ("#" + sampler_id).c_str();
  channel.append_attribute("target") = target.c_str();
}

// <rotate sid>axis angle_deg</rotate>.
void AppendRotate(pugi::xml_node node, const char* sid, const char* axis,
                  double angle_deg) {
  pugi::xml_node rotate = Child(node, "rotate");
  rotate.append_attribute("sid") = sid;
  std::string text = axis;
  text += ' ';
  AppendNumber(text, angle_deg);
  SetText(rotate, text);
}

void AppendVector(std::string& out, const Vec3& v) {
  for (int i = 0; i < 3; ++i) {
    if (i != 0) out += ' ';
    AppendNumber(out, v[i]);
  }
}

// The sampled channels of one joint in the decomposed form.
struct DecomposedJoint {
  std::string rotate[3];  // Z, Y, X angles in degrees, one per sample
  std::string translate;  // joint 0 only: X Y Z per sample
  EulerZyx previous;      // the last sample's angles
  bool translation_moves = false;
};

struct StringWriter : pugi::xml_writer {
  std::string out;
  void write(const void* data, size_t size) override {
    out.append(static_cast<const char*>(data), size);
  }
};

// COLLADA 1.5 sids may hold no '.' (nor '/'); ids may.
std::string Sid(const std::string& id) {
  std::string sid = id;
  std::replace(sid.begin(), sid.end(), '.', '_');
  return sid;
}

std::string Numbers(std::initializer_list<double> values) {
  std::string out;
  for (double v : values) {
    if (!out.empty()) out += ' ';
    AppendNumber(out, v);
  }
  return out;
}

void AppendRigid(pugi::xml_node parent, const Transform& t) {
  SetText(Child(parent, "translate"),
          Numbers({t.translation_m.x(), t.translation_m.y(), t.translation_m.z()}));
  const Eigen::AngleAxisd aa(t.rotation);
  SetText(Child(parent, "rotate"),
          Numbers({aa.axis().x(), aa.axis().y(), aa.axis().z(), aa.angle() * kRadToDeg}));
}

void AppendRevolute(pugi::xml_node joint, const char* sid, const Vec3& axis,
                    std::optional<std::pair<double, double>> limits_rad) {
  pugi::xml_node revolute = Child(joint, "revolute");
  revolute.append_attribute("sid") = sid;
  SetText(Child(revolute, "axis"), Numbers({axis.x(), axis.y(), axis.z()}));
  if (!limits_rad) return;
  pugi::xml_node limits = Child(revolute, "limits");
  SetText(Child(limits, "min"), Numbers({limits_rad->first * kRadToDeg}));
  SetText(Child(limits, "max"), Numbers({limits_rad->second * kRadToDeg}));
}

// The <joint> of one skeleton joint (see the header for the mapping).
void AppendJoint(pugi::xml_node library, const std::string& id, const std::string& name,
                 const JointLimit& limit) {
  pugi::xml_node joint = Child(library, "joint");
  joint.append_attribute("id") = id.c_str();
  joint.append_attribute("name") = name.c_str();
  if (limit.type == JointType::kHinge) {
    AppendRevolute(joint, "axis", limit.hinge_axis, std::pair{limit.min_rad, limit.max_rad});
    return;
  }
  pugi::xml_node exact;
  if (limit.type == JointType::kBall) {
    const Vec3 b = limit.twist_axis.cross(limit.swing_axis_a);
    AppendRevolute(joint, "twist", limit.twist_axis,
                   std::pair{limit.twist_min_rad, limit.twist_max_rad});
    AppendRevolute(joint, "swing_a", limit.swing_axis_a,
                   std::pair{-limit.swing_a_neg_rad, limit.swing_a_pos_rad});
    AppendRevolute(joint, "swing_b", b, std::pair{-limit.swing_b_neg_rad, limit.swing_b_pos_rad});
  } else {
    AppendRevolute(joint, "x", Vec3::UnitX(), std::nullopt);
    AppendRevolute(joint, "y", Vec3::UnitY(), std::nullopt);
    AppendRevolute(joint, "z", Vec3::UnitZ(), std::nullopt);
  }
  pugi::xml_node extra = Child(joint, "extra");
  extra.append_attribute("type") = "posebridge-limit";
  pugi::xml_node technique = Child(extra, "technique");
  technique.append_attribute("profile") = "posebridge";
  if (limit.type == JointType::kFree) {
    Child(technique, "free_limit");
    return;
  }
  exact = Child(technique, "ball_limit");
  const Vec3& t = limit.twist_axis;
  const Vec3& a = limit.swing_axis_a;
  exact.append_attribute("twist_axis") = Numbers({t.x(), t.y(), t.z()}).c_str();
  exact.append_attribute("swing_axis_a") = Numbers({a.x(), a.y(), a.z()}).c_str();
  exact.append_attribute("swing_a_rad") =
      Numbers({limit.swing_a_neg_rad, limit.swing_a_pos_rad}).c_str();
  exact.append_attribute("swing_b_rad") =
      Numbers({limit.swing_b_neg_rad, limit.swing_b_pos_rad}).c_str();
  exact.append_attribute("twist_rad") = Numbers({limit.twist_min_rad, limit.twist_max_rad}).c_str();
}

// <library_joints>, <library_kinematics_models>,
// <library_articulated_systems> (one per chain) and
// <library_kinematics_scenes>, after the visual scene; returns the
// kinematics scene's id.
Result<std::string> AppendKinematics(pugi::xml_node root, const Skeleton& skeleton,
                                     const std::vector<std::string>& joint_ids, IdAllocator& ids) {
  const auto parents = skeleton.parents();
  const auto rest = skeleton.rest_locals();
  const auto n = static_cast<size_t>(skeleton.num_joints());
  for (const Chain& chain : skeleton.chains()) {
    if (parents[static_cast<size_t>(chain.joints.front())] == Skeleton::kNoParent) {
      return Fail(ErrorCode::kInvalidArgument,
                  "COLLADA 1.5 export: chain '" + chain.name + "' starts at the root joint '" +
                      skeleton.name(chain.joints.front()) +
                      "'; a kinematics chain starts below a link (<frame_origin>), and a "
                      "root has none above it");
    }
  }
  const std::string model_id = ids.Take("posebridge-kinematics");
  // One sid scope for the model's joints and links, kept apart ("_link")
  // because tools resolve a SIDREF breadth-first through both; Sid() may
  // map two ids onto one sid, so every sid is allocated.
  IdAllocator sids;
  std::vector<std::string> joint_sid(n), link_sid(n);
  for (size_t j = 0; j < n; ++j) {
    if (parents[j] != Skeleton::kNoParent) joint_sid[j] = sids.Take(Sid(joint_ids[j]));
  }
  for (size_t j = 0; j < n; ++j) link_sid[j] = sids.Take(Sid(joint_ids[j]) + "_link");
  pugi::xml_node joints = Child(root, "library_joints");
  pugi::xml_node model = Child(Child(root, "library_kinematics_models"), "kinematics_model");
  model.append_attribute("id") = model_id.c_str();
  model.append_attribute("name") = "posebridge skeleton";
  pugi::xml_node common = Child(model, "technique_common");
  for (size_t j = 0; j < n; ++j) {
    if (parents[j] == Skeleton::kNoParent) continue;
    const std::string joint_id = ids.Take(joint_ids[j] + "-joint");
    AppendJoint(joints, joint_id, joint_ids[j], skeleton.limits()[j]);
    pugi::xml_node instance = Child(common, "instance_joint");
    instance.append_attribute("url") = ("#" + joint_id).c_str();
    instance.append_attribute("sid") = joint_sid[j].c_str();
    instance.append_attribute("name") = joint_ids[j].c_str();
  }
  if (!joints.first_child()) root.remove_child(joints);  // joint+: none for lone roots
  // The links nest as the joints do; parents come first in the flat order.
  std::vector<pugi::xml_node> links(n);
  for (size_t j = 0; j < n; ++j) {
    const int p = parents[j];
    pugi::xml_node link;
    if (p == Skeleton::kNoParent) {
      link = Child(common, "link");
      AppendRigid(link, rest[j]);
    } else {
      pugi::xml_node attachment = Child(links[static_cast<size_t>(p)], "attachment_full");
      attachment.append_attribute("joint") = (model_id + "/" + joint_sid[j]).c_str();
      AppendRigid(attachment, rest[j]);
      link = Child(attachment, "link");
    }
    link.append_attribute("sid") = link_sid[j].c_str();
    link.append_attribute("name") = joint_ids[j].c_str();
    links[j] = link;
  }
  pugi::xml_node systems = Child(root, "library_articulated_systems");
  std::vector<std::string> system_ids;
  for (const Chain& chain : skeleton.chains()) {
    const std::string id = ids.Take(ToNcName(chain.name) + "-chain");
    system_ids.push_back(id);
    pugi::xml_node system = Child(systems, "articulated_system");
    system.append_attribute("id") = id.c_str();
    system.append_attribute("name") = chain.name.c_str();
    pugi::xml_node kinematics = Child(system, "kinematics");
    Child(kinematics, "instance_kinematics_model").append_attribute("url") =
        ("#" + model_id).c_str();
    pugi::xml_node technique = Child(kinematics, "technique_common");
    const auto above = static_cast<size_t>(parents[static_cast<size_t>(chain.joints.front())]);
    Child(technique, "frame_origin").append_attribute("link") =
        (model_id + "/" + link_sid[above]).c_str();
    pugi::xml_node tip = Child(technique, "frame_tip");
    tip.append_attribute("link") =
        (model_id + "/" + link_sid[static_cast<size_t>(chain.joints.back())]).c_str();
    const Vec3& e = chain.effector_offset_m;
    SetText(Child(tip, "translate"), Numbers({e.x(), e.y(), e.z()}));
  }
  if (!systems.first_child()) root.remove_child(systems);
  const std::string scene_id = ids.Take("posebridge-kinematics-scene");
  pugi::xml_node scene = Child(Child(root, "library_kinematics_scenes"), "kinematics_scene");
  scene.append_attribute("id") = scene_id.c_str();
  pugi::xml_node instance = Child(scene, "instance_kinematics_model");
  instance.append_attribute("url") = ("#" + model_id).c_str();
  instance.append_attribute("sid") = "model";
  for (const std::string& id : system_ids) {
    Child(scene, "instance_articulated_system").append_attribute("url") = ("#" + id).c_str();
  }
  return scene_id;
}

}  // namespace

std::string_view ColladaTransformFormName(ColladaTransformForm form) {
  switch (form) {
    case ColladaTransformForm::kMatrix:
      return "matrix";
    case ColladaTransformForm::kDecomposedRotations:
      return "maya";
  }
  return "?";
}

std::string_view ColladaVersionName(ColladaVersion version) {
  return version == ColladaVersion::k150 ? "1.5" : "1.4.1";
}

Result<ColladaVersion> ParseColladaVersion(std::string_view name) {
  for (ColladaVersion version : {ColladaVersion::k141, ColladaVersion::k150}) {
    if (ColladaVersionName(version) == name) return version;
  }
  return Fail(ErrorCode::kInvalidArgument,
              "unknown COLLADA version '" + std::string(name) + "' (available: 1.4.1, 1.5)");
}

Result<ColladaTransformForm> ParseColladaTransformForm(std::string_view name) {
  for (ColladaTransformForm form : {ColladaTransformForm::kMatrix,
                                    ColladaTransformForm::kDecomposedRotations}) {
    if (ColladaTransformFormName(form) == name) return form;
  }
  return Fail(ErrorCode::kInvalidArgument,
              "unknown COLLADA transform form '" + std::string(name) +
                  "' (available: matrix, maya)");
}

Result<std::string> WriteColladaAnimation(const Skeleton& skeleton,
                                          const KeyPoseTrack& keys,
                                          const ColladaExportOptions& options) {
  if (keys.empty()) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA export: the key-pose track has no key pose");
  }
  if (!std::isfinite(options.fps) || options.fps <= 0.0) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA export: fps must be finite and > 0, got " +
                    std::to_string(options.fps));
  }
  const double start_s = options.start_s.value_or(keys.keys().front().time_s);
  const double end_s = options.end_s.value_or(keys.keys().back().time_s);
  if (!std::isfinite(start_s) || !std::isfinite(end_s)) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA export: start and end times must be finite");
  }
  if (end_s < start_s) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA export: end time " + std::to_string(end_s) +
                    " s lies before start time " + std::to_string(start_s) +
                    " s");
  }
  const ColladaTransformForm form = options.transform_form;
  if (form != ColladaTransformForm::kMatrix &&
      form != ColladaTransformForm::kDecomposedRotations) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA export: unknown transform form " +
                    std::to_string(static_cast<int>(form)) +
                    " (valid: matrix, maya)");
  }
  const bool decomposed = form == ColladaTransformForm::kDecomposedRotations;
  const double first_frame = std::floor(start_s * options.fps + kFrameEpsilon);
  const double last_frame =
      std::max(first_frame, std::ceil(end_s * options.fps - kFrameEpsilon));
  const double num_samples_d = last_frame - first_frame + 1.0;
  const auto num_joints = static_cast<size_t>(skeleton.num_joints());
  if (!(num_samples_d * static_cast<double>(num_joints) <=
        kMaxColladaMatrices)) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA export: " + std::to_string(num_samples_d) +
                    " samples of " + std::to_string(num_joints) +
                    " joints exceed the limit of " +
                    std::to_string(static_cast<int64_t>(kMaxColladaMatrices)) +
                    " matrices; lower fps or shorten the range");
  }
  // Frame numbers stay exact integers in a double (and fit int64_t).
  constexpr double kMaxFrame = 9007199254740992.0;  // 2^53
  if (!(std::abs(first_frame) <= kMaxFrame &&
        std::abs(last_frame) <= kMaxFrame)) {
    return Fail(ErrorCode::kInvalidArgument,
                "COLLADA export: the time range lies too far from 0 s for "
                "whole frame numbers at this fps");
  }
  const auto first = static_cast<int64_t>(first_frame);
  const auto num_samples = static_cast<size_t>(num_samples_d);

  // Sample every frame once; one text buffer of matrices per joint, or its
  // angles (and the root's translations) in the decomposed form.
  std::vector<std::string> matrices(decomposed ? 0 : num_joints);
  std::vector<DecomposedJoint> euler(decomposed ? num_joints : 0);
  std::string times;
  const auto parents = skeleton.parents();
  const auto rest = skeleton.rest_locals();
  for (size_t i = 0; i < num_samples; ++i) {
    const double t =
        static_cast<double>(first + static_cast<int64_t>(i)) / options.fps;
    Result<Pose> pose = keys.Sample(skeleton, t, options.interpolation);
    if (!pose) {
      Error error = pose.error();
      error.message = "COLLADA export: " + error.message;
      return Fail(std::move(error));
    }
    if (i != 0) times += ' ';
    AppendNumber(times, t);
    for (size_t j = 0; j < num_joints; ++j) {
      // The same local transform that LocalToModel composes.
      const Transform local{
          j == 0 ? pose->root_translation_m : rest[j].translation_m,
          pose->local_rotations[j]};
      if (decomposed) {
        // local = T * rest rotation * delta, delta = Rz * Ry * Rx.
        DecomposedJoint& d = euler[j];
        const Quat delta = rest[j].rotation.conjugate() * local.rotation;
        d.previous = EulerZyxNear(delta.normalized(), d.previous);
        const double angles[3] = {d.previous.z_rad, d.previous.y_rad,
                                  d.previous.x_rad};
        for (int a = 0; a < 3; ++a) {
          if (i != 0) d.rotate[a] += ' ';
          AppendNumber(d.rotate[a], angles[a] * kDegPerRad);
        }
        if (j == 0) {
          if (i != 0) d.translate += ' ';
          AppendVector(d.translate, local.translation_m);
          d.translation_moves = d.translation_moves ||
                                local.translation_m != rest[j].translation_m;
        }
        continue;
      }
      std::string& m = matrices[j];
      if (i != 0) m += '\n';
      AppendMatrix(m, local);
    }
  }

  pugi::xml_document doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "utf-8";
  pugi::xml_node root = Child(doc, "COLLADA");
  const bool v15 = options.version == ColladaVersion::k150;
  root.append_attribute("xmlns") = v15 ? kCollada15Namespace : kColladaNamespace;
  root.append_attribute("version") = v15 ? "1.5.0" : "1.4.1";

  pugi::xml_node asset = Child(root, "asset");
  pugi::xml_node contributor = Child(asset, "contributor");
  SetText(Child(contributor, "authoring_tool"), "posebridge");
  if (!options.source_comment.empty()) {
    SetText(Child(contributor, "comments"), options.source_comment);
  }
  const std::string now = UtcNowIso8601();
  SetText(Child(asset, "created"), now);
  SetText(Child(asset, "modified"), now);
  pugi::xml_node unit = Child(asset, "unit");
  unit.append_attribute("meter") = "1";
  unit.append_attribute("name") = "meter";
  SetText(Child(asset, "up_axis"), "Y_UP");

  IdAllocator ids;
  // Joint ids first, so that they keep their names whenever possible.
  ids.Take("Scene");
  std::vector<std::string> joint_ids(num_joints);
  for (size_t j = 0; j < num_joints; ++j) {
    joint_ids[j] = ids.Take(ToNcName(skeleton.name(static_cast<int>(j))));
  }

  pugi::xml_node animations = Child(root, "library_animations");
  std::string interpolations;
  interpolations.reserve(num_samples * 7);
  for (size_t i = 0; i < num_samples; ++i) {
    if (i != 0) interpolations += ' ';
    interpolations += "LINEAR";
  }
  for (size_t j = 0; j < num_joints && decomposed; ++j) {
    const std::string& jid = joint_ids[j];
    DecomposedJoint& d = euler[j];
    if (d.translation_moves) {
      const std::string base = jid + "-translate";
      AppendAnimation(animations, ids, {base, base, "output"}, times, d.translate,
                      interpolations, num_samples, 3,
                      {{"X", "float"}, {"Y", "float"}, {"Z", "float"}},
                      jid + "/translate");
    }
    const char* const sids[3] = {"rotateZ", "rotateY", "rotateX"};
    for (int a = 0; a < 3; ++a) {
      const std::string base = jid + "-" + sids[a];
      AppendAnimation(animations, ids, {base, base, "output"}, times, d.rotate[a],
                      interpolations, num_samples, 1, {{"ANGLE", "float"}},
                      jid + "/" + sids[a] + ".ANGLE");
      d.rotate[a].clear();
      d.rotate[a].shrink_to_fit();
    }
  }
  for (size_t j = 0; j < num_joints && !decomposed; ++j) {
    const std::string& jid = joint_ids[j];
    AppendAnimation(animations, ids, {jid + "-anim", jid, "matrix"}, times, matrices[j],
                    interpolations, num_samples, 16, {{"TRANSFORM", "float4x4"}},
                    jid + "/transform");
    matrices[j].clear();
    matrices[j].shrink_to_fit();
  }

  // The joint hierarchy: nodes nest as the skeleton does (parents come
  // before children in the flat order, so the parent node already exists).
  //
  // Blender 3.4 needs nothing more: for a JOINT node at the root of the
  // visual scene its importer adds an armature object on the fly and builds
  // one bone per JOINT node (head = the joint's rest position), with no skin
  // controller, mesh or wrapper node; tried and measured in
  // blender_roundtrip_test. It turns Y_UP into its Z_UP through the
  // armature object's matrix and each "<id>/transform" matrix channel into
  // LINEAR loc/quat/scale curves of the bone, converting times to frames with
  // the scene's fps (so the reader sets the scene fps to options.fps before
  // importing). Every <param> is named: Blender ignores unnamed ones.
  pugi::xml_node scene =
      Child(Child(root, "library_visual_scenes"), "visual_scene");
  scene.append_attribute("id") = "Scene";
  scene.append_attribute("name") = "Scene";
  std::vector<pugi::xml_node> nodes(num_joints);
  for (size_t j = 0; j < num_joints; ++j) {
    const int p = parents[j];
    pugi::xml_node parent =
        p == Skeleton::kNoParent ? scene : nodes[static_cast<size_t>(p)];
    pugi::xml_node node = Child(parent, "node");
    node.append_attribute("id") = joint_ids[j].c_str();
    node.append_attribute("name") = joint_ids[j].c_str();
    node.append_attribute("sid") = (v15 ? Sid(joint_ids[j]) : joint_ids[j]).c_str();
    node.append_attribute("type") = "JOINT";
    nodes[j] = node;
    if (decomposed) {
      // Maya's joint stack; rotateZ/Y/X are 0 at rest, so the visual
      // scene is the skeleton's rest pose.
      pugi::xml_node translate = Child(node, "translate");
      translate.append_attribute("sid") = "translate";
      std::string text;
      AppendVector(text, rest[j].translation_m);
      SetText(translate, text);
      const EulerZyx orient = EulerZyxNear(rest[j].rotation.normalized(), {});
      AppendRotate(node, "jointOrientZ", "0 0 1", orient.z_rad * kDegPerRad);
      AppendRotate(node, "jointOrientY", "0 1 0", orient.y_rad * kDegPerRad);
      AppendRotate(node, "jointOrientX", "1 0 0", orient.x_rad * kDegPerRad);
      AppendRotate(node, "rotateZ", "0 0 1", 0.0);
      AppendRotate(node, "rotateY", "0 1 0", 0.0);
      AppendRotate(node, "rotateX", "1 0 0", 0.0);
      continue;
    }
    pugi::xml_node matrix = Child(node, "matrix");
    matrix.append_attribute("sid") = "transform";
    std::string text;
    AppendMatrix(text, rest[j]);
    SetText(matrix, text);
  }

  std::string kinematics_scene;
  if (v15) {
    auto k = AppendKinematics(root, skeleton, joint_ids, ids);
    if (!k) return Fail(k.error());
    kinematics_scene = *k;
  }
  pugi::xml_node scene_element = Child(root, "scene");
  Child(scene_element, "instance_visual_scene").append_attribute("url") = "#Scene";
  if (v15) {
    Child(scene_element, "instance_kinematics_scene").append_attribute("url") =
        ("#" + kinematics_scene).c_str();
  }

  StringWriter writer;
  doc.save(writer, "  ", pugi::format_default, pugi::encoding_utf8);
  return std::move(writer.out);
}

Result<void> SaveColladaAnimation(const std::string& path,
                                  const Skeleton& skeleton,
                                  const KeyPoseTrack& keys,
                                  const ColladaExportOptions& options) {
  Result<std::string> text = WriteColladaAnimation(skeleton, keys, options);
  if (!text) return Fail(text.error().InFile(path));
  return WriteFileAtomic(path, *text);
}

}  // namespace pb
