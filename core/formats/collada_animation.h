// core/formats/collada_animation.h: animations in from COLLADA 1.4.1 and 1.5.
//
// Reads the <library_animations> and <library_animation_clips> that Maya,
// 3ds Max (FBX COLLADA), Blender and posebridge's own writer
// (core/formats/collada_writer.h) put into a document, keeps every channel's
// keys as written, and evaluates them: a node's local matrix at time t, or
// whole poses of the skeleton that ReadColladaSkeleton() returns
// (core/formats/collada_reader.h) sampled at a frame rate.
//
// What is read: <animation> elements nested to any depth, each with its
// <source>s (float_array or Name_array behind a <technique_common><accessor
// source count stride offset>), <sampler>s (inputs INPUT, OUTPUT,
// INTERPOLATION, IN_TANGENT, OUT_TANGENT; others are ignored) and
// <channel source="#sampler" target="...">. Targets are "id/sid" (further
// "/sid"s descend), then a member selector: ".X" ".Y" ".Z" ".W" (values 0-3),
// ".ANGLE" (a rotate's angle, value 3), "(i)" (value i) or "(i)(j)" (a
// matrix element, row i column j), or nothing for the whole value (16 for a
// matrix, 3 for translate and scale, 4 for rotate, 9 lookat, 7 skew). The
// OUTPUT stride must match. A target whose id names an element that is not
// a <node> (a light, a material, ...), or whose sid names something other
// than a transform element of that node, is kept out with a note. A sampler
// without INTERPOLATION is read as LINEAR (a note says so).
//
// Interpolation, per key for the segment that starts there (COLLADA 1.4.1
// "Curve Interpolation"): LINEAR, STEP (the key's value until the next key),
// BEZIER and HERMITE. BEZIER: the segment from key i to key i+1 is the 2D
// cubic Bezier P0 = (t_i, v_i), C0 = OUT_TANGENT[i], C1 = IN_TANGENT[i+1],
// P1 = (t_i+1, v_i+1) in (time, value), solved for the curve parameter at
// time t (bisection, to the last bit). Tangent sources hold (time, value)
// pairs per output value (stride 2 x OUTPUT stride), or one number per
// output value (stride = OUTPUT stride: the "1-D tangents" of ColladaMaya 2
// and the CTS files), read as FCollada does: C0 = ((2 t_i + t_i+1)/3,
// v_i + OUT_TANGENT[i]), C1 = ((t_i + 2 t_i+1)/3, v_i+1 - IN_TANGENT[i+1]).
// Without tangents a BEZIER segment has flat control points at the thirds
// (a note says so). HERMITE: s = (t - t_i)/(t_i+1 - t_i), value =
// h00(s) v_i + h10(s) T0 + h01(s) v_i+1 + h11(s) T1 with T0 = 3 (C0 value -
// v_i) and T1 = 3 (v_i+1 - C1 value) for the control points C0, C1 read as
// for BEZIER: the same cubic as the BEZIER whose control times sit at the
// thirds. Before the first key a channel holds the first value, after the
// last the last; exactly at a key, the key's value. Any other interpolation
// name is a kUnsupported error at its Name_array. Values stay as written: a
// rotate.ANGLE going 0 -> 720 spins twice, never wraps.
//
// Evaluation: a node's local matrix at t re-applies its transform elements
// in document order (as the skeleton reader does), each with the values of
// the channels that target it substituted. Poses: every joint's world matrix
// at t is the product of the local matrices from the visual scene root down
// (through the <node> elements that contain it), converted to model space
// with <unit> and <up_axis> like the skeleton; a joint's local rotation is
// its rotation relative to its parent joint (nearest rotations, as the
// skeleton reader's rest pose), and Pose::root_translation_m is joint 0's
// model position. Joints placed by <instance_node> get their animated local
// matrix on top of the rest transform that the skeleton reader found between
// them and their parent joint.
//
// <library_animation_clips>: each <animation_clip id name start end> with
// its <instance_animation url="#animation"> elements is a clip: the channels
// inside those animations (nested ones too), played between start and end.
//
// Out of scope: external references (<instance_animation url="other.dae#">
// is a note), <animation> elements instanced by URL outside clips, TCB and
// weighted tangents (IN/OUT_TANGENT_WEIGHT are ignored), animating anything
// but transform elements, and the translations of non-root joints in a Pose
// (Pose has none; NodeLocalMatrixAt() has them).
//
// Errors: pb::Error with the file, 1-based line and column and element path
// (e.g. /COLLADA/library_animations[1]/animation[2]/channel[1]).
// kParse for broken #sampler, #source, #array and clip #animation
// references, a sampler without INPUT or OUTPUT, counts that do not match
// (accessor count x stride beyond its array, INPUT/OUTPUT/INTERPOLATION/
// tangent key counts that differ, an OUTPUT stride that does not fit the
// target), non-finite numbers, INPUT times that decrease, targets whose id
// or sid names nothing; kUnsupported for an unknown interpolation, a member
// selector that the target element has not, and past the limits of
// ColladaAnimationOptions. Errors found while evaluating (an animated rotate
// axis that becomes zero) carry the file and the element's line.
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

