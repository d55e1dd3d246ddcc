#include "core/formats/internal/collada_kinematics.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/formats/internal/collada_common.h"

namespace pb::collada_internal {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegree = kPi / 180.0;
// Articulated systems may wrap articulated systems (<motion>); at most this
// many levels are followed.
constexpr int kMaxSystemChain = 16;
// Larger <limits> bounds are no joint's (a million degrees is 2778 turns);
// they are refused rather than wrapped with lost precision.
constexpr double kMaxBound = 1e6;
// How far from orthonormal a link's transforms may be and still be rigid.
constexpr double kRigidTolerance = 1e-6;

// One joint of the skeleton being built (a root link, or one axis).
struct KJoint {
  std::string base_name;
  std::string sid, collada_name;
  int parent = -1;
  int depth = 1;
  Mat4 world = Mat4::Identity();  // document units and axes
  pugi::xml_node element;         // where it is written, for lines and errors
  JointLimit limit = JointLimit::Free();
};

// A link read: the joint whose frame it follows, and its own transforms
// after that joint's motion (identity for a root link, whose joint is the
// link itself).
struct KLink {
  std::string model_id;
  std::string sid;
  int frame_joint = -1;
  int root_joint = -1;
  Mat4 offset = Mat4::Identity();
  bool leaf = true;
};

// A joint of one model, by the sid the model's attachments use.
struct ModelJoint {
  pugi::xml_node joint;  // the <joint> element
  std::string name;      // for joint names
};

class KinematicsReader {
 public:
  KinematicsReader(pugi::xml_node root,
                   const IdIndex& ids,
                   const std::string& file, std::string_view utf8,
                   const ColladaReadOptions& options, ColladaSkeleton* out)
      : root_(root), ids_(ids), file_(file), utf8_(utf8), options_(options), out_(out) {}

  Result<void> Run();

 private:
  Error At(ErrorCode code, std::string message, pugi::xml_node node) const {
    return collada_internal::At(code, std::move(message), file_, utf8_, node);
  }
  void Note(std::string note) { out_->notes.push_back(std::move(note)); }

  Result<std::vector<pugi::xml_node>> Models();
  Result<void> AddModelsOf(pugi::xml_node system, pugi::xml_node from, int depth,
                           std::vector<pugi::xml_node>* models);
  // Reads every root link of `model`, or only those whose sid or name is
  // `only_link` when it is not empty.
  Result<void> ReadModel(pugi::xml_node model, const std::string& only_link);
  Result<Mat4> RigidTransforms(pugi::xml_node parent) const;
  Result<void> VisitLink(pugi::xml_node link, int frame_joint, int depth);
  Result<void> Attach(pugi::xml_node attachment, size_t link);
  Result<JointLimit> RevoluteLimit(pugi::xml_node axis_element, const Vec3& axis,
                                   const std::string& joint_name, ColladaKinematicAxis* record);
  Result<int> AddJoint(KJoint joint);
  Result<JointLimit> ReadPosebridgeLimit(pugi::xml_node limit) const;
  const KLink* FindLink(const std::string& ref);
  void AddChain(const std::string& name, pugi::xml_node origin, pugi::xml_node tip);
  Result<void> ReadChains();
  Result<void> Finish();

  pugi::xml_node root_;
  const IdIndex& ids_;
  const std::string& file_;
  std::string_view utf8_;
  const ColladaReadOptions& options_;
  ColladaSkeleton* out_;

  // Articulated systems expanded by AddModelsOf.
  std::unordered_set<const void*> systems_seen_;
  std::vector<const void*> system_path_;  // the systems being expanded
  // Axes read so far (counted against max_scene_nodes with the joints).
  int64_t axes_ = 0;

  // The model being read.
  std::string model_id_, model_name_;
  std::unordered_map<std::string, ModelJoint> model_joints_;
  int model_root_ = -1;

  std::vector<KJoint> joints_;
  std::vector<KLink> links_;
  // Link indices by sid, built on first use (after every model is read).
  std::unordered_map<std::string, std::vector<size_t>> links_by_sid_;
  bool links_indexed_ = false;
  // Some articulated system writes a chain (frame_origin and frame_tip),
  // so none is made up from the leaves even when every one fails.
  bool frames_written_ = false;
  // Chains with their root and tip as joint indices (names come last).
  struct KChain {
    RawChain chain;
    int root = -1, tip = -1;
  };
  std::vector<KChain> chains_;
};

bool IsRigid(const Mat4& m) {
  const Mat3 l = m.topLeftCorner<3, 3>();
  return m.allFinite() && (l.transpose() * l - Mat3::Identity()).cwiseAbs().maxCoeff() <= kRigidTolerance &&
         l.determinant() > 0.0 && m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1));
}

