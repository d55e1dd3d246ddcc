#include "core/formats/collada_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <deque>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <pugixml.hpp>

#include "core/formats/internal/anvil_xml.h"
#include "core/formats/internal/collada_common.h"
#include "core/formats/internal/collada_kinematics.h"
#include "core/io/file.h"
#include "core/math/quat.h"

namespace pb {
namespace {

namespace ax = anvil_internal;
using namespace collada_internal;  // NOLINT: the shared COLLADA helpers

// A stretch further than this from the identity makes a joint non-rigid.
constexpr double kRigidTolerance = 1e-6;
// Controllers may wrap controllers (<morph source="#skin">); at most this
// many levels are followed.
constexpr int kMaxControllerChain = 16;

// printf's "%.6g" (std::to_chars with a precision is specified as printf),
// without printf's cost: a rig of scaled joints has a note for every joint.
std::string General6(double v) {
  char buffer[32];
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::general, 6);
  return std::string(buffer, ec == std::errc() ? end : buffer);
}

// A scene node after instancing: one per <node> reached from the visual
// scene (a node placed by two <instance_node>s appears twice).
struct SceneNode {
  pugi::xml_node node;
  int parent = -1;  // index into Reader::scene_, -1 under the visual scene
  Mat4 world_document = Mat4::Identity();  // document units and axes
};

class Reader {
 public:
  Reader(const ParsedDocument& doc, const ColladaReadOptions& options)
      : doc_(doc), file_(doc.file), utf8_(doc.utf8), ids_(doc.ids), options_(options) {}

  Result<ColladaSkeleton> Run();

 private:
  Error At(ErrorCode code, std::string message, pugi::xml_node node) const {
    return ax::NodeError(code, std::move(message), file_, utf8_, node);
  }
  void Note(std::string note) { out_.notes.push_back(std::move(note)); }
  // The 1-based line of a byte offset into utf8_ (as LineColumnAt gives it),
  // in O(log lines): a document with many joints is not rescanned per joint.
  int64_t LineAt(ptrdiff_t offset) const { return doc_.lines().LineAt(offset); }

  void ReadHeader();
  pugi::xml_node ById(std::string_view url) const;
  Result<std::vector<double>> Numbers(pugi::xml_node node,
                                      size_t expected) const;
  Result<Mat4> NodeLocal(pugi::xml_node node) const;
  Result<void> Walk(pugi::xml_node node, int parent, const Mat4& parent_world,
                    int depth);
  Result<void> ReadSkins();
  Result<void> ReadSkin(pugi::xml_node instance, pugi::xml_node controller);
  pugi::xml_node FindBySid(pugi::xml_node start, std::string_view sid) const;
  pugi::xml_node FindSidPath(std::string_view path) const;
  int InstanceOf(pugi::xml_node node) const;
  Error NoSkeletonError(pugi::xml_node root, pugi::xml_node scene) const;
  Result<void> BuildJoints(pugi::xml_node root, pugi::xml_node scene);
  // True when the visual scene has a joint (typed, or bound by a skin).
  bool HasJoints() const;
  // No joint in the visual scene: the kinematics models (kAuto), else the
  // error that says what the document has.
  Result<ColladaSkeleton> Fallback(pugi::xml_node root, pugi::xml_node scene);
  Result<ColladaSkeleton> ReadKinematics(pugi::xml_node root);
  void AdoptKinematics(pugi::xml_node root);