#include "core/animation/pose.h"
#include "core/formats/collada_reader.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

enum class ColladaInterpolation { kLinear, kStep, kBezier, kHermite };

struct ColladaAnimationOptions {
  // Limits against hostile input: <animation> nesting, channels, and keys
  // summed over all channels (source values: count x stride of every source
  // a channel reads, once per channel). Going over one is kUnsupported.
  int max_depth = 256;
  int max_channels = 100'000;
  int64_t max_keys = 20'000'000;
};

// One transform element of a node. The values it holds at rest are
// node.values[first, first + count), as written (degrees for angles).
struct ColladaTransformElement {
  std::string kind;  // "translate", "rotate", "scale", "matrix", "lookat", "skew"
  std::string sid;   // "" when absent
  int first = 0;
  int count = 0;  // TransformValueCount(kind): 3, 4, 16, 9 or 7
  int64_t line = 0;
};

// A <node> of the document, in document order: every one of the node trees
// COLLADA defines: the <node> children of each <visual_scene> of
// <library_visual_scenes> and of <library_nodes>, and the <node> children
// of those, down. Nodes elsewhere (in another library, in an <extra>) are
// neither read nor an error, and a channel that targets one is kept out
// with a note, also when the skeleton reader reaches that node through an
// <instance_node> (which breaks the schema).
struct ColladaNode {
  std::string id, sid, name;  // as written, "" when absent
  // The enclosing <node> element's index, -1 at the top of a visual scene
  // or library.
  int parent = -1;
  // true when the node sits directly or indirectly in a <visual_scene>.
  bool in_visual_scene = false;
  std::vector<ColladaTransformElement> elements;
  // The rest values of every element, in element order (one allocation per
  // node, not one per element).
  std::vector<double> values;
  // Indices into ColladaAnimations::channels that target this node.
  std::vector<int> channels;
  int64_t line = 0;
};

struct ColladaChannel {
  std::string target;        // as written, e.g. "l_hip/rotateZ.ANGLE"
  std::string animation_id;  // the innermost <animation> with an id holding it
  int node = -1;             // into ColladaAnimations::nodes
  int element = -1;          // into that node's elements
  // The channel writes element values [first_value, first_value + value_count).
  int first_value = 0;
  int value_count = 0;
  // Keys: times (seconds, non-decreasing), then value_count values per key,
  // key-major, as written (degrees for angles).
  std::vector<double> times_s;
  std::vector<double> values;
  std::vector<ColladaInterpolation> interpolations;  // one per key
  // BEZIER/HERMITE control points per key and value, key-major, each a
  // (time, value) pair: 2 * value_count numbers per key. 1-D tangents are
  // already turned into points (see the header). Empty when the sampler
  // has none.
  std::vector<double> in_tangents;
  std::vector<double> out_tangents;
  int64_t line = 0;  // the <channel> element's line
};