std::string Degrees(double rad) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", rad / kDegree);
  return buffer;
}

// <extra><technique profile="posebridge"><ball_limit|free_limit> of a
// <joint>, as posebridge's writer puts it (core/formats/collada_writer.h).
pugi::xml_node PosebridgeLimit(pugi::xml_node joint) {
  for (pugi::xml_node e = joint.first_child(); e; e = e.next_sibling()) {
    if (!Is(e, "extra")) continue;
    for (pugi::xml_node t = e.first_child(); t; t = t.next_sibling()) {
      if (!Is(t, "technique") || Attr(t, "profile") != "posebridge") continue;
      if (pugi::xml_node l = Child(t, "ball_limit")) return l;
      if (pugi::xml_node l = Child(t, "free_limit")) return l;
    }
  }
  return {};
}

Result<std::vector<pugi::xml_node>> KinematicsReader::Models() {
  std::vector<pugi::xml_node> models;
  const pugi::xml_node instance = Child(Child(root_, "scene"), "instance_kinematics_scene");
  if (instance) {
    const std::string url = Attr(instance, "url");
    const pugi::xml_node scene = ByUrl(ids_, url);
    if (!Is(scene, "kinematics_scene")) {
      return Fail(At(ErrorCode::kParse,
                     "<instance_kinematics_scene url=\"" + url + "\"> names no <kinematics_scene>",
                     instance));
    }
    for (pugi::xml_node c = scene.first_child(); c; c = c.next_sibling()) {
      const std::string u = Attr(c, "url");
      if (Is(c, "instance_kinematics_model")) {
        const pugi::xml_node model = ByUrl(ids_, u);
        if (!Is(model, "kinematics_model")) {
          return Fail(At(ErrorCode::kParse,
                         "<instance_kinematics_model url=\"" + u + "\"> names no <kinematics_model>",
                         c));
        }
        models.push_back(model);
      } else if (Is(c, "instance_articulated_system")) {
        auto r = AddModelsOf(ByUrl(ids_, u), c, 1, &models);
        if (!r) return Fail(r.error());
      }
    }
  }
  if (models.empty()) {
    for (pugi::xml_node lib = root_.first_child(); lib; lib = lib.next_sibling()) {
      if (!Is(lib, "library_kinematics_models")) continue;
      for (pugi::xml_node m = lib.first_child(); m; m = m.next_sibling()) {
        if (Is(m, "kinematics_model")) models.push_back(m);
      }
    }
  }
  // An instance may come twice (a kinematics and a motion system over one
  // model); read each model once.
  std::vector<pugi::xml_node> unique;
  std::unordered_set<const void*> seen;
  for (pugi::xml_node m : models) {
    if (seen.insert(m.internal_object()).second) unique.push_back(m);
  }
  return unique;
}

Result<void> KinematicsReader::AddModelsOf(pugi::xml_node system, pugi::xml_node from,
                                           int depth, std::vector<pugi::xml_node>* models) {
  if (!Is(system, "articulated_system")) {
    return Fail(At(ErrorCode::kParse,
                   "<instance_articulated_system url=\"" + Attr(from, "url") +
                       "\"> names no <articulated_system>",
                   from));
  }
  if (depth > kMaxSystemChain) {
    return Fail(At(ErrorCode::kParse,
                   "articulated systems instance each other more than " +
                       std::to_string(kMaxSystemChain) + " levels deep (a cycle?)",
                   from));
  }
  if (std::find(system_path_.begin(), system_path_.end(), system.internal_object()) !=
      system_path_.end()) {
    return Fail(At(ErrorCode::kParse,
                   "<instance_articulated_system url=\"" + Attr(from, "url") +
                       "\"> instances a system that contains it (a cycle)",
                   from));
  }
  // A system instanced along several paths is expanded once.
  if (!systems_seen_.insert(system.internal_object()).second) return {};
  system_path_.push_back(system.internal_object());
  for (pugi::xml_node c = Child(system, "kinematics").first_child(); c; c = c.next_sibling()) {
    if (!Is(c, "instance_kinematics_model")) continue;
    const std::string u = Attr(c, "url");
    const pugi::xml_node model = ByUrl(ids_, u);
    if (!Is(model, "kinematics_model")) {
      return Fail(At(ErrorCode::kParse,
                     "<instance_kinematics_model url=\"" + u + "\"> names no <kinematics_model>", c));
    }
    models->push_back(model);
  }
  for (pugi::xml_node c = Child(system, "motion").first_child(); c; c = c.next_sibling()) {
    if (!Is(c, "instance_articulated_system")) continue;
    auto r = AddModelsOf(ByUrl(ids_, Attr(c, "url")), c, depth + 1, models);
    if (!r) return r;
  }
  system_path_.pop_back();
  return {};
}

