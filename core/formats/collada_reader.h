// core/formats/collada_reader.h: skeletons in from COLLADA 1.4.1 and 1.5.
//
// Reads the joint hierarchy that Maya, 3ds Max, Softimage, Blender and
// posebridge's own writer (core/formats/collada_writer.h) put into a COLLADA
// document, and returns it as an editable RawSkeleton in posebridge's model
// space (metres, right-handed, Y up) plus what the file said about it.
//
// What is a joint: every <node type="JOINT"> of the visual scene that
// <scene><instance_visual_scene> names (the first <visual_scene> when there is
// no <scene>), including nodes of <library_nodes> (or anywhere else in the
// document) placed with <instance_node url="#id">, and every node that a
// skin controller instanced in that scene binds even when its type is NODE.
// A joint's parent is its nearest joint ancestor; the transforms of non-joint
// nodes in between (and above a root joint) are folded into its rest_local.
//
// Transforms: every <translate>, <rotate> (degrees), <matrix> (row-major),
// <scale>, <lookat> and <skew> (RenderMan style, degrees) of a node is
// applied in document order, so Maya's translate / jointOrientZ/Y/X /
// rotateZ/Y/X / rotateAxis* stacks come out as Maya shows them. <unit meter>
// scales to metres and <up_axis> (X_UP, Y_UP, Z_UP) is turned into Y up.
//
// Non-rigid transforms: a RawJoint's rest transform is rigid. The reader
// keeps every joint's full world matrix (ColladaJoint::model_matrix), so
// model-space joint positions are exact whatever scale, skew or lookat the
// file holds: a joint's rest translation is its world position expressed in
// its parent's rigid frame, i.e. the parent's scale is baked into the child
// translations. The rest rotation is the nearest rotation to the world
// linear part (polar decomposition); what it left out is kept per joint in
// ColladaJoint::stretch and each non-rigid joint gets a note.
//
// Skins: for every <instance_controller> in the scene whose controller is a
// <skin> (directly or under <morph>s), joint names are resolved as COLLADA
// says: Name_array entries are sids searched breadth-first below each
// <skeleton> root (the whole scene when there is none), then ids, then node
// names; IDREF_array entries are ids, then sids; SIDREF_array entries are
// "id/sid/..." paths or bare sids. The INV_BIND_MATRIX of each joint and the
// skin's bind_shape_matrix are reported as written. With
// ColladaRestPose::kBindPose a bound joint's world transform is
// inverse(INV_BIND_MATRIX) instead of its visual-scene transform.
//
// Animations (<library_animations>, <library_animation_clips>) are not read
// here: core/formats/collada_animation.h reads them, for the joints this
// reader returns and for animation-only documents alike.
//
// COLLADA 1.5 kinematics (ColladaSkeletonSource): a document whose visual
// scene has no joint, such as a robot written by OpenRAVE or the Khronos
// conformance files, is read from its <kinematics_model>s instead (those
// that <scene><instance_kinematics_scene> instances, through articulated
// systems too; every model of <library_kinematics_models> when the scene
// instances none). Each model's root <link> becomes a root joint placed by
// the link's transforms. Each <attachment_full> becomes one joint per axis
// of the <joint> it names (<instance_joint url> into <library_joints>, or a
// joint defined in the model): the first at the attachment's transforms,
// further axes of a compound joint at the same place, children of the one
// before. Joints are named by the <instance_joint>'s name, else the
// <joint>'s, else the sid the model gives it, with ".<axis sid>" for each
// axis of a compound joint; root joints by the link's name, else its sid,
// else the model's name or id. A link's own transforms follow its joint's
// motion, so they are folded into the rest transforms of the links
// attached to it. Revolute
// axes become hinge limits (core/kinematics/joint_limits.h) about the axis
// with the <limits> as written when they fit within +-180 degrees of the
// rest (a range is shifted by whole turns when that makes it fit, and cut
// to +-180 with a note when it does not; a bound left out, or a range of a
// full turn, frees the joint about the axis). posebridge joints only turn,
// so a prismatic axis becomes a joint locked at 0, with a note. Chains:
// every <frame_origin>/<frame_tip> pair of an articulated system (and of
// OpenRAVE's <extra type="manipulator">), the tip's transforms as the end
// effector; without any, one chain from the root link to each leaf link.
// ColladaSkeleton::kinematic_axes keeps every axis as written. Closed loops
// (<attachment_start>, <attachment_end>) are skipped with a note, and the
// joint values of the kinematics scene are not applied (the rest pose is
// every axis at 0). A document with both JOINT nodes and a kinematics
// model (posebridge's own 1.5 export, collada_writer.h) is read from its
// visual scene; when the model mirrors those joints (same names, parents
// and places within 1e-6 m) the skeleton takes the model's limits and
// chains, else a note says where they differ (not with kBindPose, whose
// rest frames are not the model's).
//
// Out of scope, with a kUnsupported error that says so: documents with no
// joint in the visual scene and no kinematics model (animation-only
// scenes, whose channels ReadColladaAnimations() still reads; a lone
// <library_joints> that no model links), COLLADA 1.3 and older, and .zae
// archives passed as bytes (the CLI unzips them; see cli/common.cc).
// External references (<instance_node url="other.dae#id">) are skipped with
// a note.
//
// Joint names: the node's name attribute, else its id, else its sid. A name
// that is taken already (two skeletons with equal names, a node instanced
// twice) becomes the node's id when that is free, else gets "_2", "_3", ...;
// every renaming gets a note. The file's own id, sid and name stay in
// ColladaJoint.
//
// Errors: pb::Error with the file, 1-based line and column and the element
// path (e.g. /COLLADA/library_visual_scenes/visual_scene[1]/node[4]/rotate[2]).
// kParse for malformed XML or COLLADA (wrong value counts, non-finite
// numbers, transforms whose product overflows, broken #id references,
// instance_node cycles), kUnsupported as above and past the limits of
// ColladaReadOptions, kNotFound when ColladaReadOptions::root names no root.
//
// Ownership: the functions borrow their arguments and return values.
// Thread safety: pure functions; call from any thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/formats/collada_document.h"
#include "core/math/transform.h"
#include "core/result.h"
#include "core/skeleton/raw_skeleton.h"