  const ParsedDocument& doc_;
  const std::string& file_;
  std::string_view utf8_;  // the document as UTF-8
  const IdIndex& ids_;
  ColladaReadOptions options_;
  ColladaSkeleton out_;
  std::vector<SceneNode> scene_;
  // Per scene node: bound by a skin; the first skin's INV_BIND_MATRIX.
  std::vector<bool> bound_;
  std::vector<std::optional<Mat4>> inverse_bind_;
  // XML <node> -> the scene node of its first instance.
  std::unordered_map<const void*, int> instances_;
  // <instance_controller> elements with the scene node that holds them.
  std::vector<std::pair<int, pugi::xml_node>> controllers_;
  // XML nodes on the current walk path (for instance_node cycles).
  std::vector<const void*> path_;
  // Skins read so far; their joint indices are scene node indices until
  // BuildJoints() maps them to joint indices.
  std::vector<ColladaSkin> skins_;
  // The instanced <visual_scene> (skins without <skeleton> search it).
  pugi::xml_node scene_node_;
  // Skin joint entries read so far, over all instanced skins.
  int64_t skin_joints_ = 0;
  // Per start node of FindBySid: each sid below it -> the first <node>
  // with it in breadth-first order. One search per start, however many
  // names a skin resolves there.
  mutable std::unordered_map<const void*, std::unordered_map<std::string_view, pugi::xml_node>>
      sid_index_;
  // Name attribute -> first scene node with it; built on first use.
  std::optional<std::unordered_map<std::string, int>> scene_by_name_;
};

void Reader::ReadHeader() {
  const Header& header = doc_.header;
  out_.notes = doc_.header_notes;
  out_.version = header.version;
  out_.version_attribute = header.version_attribute;
  out_.unit_m = header.unit_m;
  out_.up_axis = header.up_axis;
  out_.document_to_model = header.document_to_model;
}

pugi::xml_node Reader::ById(std::string_view url) const { return ByUrl(ids_, url); }

Result<std::vector<double>> Reader::Numbers(pugi::xml_node node,
                                            size_t expected) const {
  return ElementNumbers(node, expected, file_, utf8_);
}

Result<Mat4> Reader::NodeLocal(pugi::xml_node node) const {
  return TreeNodeLocal(doc_, node);
}

Result<void> Reader::Walk(pugi::xml_node node, int parent,
                          const Mat4& parent_world, int depth) {
  if (depth >= options_.max_depth) {
    return Fail(At(ErrorCode::kUnsupported,
                   "nodes nest deeper than " +
                       std::to_string(options_.max_depth) + " levels",
                   node));
  }
  if (static_cast<int64_t>(scene_.size()) >= options_.max_scene_nodes) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the visual scene has more than " +
                       std::to_string(options_.max_scene_nodes) +
                       " nodes after instancing",
                   node));
  }
  auto local = NodeLocal(node);
  if (!local) return Fail(local.error());
  const int index = static_cast<int>(scene_.size());
  scene_.push_back(SceneNode{node, parent, parent_world * *local});
  instances_.try_emplace(node.internal_object(), index);
  path_.push_back(node.internal_object());
  const Mat4 world = scene_.back().world_document;
  for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
    if (c.type() != pugi::node_element) continue;
    const std::string_view kind = LocalName(c);
    if (kind == "node") {
      auto r = Walk(c, index, world, depth + 1);
      if (!r) return r;
    } else if (kind == "instance_node") {
      const std::string url = Attr(c, "url");
      if (url.empty() || url[0] != '#') {
        Note("instance_node url=\"" + url +
             "\" refers to another document; skipped (external references "
             "are not read)");
        continue;
      }
      const pugi::xml_node target = ById(url);
      if (!Is(target, "node")) {
        return Fail(At(ErrorCode::kParse,
                       "<instance_node url=\"" + url + "\"> names no <node>",
                       c));
      }
      if (std::find(path_.begin(), path_.end(), target.internal_object()) !=
          path_.end()) {
        return Fail(At(ErrorCode::kParse,
                       "<instance_node url=\"" + url +
                           "\"> instances a node that contains it (a cycle)",
                       c));
      }
      auto r = Walk(target, index, world, depth + 1);
      if (!r) return r;
    } else if (kind == "instance_controller") {
      controllers_.emplace_back(index, c);
    }
  }
  path_.pop_back();
  return {};
}

int Reader::InstanceOf(pugi::xml_node node) const {
  const auto it = instances_.find(node.internal_object());
  return it == instances_.end() ? -1 : it->second;
}

// Breadth-first search for a <node sid="sid"> at or below `start`
// (following <instance_node>s), as COLLADA resolves skin joints.
pugi::xml_node Reader::FindBySid(pugi::xml_node start,
                                 std::string_view sid) const {
  auto [it, fresh] = sid_index_.try_emplace(start.internal_object());
  auto& index = it->second;
  if (!fresh) {
    const auto hit = index.find(sid);
    return hit == index.end() ? pugi::xml_node() : hit->second;
  }
  // The keys view attribute values, which live as long as the document.
  std::deque<pugi::xml_node> queue{start};
  std::unordered_set<const void*> seen{start.internal_object()};
  while (!queue.empty()) {
    const pugi::xml_node n = queue.front();
    queue.pop_front();
    if (Is(n, "node")) {
      const char* own = n.attribute("sid").value();
      if (*own != '\0') index.emplace(own, n);  // the first in breadth-first order wins
    }
    for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
      pugi::xml_node next;
      if (Is(c, "node")) {
        next = c;
      } else if (Is(c, "instance_node")) {
        next = ById(Attr(c, "url"));
        if (!Is(next, "node")) continue;
      } else {
        continue;
      }
      if (seen.insert(next.internal_object()).second) queue.push_back(next);
    }
  }
  const auto hit = index.find(sid);
  return hit == index.end() ? pugi::xml_node() : hit->second;
}