// The product of the transform children of a link, attachment or frame,
// which must be rigid (COLLADA allows only <rotate> and <translate> there).
Result<Mat4> KinematicsReader::RigidTransforms(pugi::xml_node parent) const {
  Mat4 m = Mat4::Identity();
  for (pugi::xml_node c = parent.first_child(); c; c = c.next_sibling()) {
    if (!IsTransformElement(c)) continue;
    auto t = ElementTransform(c, file_, utf8_);
    if (!t) return Fail(t.error());
    m = m * *t;
  }
  if (!IsRigid(m)) {
    return Fail(At(ErrorCode::kParse,
                   "<" + std::string(LocalName(parent)) +
                       ">: its transforms are not rigid (only <rotate> and <translate> may "
                       "place a kinematics link or attachment)",
                   parent));
  }
  return m;
}

Result<int> KinematicsReader::AddJoint(KJoint joint) {
  if (joint.depth > options_.max_depth) {
    return Fail(At(ErrorCode::kUnsupported,
                   "kinematics links and axes nest deeper than " +
                       std::to_string(options_.max_depth) + " levels",
                   joint.element));
  }
  if (static_cast<int64_t>(joints_.size()) >= options_.max_scene_nodes) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the kinematics models have more than " +
                       std::to_string(options_.max_scene_nodes) + " links and axes",
                   joint.element));
  }
  joints_.push_back(std::move(joint));
  return static_cast<int>(joints_.size() - 1);
}

Result<void> KinematicsReader::ReadModel(pugi::xml_node model, const std::string& only_link) {
  model_id_ = Attr(model, "id");
  model_name_ = Attr(model, "name");
  model_joints_.clear();
  const pugi::xml_node technique = Child(model, "technique_common");
  if (!technique) {
    return Fail(At(ErrorCode::kParse,
                   "<kinematics_model id=\"" + model_id_ + "\"> has no <technique_common>", model));
  }
  for (pugi::xml_node c = technique.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "instance_joint")) {
      const std::string url = Attr(c, "url");
      const pugi::xml_node joint = ByUrl(ids_, url);
      if (!Is(joint, "joint")) {
        return Fail(At(ErrorCode::kParse, "<instance_joint url=\"" + url + "\"> names no <joint>", c));
      }
      const std::string sid = Attr(c, "sid");
      if (sid.empty()) {
        return Fail(At(ErrorCode::kParse, "<instance_joint url=\"" + url + "\"> has no sid", c));
      }
      std::string name = Attr(c, "name");
      if (name.empty()) name = Attr(joint, "name");
      if (name.empty()) name = sid;
      model_joints_[sid] = ModelJoint{joint, std::move(name)};
    } else if (Is(c, "joint")) {
      std::string name = Attr(c, "name");
      const std::string sid = Attr(c, "sid");
      if (name.empty()) name = !sid.empty() ? sid : Attr(c, "id");
      if (!sid.empty()) model_joints_[sid] = ModelJoint{c, name};
    }
  }
  bool any_link = false;
  for (pugi::xml_node c = technique.first_child(); c; c = c.next_sibling()) {
    if (!Is(c, "link")) continue;
    any_link = true;
    if (!only_link.empty() && Attr(c, "sid") != only_link && Attr(c, "name") != only_link) {
      continue;
    }
    auto r = VisitLink(c, -1, 1);
    if (!r) return r;
  }
  if (!any_link && only_link.empty()) {
    Note("kinematics model '" + model_id_ + "' has no <link>; skipped");
  }
  return {};
}