namespace pb {

enum class ColladaUpAxis { kX, kY, kZ };

enum class ColladaRestPose {
  // rest_local = the joint's transform in the visual scene (default).
  kVisualScene,
  // Joints a skin binds get their bind pose, inverse(INV_BIND_MATRIX) of
  // the first skin that binds them; the others keep their visual-scene
  // transform relative to their parent.
  kBindPose,
};

// Where the skeleton comes from.
enum class ColladaSkeletonSource {
  // The visual scene's joints when it has any, else the kinematics models.
  kAuto,
  kVisualScene,
  kKinematicsModels,
};

struct ColladaReadOptions {
  // Keep only the skeleton whose root joint has this id, sid, name
  // attribute or joint name (from kinematics models: the kinematics
  // model's id or name, or a root link's sid or name). Empty (default):
  // every root joint, all under one RawSkeleton.
  std::string root;
  ColladaRestPose rest_pose = ColladaRestPose::kVisualScene;
  ColladaSkeletonSource source = ColladaSkeletonSource::kAuto;
  // Limits against hostile input: element nesting (node in node, through
  // instance_node too), the number of scene nodes after instancing, and
  // the number of skin joint entries (Name/IDREF/SIDREF_array entries,
  // summed over every instanced skin). Going over one is kUnsupported.
  int max_depth = 256;
  int max_scene_nodes = 200'000;
  int64_t max_skin_joints = 200'000;
};

// One joint, in the order of ColladaSkeleton::joints: depth-first, parents
// before children, the same order BuildSkeleton() gives the RawSkeleton.
struct ColladaJoint {
  // The RawJoint's name (unique within the skeleton; see the header).
  std::string name;
  // The node's attributes as written ("" when absent).
  std::string id;
  std::string sid;
  std::string collada_name;
  // Index of the parent joint in ColladaSkeleton::joints; -1 for a root.
  int parent = -1;
  // Where the <node> element starts in the (UTF-8) document, 1-based.
  int64_t line = 0;
  // The node's place among the visual scene's nodes after instancing:
  // depth-first, in document order, a node placed twice counted twice. The
  // geometry reader (collada_geometry.h) attaches meshes by it.
  int scene_node = -1;
  // false when the node is not type="JOINT" but a skin binds it.
  bool typed_joint = true;
  // The node's full world matrix in the visual scene, in model space
  // (metres, Y up; column vectors), with any scale or skew the file has.
  Eigen::Matrix4d model_matrix = Eigen::Matrix4d::Identity();
  // model_matrix's translation: the joint's world position, metres.
  Vec3 model_position_m = Vec3::Zero();
  // rotation^T * (world linear part / unit): identity for a rigid joint,
  // else the scale/skew that the rigid rest transform leaves out.
  Eigen::Matrix3d stretch = Eigen::Matrix3d::Identity();
  // The INV_BIND_MATRIX of the first skin that binds the joint, as written
  // (document units and axes, column vectors); absent when no skin binds it.
  std::optional<Eigen::Matrix4d> inverse_bind_matrix;
  // inverse(inverse_bind_matrix) converted to model space (metres, Y up),
  // rigid part; absent when no skin binds the joint.
  std::optional<Transform> bind_model;
};

// One skin controller instanced in the scene.
struct ColladaSkin {
  std::string controller_id;           // the <controller> holding the <skin>
  std::string instance_controller_url;  // as written, e.g. "#boyShape-skin"
  // The <skeleton> URIs of the instance_controller, as written.
  std::vector<std::string> skeleton_urls;
  // bind_shape_matrix as written (document units and axes); identity when
  // absent.
  Eigen::Matrix4d bind_shape_matrix = Eigen::Matrix4d::Identity();
  // The JOINT source's entries as written, and per entry the index into
  // ColladaSkeleton::joints (-1 when it names no node of the scene, or a
  // joint that ColladaReadOptions::root left out).
  std::vector<std::string> joint_names;
  std::vector<int> joints;
  // Per entry: the INV_BIND_MATRIX as written (column vectors).
  std::vector<Eigen::Matrix4d> inverse_bind_matrices;
};

// One axis of a COLLADA 1.5 kinematics joint, as written.
enum class ColladaAxisType { kRevolute, kPrismatic };
struct ColladaKinematicAxis {
  std::string model_id;    // the <kinematics_model>'s id
  std::string joint_sid;   // how the model names the joint ("j1")
  std::string joint_id;    // the <joint> element's id ("" when it has none)
  std::string axis_sid;    // the <revolute>/<prismatic> sid
  ColladaAxisType type = ColladaAxisType::kRevolute;
  // Unit axis in the joint's frame.
  Vec3 axis = Vec3::UnitZ();
  // <limits> as written: degrees for revolute axes, document units for
  // prismatic ones; absent when the file leaves a bound out.
  std::optional<double> min, max;
  // The joint this axis became, an index into ColladaSkeleton::joints.
  int joint = -1;
};

struct ColladaSkeleton {
  // Metres, Y up. rest_local per ColladaReadOptions::rest_pose. From the
  // visual scene: no chains (COLLADA's visual scenes have none) and free
  // joint limits, unless a mirroring kinematics model gives them; from
  // kinematics models: their chains and limits.
  RawSkeleton skeleton;
  // kVisualScene or kKinematicsModels: where `skeleton` came from.
  ColladaSkeletonSource source = ColladaSkeletonSource::kVisualScene;
  // Every axis of the kinematics models read (empty for a visual scene).
  std::vector<ColladaKinematicAxis> kinematic_axes;
  // "1.4.1" or "1.5.0", from the root element's namespace.
  std::string version;
  // The root element's version attribute as written ("1.4.1", "1.4.0", ...).
  std::string version_attribute;
  // Metres per document unit (<unit meter>; 1 when absent or empty).
  double unit_m = 1.0;
  ColladaUpAxis up_axis = ColladaUpAxis::kY;
  // Maps document coordinates to model space: scale by unit_m, rotate the
  // up axis to +Y. model = document_to_model * document.
  Eigen::Matrix4d document_to_model = Eigen::Matrix4d::Identity();
  std::string visual_scene_id;
  std::vector<ColladaJoint> joints;
  // The ids of the root joints, in order (joint names where a root has no
  // id).
  std::vector<std::string> roots;
  std::vector<ColladaSkin> skins;
  // Things a user may want to know: renamed joints, non-rigid joints,
  // skipped references, unresolved skin joints. One sentence each.
  std::vector<std::string> notes;
};

// Reads a COLLADA document from `bytes` (UTF-8, or UTF-16 with a BOM).
// `file_for_errors` goes into errors and notes only.
Result<ColladaSkeleton> ReadColladaSkeleton(
    std::string_view bytes, const std::string& file_for_errors,
    const ColladaReadOptions& options = {});

// The same, from a document parsed once (core/formats/collada_document.h).
Result<ColladaSkeleton> ReadColladaSkeleton(const ColladaDocument& document,
                                            const ColladaReadOptions& options = {});

// ReadFile(path), then ReadColladaSkeleton. A .zae (zip) archive fails with
// kUnsupported: core reads no zip; the CLI extracts the document.
Result<ColladaSkeleton> LoadColladaSkeleton(
    const std::string& path, const ColladaReadOptions& options = {});

}  // namespace pb