// "id/sid/sid" (a COLLADA 1.5 SIDREF): the element with the id, then each
// sid below the previous one.
pugi::xml_node Reader::FindSidPath(std::string_view path) const {
  const size_t slash = path.find('/');
  if (slash == std::string_view::npos) return {};
  pugi::xml_node n = ById("#" + std::string(path.substr(0, slash)));
  std::string_view rest = path.substr(slash + 1);
  while (n && !rest.empty()) {
    const size_t next = rest.find('/');
    n = FindBySid(n, rest.substr(0, next));
    rest = next == std::string_view::npos ? std::string_view()
                                          : rest.substr(next + 1);
  }
  return n;
}

Result<void> Reader::ReadSkins() {
  for (const auto& [holder, instance] : controllers_) {
    (void)holder;
    const std::string url = Attr(instance, "url");
    pugi::xml_node controller = ById(url);
    pugi::xml_node skin;
    for (int level = 0; level < kMaxControllerChain && Is(controller, "controller");
         ++level) {
      skin = Child(controller, "skin");
      if (skin) break;
      const pugi::xml_node morph = Child(controller, "morph");
      controller = ById(Attr(morph, "source"));
    }
    if (!skin) {
      if (!Is(ById(url), "controller")) {
        Note("<instance_controller url=\"" + url +
             "\"> names no <controller>; skipped");
      }
      continue;
    }
    auto r = ReadSkin(instance, controller);
    if (!r) return r;
  }
  return {};
}