struct ColladaClip {
  std::string id, name;  // as written
  double start_s = 0.0, end_s = 0.0;
  // The instance_animation URLs as written, and the channels they hold.
  std::vector<std::string> animation_urls;
  std::vector<int> channels;
};

struct ColladaAnimations {
  std::string file;     // file_for_errors, for errors found when evaluating
  std::string version;  // "1.4.1" or "1.5.0"
  double unit_m = 1.0;
  ColladaUpAxis up_axis = ColladaUpAxis::kY;
  Eigen::Matrix4d document_to_model = Eigen::Matrix4d::Identity();
  std::vector<ColladaNode> nodes;
  std::vector<ColladaChannel> channels;
  std::vector<ColladaClip> clips;
  // The first and last key time over all channels (0, 0 without keys).
  double start_s = 0.0, end_s = 0.0;
  std::vector<std::string> notes;
};

// Reads every animation and clip of a COLLADA document (UTF-8, or UTF-16
// with a BOM). A document without <library_animations> reads with no
// channel. `file_for_errors` goes into errors and notes only.
Result<ColladaAnimations> ReadColladaAnimations(
    std::string_view bytes, const std::string& file_for_errors,
    const ColladaAnimationOptions& options = {});

// The same, from a document parsed once (core/formats/collada_document.h).
Result<ColladaAnimations> ReadColladaAnimations(const ColladaDocument& document,
                                                const ColladaAnimationOptions& options = {});

// ReadFile(path), then ReadColladaAnimations.
Result<ColladaAnimations> LoadColladaAnimations(
    const std::string& path, const ColladaAnimationOptions& options = {});

// The channel's value_count values at time t (document values).
std::vector<double> EvaluateChannel(const ColladaChannel& channel, double t_s);

// The node's local matrix at t, document units and axes (column vectors),
// with the channels in `channels` applied (nullptr: every channel of the
// node). Fails (kParse, at the element) when an animated value makes an
// element degenerate, e.g. a rotate axis that becomes zero.
Result<Eigen::Matrix4d> NodeLocalMatrixAt(const ColladaAnimations& animations,
                                          int node, double t_s,
                                          const std::vector<int>* channels = nullptr);

struct ColladaSampleOptions {
  // Frames per second (finite, > 0). Samples lie at the integer frames k/fps
  // from floor(start * fps) to ceil(end * fps), as the writer samples.
  double fps = 30.0;
  // A clip's id or name: its channels between its start and end. Empty:
  // every channel, between ColladaAnimations::start_s and end_s.
  std::string clip;
  // Override the time range (seconds, document time).
  std::optional<double> start_s, end_s;
};

struct ColladaSampledPoses {
  std::vector<double> times_s;  // document time of each pose
  std::vector<Pose> poses;      // in the joint order of the skeleton
  // Names of the joints that some sampled channel moves (directly or through
  // a non-joint node above them), in joint order.
  std::vector<std::string> animated_joints;
};

// The pose of `skeleton` (BuildSkeleton(collada.skeleton), so the joint
// order is collada.joints's) at time t, with `channels` applied (nullptr:
// all). Fails with kInvalidArgument when the skeleton does not match.
Result<Pose> ColladaPoseAt(const ColladaSkeleton& collada, const Skeleton& skeleton,
                           const ColladaAnimations& animations, double t_s,
                           const std::vector<int>* channels = nullptr);

// ColladaPoseAt at every frame of a clip (or of all animations). Fails with
// kInvalidArgument for a bad fps or range, kNotFound for an unknown clip.
Result<ColladaSampledPoses> SampleColladaAnimation(
    const ColladaSkeleton& collada, const Skeleton& skeleton,
    const ColladaAnimations& animations, const ColladaSampleOptions& options = {});

}  // namespace pb