Result<void> KinematicsReader::VisitLink(pugi::xml_node link, int frame_joint, int depth) {
  auto transforms = RigidTransforms(link);
  if (!transforms) return Fail(transforms.error());
  KLink record;
  record.model_id = model_id_;
  record.sid = Attr(link, "sid");
  if (frame_joint < 0) {
    KJoint root;
    root.sid = record.sid;
    root.collada_name = Attr(link, "name");
    root.base_name = !root.collada_name.empty() ? root.collada_name
                     : !root.sid.empty()        ? root.sid
                     : !model_name_.empty()     ? model_name_
                     : !model_id_.empty()       ? model_id_
                                                : "link" + std::to_string(links_.size());
    root.world = *transforms;
    root.element = link;
    root.depth = depth;
    auto index = AddJoint(std::move(root));
    if (!index) return Fail(index.error());
    record.frame_joint = *index;
    model_root_ = *index;
  } else {
    record.frame_joint = frame_joint;
    record.offset = *transforms;
  }
  record.root_joint = model_root_;
  links_.push_back(record);
  const size_t me = links_.size() - 1;
  for (pugi::xml_node c = link.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "attachment_full")) {
      links_[me].leaf = false;
      auto r = Attach(c, me);
      if (!r) return r;
    } else if (Is(c, "attachment_start") || Is(c, "attachment_end")) {
      Note("kinematics model '" + model_id_ + "': <" + std::string(LocalName(c)) +
           "> (a closed loop) is not read");
    }
  }
  return {};
}

Result<JointLimit> KinematicsReader::RevoluteLimit(pugi::xml_node axis_element, const Vec3& axis,
                                                   const std::string& joint_name,
                                                   ColladaKinematicAxis* record) {
  const pugi::xml_node limits = Child(axis_element, "limits");
  for (const char* which : {"min", "max"}) {
    const pugi::xml_node bound = Child(limits, which);
    if (!bound) continue;
    if (Child(bound, "param")) {
      Note("joint \"" + joint_name + "\": its <" + which +
           "> is a <param>, which is not read; that side is left free");
      continue;
    }
    auto v = ElementNumbers(bound, 1, file_, utf8_);
    if (!v) return Fail(v.error());
    if (std::abs(v->front()) > kMaxBound) {
      return Fail(At(ErrorCode::kParse,
                     "joint \"" + joint_name + "\": <" + which + "> " + Degrees(v->front() * kDegree) +
                         " lies beyond +-1e6 (degrees or units)",
                     bound));
    }
    (which[1] == 'i' ? record->min : record->max) = v->front();
  }
  if (record->type == ColladaAxisType::kPrismatic) return JointLimit::Hinge(axis, 0.0, 0.0);
  if (record->min && record->max && *record->min > *record->max) {
    return Fail(At(ErrorCode::kParse,
                   "joint \"" + joint_name + "\": <limits> <min> is above <max>", limits));
  }
  if (!record->min || !record->max) {
    if (record->min || record->max) {
      Note("joint \"" + joint_name + "\": its <limits> give one bound only, so it turns freely about its axis");
    }
    return JointLimit::Hinge(axis, -kPi, kPi);
  }
  double lo = *record->min * kDegree, hi = *record->max * kDegree;
  if (hi - lo >= 2.0 * kPi) return JointLimit::Hinge(axis, -kPi, kPi);
  // Whole turns change no rotation: bring the range's middle within +-180.
  const double turns = std::round(0.5 * (lo + hi) / (2.0 * kPi));
  lo -= turns * 2.0 * kPi;
  hi -= turns * 2.0 * kPi;
  if (lo < -kPi || hi > kPi) {
    lo = std::max(lo, -kPi);
    hi = std::min(hi, kPi);
    Note("joint \"" + joint_name + "\": its range " + Degrees(*record->min * kDegree) + ".." +
         Degrees(*record->max * kDegree) + " degrees is kept as " + Degrees(lo) + ".." +
         Degrees(hi) + ": posebridge hinge limits lie within 180 degrees of the rest");
  }
  assert(lo <= hi);
  return JointLimit::Hinge(axis, lo, hi);
}