Result<void> Reader::ReadSkin(pugi::xml_node instance,
                              pugi::xml_node controller) {
  const pugi::xml_node skin = Child(controller, "skin");
  ColladaSkin s;
  s.controller_id = Attr(controller, "id");
  s.instance_controller_url = Attr(instance, "url");
  if (const pugi::xml_node bsm = Child(skin, "bind_shape_matrix")) {
    auto v = Numbers(bsm, 16);
    if (!v) return Fail(v.error());
    s.bind_shape_matrix = RowMajor4x4(v->data());
  }
  std::vector<pugi::xml_node> roots;
  for (pugi::xml_node c = instance.first_child(); c; c = c.next_sibling()) {
    if (!Is(c, "skeleton")) continue;
    const std::string u(ax::TrimXmlSpace(Text(c)));
    s.skeleton_urls.push_back(u);
    const pugi::xml_node root = ById(u);
    if (root) {
      roots.push_back(root);
    } else {
      Note("skin '" + s.controller_id + "': <skeleton>" + u +
           "</skeleton> names no element; ignored");
    }
  }

  const pugi::xml_node joints = Child(skin, "joints");
  pugi::xml_node joint_source, matrix_source;
  for (pugi::xml_node in = joints.first_child(); in; in = in.next_sibling()) {
    if (!Is(in, "input")) continue;
    const std::string semantic = Attr(in, "semantic");
    const pugi::xml_node src = ById(Attr(in, "source"));
    if (semantic != "JOINT" && semantic != "INV_BIND_MATRIX") continue;
    if (!Is(src, "source")) {
      return Fail(At(ErrorCode::kParse,
                     "<input semantic=\"" + semantic + "\" source=\"" +
                         Attr(in, "source") + "\"> names no <source>",
                     in));
    }
    (semantic == "JOINT" ? joint_source : matrix_source) = src;
  }
  if (!joint_source) {
    Note("skin '" + s.controller_id +
         "' has no <joints><input semantic=\"JOINT\">; skipped");
    return {};
  }
  enum class Kind { kName, kIdref, kSidref } kind = Kind::kName;
  pugi::xml_node array = Child(joint_source, "Name_array");
  if (!array) {
    array = Child(joint_source, "IDREF_array");
    kind = Kind::kIdref;
  }
  if (!array) {
    array = Child(joint_source, "SIDREF_array");
    kind = Kind::kSidref;
  }
  if (!array) {
    return Fail(At(ErrorCode::kParse,
                   "the JOINT source has no Name_array, IDREF_array or "
                   "SIDREF_array",
                   joint_source));
  }
  const std::string names_text = Text(array);
  const std::vector<std::string_view> names = Tokens(names_text);
  skin_joints_ += static_cast<int64_t>(names.size());
  if (skin_joints_ > options_.max_skin_joints) {
    return Fail(At(ErrorCode::kUnsupported,
                   "the skins instanced in the visual scene have more than " +
                       std::to_string(options_.max_skin_joints) +
                       " joint entries in all",
                   instance));
  }
  for (std::string_view t : names) s.joint_names.emplace_back(t);

  if (matrix_source) {
    const pugi::xml_node floats = Child(matrix_source, "float_array");
    auto v = Numbers(floats, 0);
    if (!v) return Fail(v.error());
    if (v->size() != 16 * s.joint_names.size()) {
      return Fail(At(ErrorCode::kParse,
                     "INV_BIND_MATRIX source has " + std::to_string(v->size()) +
                         " numbers; " + std::to_string(s.joint_names.size()) +
                         " joints need " +
                         std::to_string(16 * s.joint_names.size()),
                     floats ? floats : matrix_source));
    }
    for (size_t j = 0; j < s.joint_names.size(); ++j) {
      s.inverse_bind_matrices.push_back(RowMajor4x4(v->data() + 16 * j));
    }
  } else {
    Note("skin '" + s.controller_id + "' has no INV_BIND_MATRIX input");
  }

  const pugi::xml_node scene_root = scene_node_;
  for (size_t j = 0; j < s.joint_names.size(); ++j) {
    const std::string& name = s.joint_names[j];
    pugi::xml_node found;
    const char* how = "";
    auto by_sid = [&]() {
      if (roots.empty()) return FindBySid(scene_root, name);
      for (pugi::xml_node r : roots) {
        if (pugi::xml_node n = FindBySid(r, name)) return n;
      }
      return pugi::xml_node();
    };
    auto by_id = [&]() {
      const pugi::xml_node n = ById("#" + name);
      return Is(n, "node") ? n : pugi::xml_node();
    };
    if (kind == Kind::kName) {
      found = by_sid();
      if (!found && (found = by_id())) how = "its id";
    } else if (kind == Kind::kIdref) {
      found = by_id();
      if (!found && (found = by_sid())) how = "a sid";
    } else {
      found = name.find('/') != std::string::npos ? FindSidPath(name) : by_sid();
    }
    if (!found && kind != Kind::kSidref) {
      // Old exporters write node names; accept them, with a note.
      if (!scene_by_name_) {
        scene_by_name_.emplace();
        for (size_t i = 0; i < scene_.size(); ++i) {
          scene_by_name_->emplace(Attr(scene_[i].node, "name"), static_cast<int>(i));
        }
      }
      if (const auto it = scene_by_name_->find(name); it != scene_by_name_->end()) {
        found = scene_[static_cast<size_t>(it->second)].node;
        how = "its name attribute";
      }
    }
    int instance_index = found ? InstanceOf(found) : -1;
    if (!found) {
      Note("skin '" + s.controller_id + "': joint \"" + name +
           "\" names no node; left unbound");
    } else if (instance_index < 0) {
      Note("skin '" + s.controller_id + "': joint \"" + name +
           "\" names a node that is not in the visual scene; left unbound");
    } else {
      if (*how != '\0') {
        Note("skin '" + s.controller_id + "': joint \"" + name +
             "\" found by " + how);
      }
      const auto u = static_cast<size_t>(instance_index);
      bound_[u] = true;
      if (j < s.inverse_bind_matrices.size()) {
        const Mat4& ibm = s.inverse_bind_matrices[j];
        if (!inverse_bind_[u]) {
          inverse_bind_[u] = ibm;
        } else if ((*inverse_bind_[u] - ibm).cwiseAbs().maxCoeff() > 1e-9) {
          Note("joint \"" + name + "\": skin '" + s.controller_id +
               "' gives another INV_BIND_MATRIX than an earlier skin; the "
               "first is kept");
        }
      }
    }
    s.joints.push_back(instance_index);
  }
  skins_.push_back(std::move(s));
  return {};
}

bool HasKinematics(pugi::xml_node root) {
  for (const char* lib : {"library_kinematics_models", "library_joints",
                          "library_articulated_systems",
                          "library_kinematics_scenes"}) {
    if (Child(root, lib)) return true;
  }
  return false;
}

Error Reader::NoSkeletonError(pugi::xml_node root,
                              pugi::xml_node scene) const {
  std::string message = "no skeleton: ";
  if (scene) {
    message += "visual scene '" + Attr(scene, "id") + "' has " +
               std::to_string(scene_.size()) +
               " node(s) but none with type=\"JOINT\", and no skin "
               "controller binds one";
  } else {
    message += "the document has no <visual_scene>";
  }
  if (HasKinematics(root)) {
    message +=
        "; it has COLLADA 1.5 kinematics but no <kinematics_model> whose links "
        "would make a skeleton (a lone <library_joints> places no joint)";
  } else {
    message += " (an animation- or geometry-only document)";
  }
  return At(ErrorCode::kUnsupported, std::move(message), scene ? scene : root);
}

Result<void> Reader::BuildJoints(pugi::xml_node root, pugi::xml_node scene) {
  const size_t n = scene_.size();
  std::vector<int> joint_of(n, -1);
  std::vector<int> scene_of;  // joint -> scene node
  for (size_t i = 0; i < n; ++i) {
    const bool typed = scene_[i].node.attribute("type").value() == std::string_view("JOINT");
    if (!typed && !bound_[i]) continue;
    joint_of[i] = static_cast<int>(scene_of.size());
    scene_of.push_back(static_cast<int>(i));
  }
  if (scene_of.empty()) return Fail(NoSkeletonError(root, scene));

  // Every joint, named, with its parent joint and root.
  struct Candidate {
    ColladaJoint joint;
    int scene = -1;
    int root = -1;  // index of the root joint
  };
  std::vector<Candidate> all;
  all.reserve(scene_of.size());
  std::unordered_set<std::string> used;
  // Per base name, the next "_k" suffix to try (all below it are taken).
  std::unordered_map<std::string, int> next_suffix;
  for (size_t j = 0; j < scene_of.size(); ++j) {
    const SceneNode& sn = scene_[static_cast<size_t>(scene_of[j])];
    Candidate c;
    c.scene = scene_of[j];
    ColladaJoint& joint = c.joint;
    joint.scene_node = scene_of[j];
    const NodeNames names = NamesOf(sn.node);
    joint.id = names.id;
    joint.sid = names.sid;
    joint.collada_name = names.name;
    joint.typed_joint = names.type == "JOINT";
    if (!joint.typed_joint) {
      Note("node '" + (joint.id.empty() ? joint.collada_name : joint.id) +
           "' is not type=\"JOINT\" but a skin binds it; read as a joint");
    }
    ptrdiff_t offset = sn.node.offset_debug();
    if (offset > 0) --offset;
    if (offset >= 0) joint.line = LineAt(offset);
    for (int p = sn.parent; p >= 0; p = scene_[static_cast<size_t>(p)].parent) {
      if (joint_of[static_cast<size_t>(p)] >= 0) {
        joint.parent = joint_of[static_cast<size_t>(p)];
        break;
      }
    }
    c.root = joint.parent < 0 ? static_cast<int>(j)
                              : all[static_cast<size_t>(joint.parent)].root;
    std::string base = !joint.collada_name.empty() ? joint.collada_name
                       : !joint.id.empty()         ? joint.id
                       : !joint.sid.empty()        ? joint.sid
                                                   : "joint" + std::to_string(j);
    std::string name = base;
    if (used.count(name) != 0) {
      if (!joint.id.empty() && used.count(joint.id) == 0) {
        name = joint.id;
      } else {
        int& k = next_suffix.try_emplace(base, 2).first->second;
        for (; used.count(name) != 0; ++k) name = base + "_" + std::to_string(k);
      }
      Note("joint \"" + base + "\" (line " + std::to_string(joint.line) +
           ") is named \"" + name + "\": the name was taken");
    }
    used.insert(name);
    joint.name = std::move(name);
    all.push_back(std::move(c));
  }

  // Keep the chosen skeleton.
  std::vector<bool> keep(all.size(), true);
  if (!options_.root.empty()) {
    int chosen = -1;
    std::string available;
    for (size_t j = 0; j < all.size(); ++j) {
      const ColladaJoint& r = all[j].joint;
      if (r.parent >= 0) continue;
      if (r.id == options_.root || r.sid == options_.root ||
          r.collada_name == options_.root || r.name == options_.root) {
        chosen = static_cast<int>(j);
        break;
      }
      available += (available.empty() ? "" : ", ") + r.name;
    }
    if (chosen < 0) {
      Error e = At(ErrorCode::kNotFound,
                   "no root joint has the id, sid or name '" + options_.root +
                       "' (root joints: " + available + ")",
                   scene);
      return Fail(std::move(e));
    }
    for (size_t j = 0; j < all.size(); ++j) keep[j] = all[j].root == chosen;
  }
  std::vector<int> new_index(all.size(), -1);
  std::vector<int> scene_of_joint;  // out_.joints index -> scene node
  for (size_t j = 0; j < all.size(); ++j) {
    if (!keep[j]) continue;
    new_index[j] = static_cast<int>(out_.joints.size());
    scene_of_joint.push_back(all[j].scene);
    ColladaJoint joint = std::move(all[j].joint);
    if (joint.parent >= 0) joint.parent = new_index[static_cast<size_t>(joint.parent)];
    const SceneNode& sn = scene_[static_cast<size_t>(all[j].scene)];
    joint.model_matrix = out_.document_to_model * sn.world_document;
    if (!joint.model_matrix.allFinite()) {
      return Fail(At(ErrorCode::kParse,
                     "joint \"" + joint.name +
                         "\": its world transform is not finite (the transforms "
                         "from the root to it overflow)",
                     sn.node));
    }
    joint.model_position_m = joint.model_matrix.topRightCorner<3, 1>();
    const Mat3 linear = joint.model_matrix.topLeftCorner<3, 3>();
    const Mat3 rotation = NearestRotation(linear);
    joint.stretch = rotation.transpose() * linear / out_.unit_m;
    if ((joint.stretch - Mat3::Identity()).cwiseAbs().maxCoeff() >
        kRigidTolerance) {
      const Eigen::Vector3d sv =
          Eigen::JacobiSVD<Mat3>(joint.stretch).singularValues();
      const std::string stretch =
          General6(sv[0]) + ", " + General6(sv[1]) + ", " + General6(sv[2]);
      Note("joint \"" + joint.name + "\" is not rigid (world stretch " + stretch +
           (linear.determinant() < 0 ? ", mirrored" : "") +
           "): positions keep it, its rest rotation is the nearest rotation");
    }
    const std::optional<Mat4>& ibm = inverse_bind_[static_cast<size_t>(all[j].scene)];
    if (ibm) {
      joint.inverse_bind_matrix = *ibm;
      if (std::abs(ibm->determinant()) < 1e-300 || !ibm->allFinite() ||
          !ibm->inverse().allFinite()) {
        return Fail(At(ErrorCode::kParse,
                       "joint \"" + joint.name +
                           "\": its INV_BIND_MATRIX is singular",
                       sn.node));
      }
      const Mat4 bind = out_.document_to_model * ibm->inverse();
      joint.bind_model = Transform{bind.topRightCorner<3, 1>(),
                                   ToQuat(NearestRotation(bind.topLeftCorner<3, 3>()))};
    }
    out_.joints.push_back(std::move(joint));
  }
  for (ColladaSkin& s : skins_) {
    for (int& j : s.joints) {
      if (j < 0) continue;
      const int candidate = joint_of[static_cast<size_t>(j)];
      j = candidate < 0 ? -1 : new_index[static_cast<size_t>(candidate)];
    }
  }
  out_.skins = std::move(skins_);

  // The world transforms of the chosen rest pose, then rigid rest locals.
  const size_t count = out_.joints.size();
  std::vector<Mat4> world(count);
  for (size_t j = 0; j < count; ++j) {
    const ColladaJoint& joint = out_.joints[j];
    world[j] = joint.model_matrix;
    if (options_.rest_pose != ColladaRestPose::kBindPose) continue;
    if (joint.inverse_bind_matrix) {
      world[j] = out_.document_to_model * joint.inverse_bind_matrix->inverse();
    } else if (joint.parent >= 0) {
      const auto p = static_cast<size_t>(joint.parent);
      world[j] = world[p] * out_.joints[p].model_matrix.inverse() *
                 joint.model_matrix;
    }
    if (!world[j].allFinite()) {
      return Fail(At(ErrorCode::kParse,
                     "joint \"" + joint.name +
                         "\": its bind-pose world transform is not finite (" +
                         (joint.inverse_bind_matrix
                              ? "inverse(INV_BIND_MATRIX) overflows"
                              : "its parent's world matrix in the visual scene is "
                                "singular, so its place relative to the parent is "
                                "undefined") +
                         ")",
                     scene_[static_cast<size_t>(scene_of_joint[j])].node));
    }
  }
  std::vector<int> parents(count);
  for (size_t j = 0; j < count; ++j) parents[j] = out_.joints[j].parent;
  const std::vector<Transform> rest = RigidRests(world, parents);
  for (size_t j = 0; j < count; ++j) {
    if (!rest[j].translation_m.allFinite() || !rest[j].rotation.coeffs().allFinite()) {
      const ColladaJoint& joint = out_.joints[j];
      const SceneNode& sn = scene_[static_cast<size_t>(scene_of_joint[j])];
      return Fail(At(ErrorCode::kParse,
                     "joint \"" + joint.name +
                         "\": its rest transform is not finite (the "
                         "transforms overflow)",
                     sn.node));
    }
  }

  // The RawSkeleton tree.
  std::vector<std::vector<size_t>> children(count);
  for (size_t j = 0; j < count; ++j) {
    const int p = out_.joints[j].parent;
    if (p >= 0) {
      children[static_cast<size_t>(p)].push_back(j);
    } else {
      out_.roots.push_back(out_.joints[j].id.empty() ? out_.joints[j].name
                                                     : out_.joints[j].id);
    }
  }
  // Depth is bounded by max_depth, so recursion is safe.
  auto make = [&](auto&& self, size_t j) -> RawJoint {
    RawJoint raw;
    raw.name = out_.joints[j].name;
    raw.rest_local = rest[j];
    for (size_t c : children[j]) raw.children.push_back(self(self, c));
    return raw;
  };
  for (size_t j = 0; j < count; ++j) {
    if (out_.joints[j].parent < 0) out_.skeleton.roots.push_back(make(make, j));
  }
  return {};
}