Result<JointLimit> KinematicsReader::ReadPosebridgeLimit(pugi::xml_node limit) const {
  if (Is(limit, "free_limit")) return JointLimit::Free();
  double v[12];
  const std::pair<const char*, int> attributes[] = {
      {"twist_axis", 3}, {"swing_axis_a", 3}, {"swing_a_rad", 2}, {"swing_b_rad", 2},
      {"twist_rad", 2}};
  int at = 0;
  for (const auto& [name, count] : attributes) {
    const std::vector<std::string_view> tokens = Tokens(limit.attribute(name).value());
    bool ok = tokens.size() == static_cast<size_t>(count);
    for (size_t i = 0; ok && i < tokens.size(); ++i) ok = ParseNumber(tokens[i], &v[at + static_cast<int>(i)]);
    if (!ok) {
      return Fail(At(ErrorCode::kParse,
                     std::string("<ball_limit> ") + name + " needs " + std::to_string(count) +
                         " finite numbers, has \"" + limit.attribute(name).value() + "\"",
                     limit));
    }
    at += count;
  }
  const Vec3 twist(v[0], v[1], v[2]), a(v[3], v[4], v[5]);
  if (!(twist.norm() > 1e-12) || !(a.cross(twist).norm() > 1e-12 * a.norm() * twist.norm())) {
    return Fail(At(ErrorCode::kParse,
                   "<ball_limit>: the axes must be non-zero and not parallel", limit));
  }
  const bool ranges_ok = v[6] >= 0 && v[7] >= 0 && v[8] >= 0 && v[9] >= 0 && v[6] <= kPi &&
                         v[7] <= kPi && v[8] <= kPi && v[9] <= kPi && v[10] <= v[11] &&
                         v[10] >= -kPi && v[11] <= kPi;
  if (!ranges_ok) {
    return Fail(At(ErrorCode::kParse,
                   "<ball_limit>: swing ranges must lie in [0, pi] and the twist range in "
                   "[-pi, pi], min before max",
                   limit));
  }
  return JointLimit::Ball(twist, a, v[6], v[7], v[8], v[9], v[10], v[11]);
}