Result<ColladaSkeleton> Reader::Run() {
  const pugi::xml_node root = doc_.root;
  ReadHeader();
  if (options_.source == ColladaSkeletonSource::kKinematicsModels) {
    if (!HasKinematicsModel(root)) {
      return Fail(At(ErrorCode::kNotFound,
                     "no <kinematics_model> in the document (the skeleton was asked for "
                     "from kinematics models)",
                     root));
    }
    return ReadKinematics(root);
  }

  bool instanced = false;
  auto found = InstancedVisualScene(root, ids_, file_, utf8_, &instanced);
  if (!found) return Fail(found.error());
  const pugi::xml_node scene = *found;
  if (scene && !instanced) {
    Note("no <scene><instance_visual_scene>; read the first visual scene '" +
         Attr(scene, "id") + "'");
  }
  if (!scene) return Fallback(root, scene);
  out_.visual_scene_id = Attr(scene, "id");
  scene_node_ = scene;
  path_.push_back(scene.internal_object());
  for (pugi::xml_node c = scene.first_child(); c; c = c.next_sibling()) {
    if (!Is(c, "node")) continue;
    auto r = Walk(c, -1, Mat4::Identity(), 1);
    if (!r) return Fail(r.error());
  }
  path_.pop_back();
  bound_.assign(scene_.size(), false);
  inverse_bind_.assign(scene_.size(), std::nullopt);
  auto skins = ReadSkins();
  if (!skins) return Fail(skins.error());
  if (!HasJoints()) return Fallback(root, scene);
  auto built = BuildJoints(root, scene);
  if (!built) return Fail(built.error());
  if (HasKinematicsModel(root)) AdoptKinematics(root);
  return std::move(out_);
}

// A document with both: when its kinematics model mirrors the visual
// joints (same names, parents and places, as posebridge's 1.5 export
// writes), the skeleton takes the model's limits and chains.
void Reader::AdoptKinematics(pugi::xml_node root) {
  const std::string how =
      " (the library reads them with ColladaReadOptions::source = kKinematicsModels)";
  if (options_.rest_pose == ColladaRestPose::kBindPose) {
    Note("the document also has kinematics models; their limits are relative to the visual "
         "scene's rest, so they are not applied to the bind pose" + how);
    return;
  }
  ColladaSkeleton model;
  model.unit_m = out_.unit_m;
  model.document_to_model = out_.document_to_model;
  ColladaReadOptions options = options_;
  options.root.clear();
  std::string differs;
  std::unordered_map<std::string, size_t> by_name;  // model joint index by name
  if (auto r = ReadKinematicsSkeleton(root, ids_, file_, utf8_, options, &model); !r) {
    differs = "they do not read: " + r.error().message;
  } else {
    for (size_t j = 0; j < model.joints.size(); ++j) by_name.emplace(model.joints[j].name, j);
    if (options_.root.empty() && model.joints.size() != out_.joints.size()) {
      differs = "the models have " + std::to_string(model.joints.size()) +
                " joints, the visual scene " + std::to_string(out_.joints.size());
    }
  }
  const auto parent_name = [](const ColladaSkeleton& s, int p) {
    return p < 0 ? std::string() : s.joints[static_cast<size_t>(p)].name;
  };
  for (size_t j = 0; j < out_.joints.size() && differs.empty(); ++j) {
    const ColladaJoint& a = out_.joints[j];
    const auto found = by_name.find(a.name);
    if (found == by_name.end()) {
      differs = "they have no joint \"" + a.name + "\"";
      continue;
    }
    const ColladaJoint& b = model.joints[found->second];
    if (parent_name(out_, a.parent) != parent_name(model, b.parent)) {
      differs = "joint \"" + a.name + "\" has another parent in the models";
    } else if ((a.model_matrix - b.model_matrix).cwiseAbs().maxCoeff() > 1e-6) {
      differs = "joint \"" + a.name + "\" is elsewhere in the models";
    }
  }
  if (!differs.empty()) {
    Note("the document also has kinematics models, which do not mirror the visual scene's "
         "joints (" + differs + "); their limits and chains are not applied" + how);
    return;
  }
  std::unordered_map<std::string, const RawJoint*> limits;
  auto index = [&](auto&& self, const RawJoint& j) -> void {
    limits[j.name] = &j;
    for (const RawJoint& c : j.children) self(self, c);
  };
  for (const RawJoint& r : model.skeleton.roots) index(index, r);
  auto apply = [&](auto&& self, RawJoint& j) -> void {
    j.limit = limits.at(j.name)->limit;
    for (RawJoint& c : j.children) self(self, c);
  };
  for (RawJoint& r : out_.skeleton.roots) apply(apply, r);
  // Chains of the joints read (ColladaReadOptions::root may leave some out).
  std::unordered_set<std::string> names;
  for (const ColladaJoint& j : out_.joints) names.insert(j.name);
  for (RawChain& c : model.skeleton.chains) {
    if (names.count(c.root) != 0 && names.count(c.tip) != 0) {
      out_.skeleton.chains.push_back(std::move(c));
    }
  }
  std::unordered_map<std::string, int> visual_index;
  for (size_t j = 0; j < out_.joints.size(); ++j) {
    visual_index.emplace(out_.joints[j].name, static_cast<int>(j));
  }
  for (ColladaKinematicAxis& axis : model.kinematic_axes) {
    const auto it = visual_index.find(model.joints[static_cast<size_t>(axis.joint)].name);
    if (it == visual_index.end()) continue;
    axis.joint = it->second;
    out_.kinematic_axes.push_back(std::move(axis));
  }
  out_.notes.insert(out_.notes.end(), model.notes.begin(), model.notes.end());
  Note("joint limits and chains come from the kinematics model, which mirrors the visual "
       "scene's joints");
}