Result<void> KinematicsReader::Attach(pugi::xml_node attachment, size_t link) {
  const std::string ref = Attr(attachment, "joint");
  const size_t slash = ref.rfind('/');
  const std::string sid = slash == std::string::npos ? ref : ref.substr(slash + 1);
  const auto found = model_joints_.find(sid);
  if (found == model_joints_.end()) {
    return Fail(At(ErrorCode::kParse,
                   "<attachment_full joint=\"" + ref + "\"> names no joint of kinematics model '" +
                       model_id_ + "'",
                   attachment));
  }
  const ModelJoint& joint = found->second;
  auto transforms = RigidTransforms(attachment);
  if (!transforms) return Fail(transforms.error());
  const KLink parent_link = links_[link];
  const Mat4 world =
      joints_[static_cast<size_t>(parent_link.frame_joint)].world * parent_link.offset * *transforms;
  std::vector<pugi::xml_node> axes;
  for (pugi::xml_node c = joint.joint.first_child(); c; c = c.next_sibling()) {
    if (Is(c, "revolute") || Is(c, "prismatic")) axes.push_back(c);
  }
  if (axes.empty()) {
    return Fail(At(ErrorCode::kParse,
                   "<joint> \"" + joint.name + "\" has no <revolute> or <prismatic> axis",
                   joint.joint));
  }
  // posebridge's own export carries a ball or free joint's exact limit;
  // the joint is then one joint, whatever its axes say.
  const pugi::xml_node exact = PosebridgeLimit(joint.joint);
  int previous = parent_link.frame_joint;
  int exact_joint = -1;
  if (exact) {
    auto limit = ReadPosebridgeLimit(exact);
    if (!limit) return Fail(limit.error());
    KJoint j;
    j.base_name = joint.name;
    j.sid = sid;
    j.collada_name = Attr(joint.joint, "name");
    j.parent = previous;
    j.depth = joints_[static_cast<size_t>(previous)].depth + 1;
    j.world = world;
    j.element = attachment;
    j.limit = *limit;
    auto index = AddJoint(std::move(j));
    if (!index) return Fail(index.error());
    exact_joint = previous = *index;
  }
  axes_ += static_cast<int64_t>(axes.size());
  if (axes_ > options_.max_scene_nodes) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the kinematics models have more than " +
                       std::to_string(options_.max_scene_nodes) + " joint axes in all",
                   attachment));
  }
  for (size_t k = 0; k < axes.size(); ++k) {
    const pugi::xml_node a = axes[k];
    const pugi::xml_node axis_text = Child(a, "axis");
    if (!axis_text) {
      return Fail(At(ErrorCode::kParse, "<" + std::string(LocalName(a)) + "> has no <axis>", a));
    }
    auto v = ElementNumbers(axis_text, 3, file_, utf8_);
    if (!v) return Fail(v.error());
    const Vec3 axis(v->at(0), v->at(1), v->at(2));
    if (!(axis.norm() > 1e-12) || !std::isfinite(axis.norm())) {
      return Fail(At(ErrorCode::kParse, "<axis> is zero or not finite", axis_text));
    }
    ColladaKinematicAxis record;
    record.model_id = model_id_;
    record.joint_sid = sid;
    record.joint_id = Attr(joint.joint, "id");
    record.axis_sid = Attr(a, "sid");
    record.type = Is(a, "prismatic") ? ColladaAxisType::kPrismatic : ColladaAxisType::kRevolute;
    record.axis = axis.normalized();
    KJoint j;
    j.base_name = axes.size() == 1 ? joint.name
                  : !record.axis_sid.empty() ? joint.name + "." + record.axis_sid
                                             : joint.name + "." + std::to_string(k + 1);
    auto limit = RevoluteLimit(a, record.axis, exact ? joint.name : j.base_name, &record);
    if (!limit) return Fail(limit.error());
    if (exact_joint >= 0) {
      record.joint = exact_joint;
      out_->kinematic_axes.push_back(std::move(record));
      continue;
    }
    j.sid = sid;
    j.collada_name = Attr(joint.joint, "name");
    j.parent = previous;
    j.depth = joints_[static_cast<size_t>(previous)].depth + 1;
    j.world = k == 0 ? world : joints_[static_cast<size_t>(previous)].world;
    j.element = k == 0 ? attachment : a;
    j.limit = *limit;
    if (record.type == ColladaAxisType::kPrismatic) {
      Note("joint \"" + j.base_name +
           "\" is prismatic; it is read as a joint locked at 0, as posebridge joints only turn");
    }
    auto index = AddJoint(std::move(j));
    if (!index) return Fail(index.error());
    record.joint = *index;
    out_->kinematic_axes.push_back(std::move(record));
    previous = *index;
  }
  if (const pugi::xml_node child = Child(attachment, "link")) {
    return VisitLink(child, previous, joints_[static_cast<size_t>(previous)].depth);
  }
  KLink end;
  end.model_id = model_id_;
  end.frame_joint = previous;
  end.root_joint = parent_link.root_joint;
  links_.push_back(end);
  return {};
}

// "model/link" (a SIDREF to a link) or a bare link sid.
// The model part must name a model that was read, unless it names no
// model of the document at all (then it is taken for an instance's sid and
// the link must be the only one with that sid).
const KLink* KinematicsReader::FindLink(const std::string& ref) {
  if (!links_indexed_) {
    links_indexed_ = true;
    for (size_t l = 0; l < links_.size(); ++l) {
      if (!links_[l].sid.empty()) links_by_sid_[links_[l].sid].push_back(l);
    }
  }
  const size_t slash = ref.rfind('/');
  const std::string sid = slash == std::string::npos ? ref : ref.substr(slash + 1);
  const std::string model = slash == std::string::npos ? "" : ref.substr(0, slash);
  const auto found = links_by_sid_.find(sid);
  if (found == links_by_sid_.end()) return nullptr;
  for (size_t l : found->second) {
    if (links_[l].model_id == model) return &links_[l];
  }
  if (Is(ByUrl(ids_, "#" + model), "kinematics_model")) return nullptr;  // a model not read
  return found->second.size() == 1 ? &links_[found->second.front()] : nullptr;
}

void KinematicsReader::AddChain(const std::string& name, pugi::xml_node origin, pugi::xml_node tip) {
  const std::string origin_ref = Attr(origin, "link"), tip_ref = Attr(tip, "link");
  const KLink* from = FindLink(origin_ref);
  const KLink* to = FindLink(tip_ref);
  if (!from || !to) {
    Note("chain '" + name + "': link \"" + (from ? tip_ref : origin_ref) +
         "\" is no link of the models read; no chain");
    return;
  }
  auto tip_transforms = RigidTransforms(tip);
  if (!tip_transforms) {
    Note("chain '" + name + "': " + tip_transforms.error().message + "; no chain");
    return;
  }
  // The joint just below the origin link's frame, on the way to the tip.
  int below = -1;
  for (int j = to->frame_joint; j >= 0; j = joints_[static_cast<size_t>(j)].parent) {
    if (j == from->frame_joint) break;
    below = j;
    if (joints_[static_cast<size_t>(j)].parent < 0) below = -2;
  }
  if (below < 0) {
    Note("chain '" + name + "': link \"" + tip_ref + "\" does not hang below link \"" +
         origin_ref + "\"; no chain");
    return;
  }
  KChain chain;
  chain.chain.name = name;
  chain.root = below;
  chain.tip = to->frame_joint;
  chain.chain.effector_offset_m =
      (to->offset * *tip_transforms).topRightCorner<3, 1>() * out_->unit_m;
  chains_.push_back(std::move(chain));
}

Result<void> KinematicsReader::ReadChains() {
  for (pugi::xml_node lib = root_.first_child(); lib; lib = lib.next_sibling()) {
    if (!Is(lib, "library_articulated_systems")) continue;
    for (pugi::xml_node system = lib.first_child(); system; system = system.next_sibling()) {
      if (!Is(system, "articulated_system")) continue;
      std::string name = Attr(system, "name");
      if (name.empty()) name = Attr(system, "id");
      const pugi::xml_node common = Child(Child(system, "kinematics"), "technique_common");
      const pugi::xml_node origin = Child(common, "frame_origin"), tip = Child(common, "frame_tip");
      if (origin && tip) {
        frames_written_ = true;
        AddChain(name, origin, tip);
      }
      // OpenRAVE writes its manipulators as extras of the same form.
      for (pugi::xml_node e = system.first_child(); e; e = e.next_sibling()) {
        if (!Is(e, "extra") || Attr(e, "type") != "manipulator") continue;
        for (pugi::xml_node t = e.first_child(); t; t = t.next_sibling()) {
          if (!Is(t, "technique")) continue;
          const pugi::xml_node o = Child(t, "frame_origin"), f = Child(t, "frame_tip");
          std::string extra_name = Attr(e, "name");
          if (extra_name.empty()) extra_name = name;
          if (o && f) {
            frames_written_ = true;
            AddChain(extra_name, o, f);
          }
        }
      }
    }
  }
  if (!chains_.empty() || frames_written_) return {};
  // No chain written: one from each root link to each leaf link.
  std::vector<const KLink*> leaves;
  for (const KLink& l : links_) {
    if (l.leaf && l.frame_joint != l.root_joint) leaves.push_back(&l);
  }
  for (const KLink* leaf : leaves) {
    int below = leaf->frame_joint;
    while (joints_[static_cast<size_t>(below)].parent != leaf->root_joint) {
      below = joints_[static_cast<size_t>(below)].parent;
    }
    const KJoint& root = joints_[static_cast<size_t>(leaf->root_joint)];
    const KJoint& tip = joints_[static_cast<size_t>(leaf->frame_joint)];
    KChain chain;
    chain.chain.name = leaves.size() == 1 ? root.base_name : root.base_name + "/" + tip.base_name;
    chain.root = below;
    chain.tip = leaf->frame_joint;
    chain.chain.effector_offset_m = leaf->offset.topRightCorner<3, 1>() * out_->unit_m;
    chains_.push_back(std::move(chain));
  }
  return {};
}