bool Reader::HasJoints() const {
  for (size_t i = 0; i < scene_.size(); ++i) {
    if (bound_[i] || scene_[i].node.attribute("type").value() == std::string_view("JOINT")) {
      return true;
    }
  }
  return false;
}

Result<ColladaSkeleton> Reader::Fallback(pugi::xml_node root, pugi::xml_node scene) {
  if (options_.source == ColladaSkeletonSource::kAuto && HasKinematicsModel(root)) {
    return ReadKinematics(root);
  }
  return Fail(NoSkeletonError(root, scene));
}

Result<ColladaSkeleton> Reader::ReadKinematics(pugi::xml_node root) {
  out_.visual_scene_id.clear();
  auto r = ReadKinematicsSkeleton(root, ids_, file_, utf8_, options_, &out_);
  if (!r) return Fail(r.error());
  return std::move(out_);
}

}  // namespace

Result<ColladaSkeleton> ReadColladaSkeleton(const ColladaDocument& document,
                                            const ColladaReadOptions& options) {
  Reader reader(document.parsed(), options);
  return reader.Run();
}

Result<ColladaSkeleton> ReadColladaSkeleton(std::string_view bytes,
                                            const std::string& file_for_errors,
                                            const ColladaReadOptions& options) {
  ParsedDocument doc;
  doc.file = file_for_errors;
  if (auto parsed = ParseDocument(bytes, &doc); !parsed) return Fail(parsed.error());
  Reader reader(doc, options);
  return reader.Run();
}

Result<ColladaSkeleton> LoadColladaSkeleton(const std::string& path,
                                            const ColladaReadOptions& options) {
  auto bytes = ReadFile(path);
  if (!bytes) return Fail(bytes.error());
  return ReadColladaSkeleton(*bytes, path, options);
}

}  // namespace pb