Result<void> KinematicsReader::Finish() {
  // Unique joint names; per base name the next "_k" suffix to try (all
  // below it are taken), so many equal names cost no rescans.
  std::unordered_set<std::string> used;
  std::unordered_map<std::string, int> next_suffix;
  std::vector<std::string> names(joints_.size());
  LineIndex lines(utf8_);
  for (size_t j = 0; j < joints_.size(); ++j) {
    const KJoint& k = joints_[j];
    std::string name = k.base_name;
    if (used.count(name) != 0) {
      int& suffix = next_suffix.try_emplace(k.base_name, 2).first->second;
      for (; used.count(name) != 0; ++suffix) name = k.base_name + "_" + std::to_string(suffix);
    }
    if (name != k.base_name) {
      Note("joint \"" + k.base_name + "\" (line " + std::to_string(lines.LineOf(k.element)) +
           ") is named \"" + name + "\": the name was taken");
    }
    used.insert(name);
    names[j] = name;
  }
  std::vector<Mat4> world(joints_.size());
  std::vector<int> parents(joints_.size());
  for (size_t j = 0; j < joints_.size(); ++j) {
    const KJoint& k = joints_[j];
    ColladaJoint c;
    c.name = names[j];
    c.sid = k.sid;
    c.collada_name = k.collada_name;
    c.parent = k.parent;
    c.line = lines.LineOf(k.element);
    c.model_matrix = out_->document_to_model * k.world;
    if (!c.model_matrix.allFinite()) {
      return Fail(At(ErrorCode::kParse,
                     "joint \"" + c.name +
                         "\": its world transform is not finite (the transforms from the root "
                         "to it overflow)",
                     k.element));
    }
    c.model_position_m = c.model_matrix.topRightCorner<3, 1>();
    world[j] = c.model_matrix;
    parents[j] = k.parent;
    out_->joints.push_back(std::move(c));
  }
  const std::vector<Transform> rest = RigidRests(world, parents);
  std::vector<std::vector<size_t>> children(joints_.size());
  for (size_t j = 0; j < joints_.size(); ++j) {
    if (joints_[j].parent >= 0) children[static_cast<size_t>(joints_[j].parent)].push_back(j);
  }
  // Depth is bounded by max_depth, so recursion is safe.
  auto make = [&](auto&& self, size_t j) -> RawJoint {
    RawJoint raw;
    raw.name = names[j];
    raw.rest_local = rest[j];
    raw.limit = joints_[j].limit;
    for (size_t c : children[j]) raw.children.push_back(self(self, c));
    return raw;
  };
  for (size_t j = 0; j < joints_.size(); ++j) {
    if (joints_[j].parent >= 0) continue;
    out_->roots.push_back(names[j]);
    out_->skeleton.roots.push_back(make(make, j));
  }
  std::unordered_set<std::string> chain_names;
  std::unordered_map<std::string, int> next_chain_suffix;
  for (KChain& k : chains_) {
    RawChain& chain = k.chain;
    chain.root = names[static_cast<size_t>(k.root)];
    chain.tip = names[static_cast<size_t>(k.tip)];
    const std::string base = chain.name;
    if (!chain_names.insert(chain.name).second) {
      int& suffix = next_chain_suffix.try_emplace(base, 2).first->second;
      for (; !chain_names.insert(chain.name).second; ++suffix) {
        chain.name = base + "_" + std::to_string(suffix);
      }
    }
    out_->skeleton.chains.push_back(std::move(chain));
  }
  return {};
}

Result<void> KinematicsReader::Run() {
  auto models = Models();
  if (!models) return Fail(models.error());
  std::string available;
  for (pugi::xml_node model : *models) {
    // ColladaReadOptions::root names a whole model, or one root link.
    const bool whole = options_.root.empty() || Attr(model, "id") == options_.root ||
                       Attr(model, "name") == options_.root;
    if (!whole) available += (available.empty() ? "" : ", ") + Attr(model, "id");
    auto r = ReadModel(model, whole ? std::string() : options_.root);
    if (!r) return r;
  }
  if (joints_.empty()) {
    if (!options_.root.empty()) {
      return Fail(At(ErrorCode::kNotFound,
                     "no kinematics model or root link has the id, sid or name '" + options_.root +
                         "' (models: " + available + ")",
                     root_));
    }
    return Fail(At(ErrorCode::kUnsupported,
                   "no skeleton: the document's kinematics models have no link", root_));
  }
  auto chains = ReadChains();
  if (!chains) return chains;
  return Finish();
}

}  // namespace

bool HasKinematicsModel(pugi::xml_node root) {
  for (pugi::xml_node lib = root.first_child(); lib; lib = lib.next_sibling()) {
    if (Is(lib, "library_kinematics_models") && Child(lib, "kinematics_model")) return true;
  }
  return false;
}

Result<void> ReadKinematicsSkeleton(pugi::xml_node root,
                                    const IdIndex& ids,
                                    const std::string& file, std::string_view utf8,
                                    const ColladaReadOptions& options, ColladaSkeleton* out) {
  KinematicsReader reader(root, ids, file, utf8, options, out);
  auto r = reader.Run();
  if (!r) return r;
  out->source = ColladaSkeletonSource::kKinematicsModels;
  return {};
}

}  // namespace pb::collada_internal
