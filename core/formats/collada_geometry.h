// core/formats/collada_geometry.h: meshes in from COLLADA 1.4.1 and 1.5, for
// the figure view.
//
// Reads the <library_geometries> meshes that the visual scene places, and
// says how each one follows the skeleton that ReadColladaSkeleton()
// (core/formats/collada_reader.h) returns for the same document: rigidly
// attached to a joint (the wooden-puppet figure: one mesh per limb under
// the limb's joint node), or skinned.
//
// What is read: <geometry><mesh> with its <source>s (<float_array> behind
// <technique_common><accessor source count stride offset>; the named
// <param>s pick the components, unnamed ones are skipped), <vertices>
// (POSITION, and NORMAL when the normals are per position), and the
// primitives <triangles>, <polylist> (<vcount>), <polygons> (one <p> per
// polygon), <tristrips> and <trifans> (one <p> per strip or fan). Their
// <input semantic offset set>s may share offsets; VERTEX and NORMAL are
// read (the first NORMAL input when there are several), every other input
// only counts towards the index stride. Polygons are triangulated as fans
// from their first corner, strips keep their winding (every second
// triangle is flipped back). A <ph> (polygon with holes) is skipped, and so
// are polygons with fewer than 3 corners and <lines>/<linestrips> (no
// surface), each with a note. <convex_mesh>, <spline>, <brep> (1.5) are
// skipped with a note.
//
// Vertices: one output vertex per distinct (position index, normal source,
// normal index) of a mesh, in order of first use; ColladaMesh::
// source_vertices says which <vertices> entry each came from (skin weights
// are per entry). A mesh's primitives must share its one <vertices>.
//
// Placement: every <instance_geometry url="#geometry"> reached in the visual
// scene (the one ReadColladaSkeleton reads, through <instance_node>s too,
// every placement separately) is a rigid mesh of the node that holds it.
// It is attached to that node when the node is a joint of `skeleton`, else
// to the nearest ancestor that is (a joint that ColladaReadOptions::root
// left out does not count), else to the model root (joint -1). Positions
// and normals are in the joint's rigid rest frame (ColladaMesh::joint_frame,
// the nearest rotation and the translation of ColladaJoint::model_matrix):
// model = joint_frame * position. Any scale or skew between the joint and
// the mesh, and the joint's own, is baked into the positions.
//
// Skins: every <instance_controller> whose controller is a <skin>, directly
// or under <morph source="#skin-controller">s, is a skinned mesh. The skin's
// source is the geometry, or a <morph> controller whose base geometry is
// read (its targets are not: a note says so). Positions and normals are
// model space at the bind pose: document_to_model * bind_shape_matrix *
// position (the instancing node's own transform is not applied: in
// COLLADA's skinning equation the joints' world matrices alone place the
// skinned vertices, as assimp and Blender agree). Per vertex
// the influences from <vertex_weights> (vcount, v, its JOINT and WEIGHT
// inputs): joints as ColladaSkeleton::joints indices, taken from the
// matching ColladaSkeleton::skins entry (so joint names resolve as the
// skeleton reader resolves them); -1 for an entry that names no joint, and
// for a v index -1 (the bind shape itself). Weights are normalised to sum 1
// per vertex when ColladaGeometryOptions::normalize_weights (a note counts
// the vertices whose sum was more than 1e-4 from 1).
//
// The skeleton: pass what ReadColladaSkeleton returned for the same bytes
// (any ColladaReadOptions), or an empty ColladaSkeleton{} for a document
// without joints (then every mesh is attached to the model root and skinned
// meshes have no resolved joints). A skeleton from another document is
// kInvalidArgument. A skeleton read from COLLADA 1.5 kinematics models
// (ColladaSkeleton::source) names no visual node, so every mesh is then
// attached to the model root, with a note. ReadColladaGeometry reads the header (<unit>,
// <up_axis>) itself, so document_to_model is right for an empty skeleton.
//
// Errors: pb::Error with the file, 1-based line and column and the element
// path (e.g. /COLLADA/library_geometries/geometry[2]/mesh/polylist[1]/p).
// kParse for broken #references (instance url, <input source>, <vertices>
// without POSITION, an accessor without its array), counts that do not
// match (<p> shorter or longer than vcount's sum times the index stride,
// accessor count x stride beyond its array, vertex_weights vcount/v),
// indices out of range of their source, non-integer or negative indices,
// non-finite numbers, transforms whose product overflows; kUnsupported
// past the limits of ColladaGeometryOptions.
//
// Ownership: the functions borrow their arguments and return values.
// Thread safety: pure functions; call from any thread.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/formats/collada_reader.h"
#include "core/result.h"

namespace pb {

struct ColladaGeometryOptions {
  // Limits against hostile input: placed meshes; output vertices,
  // triangles and primitive groups summed over all placed meshes; index
  // numbers read (<p>, <vcount>, <v>, summed over every geometry and skin
  // read); node nesting and scene nodes after instancing (as
  // ColladaReadOptions). Over one: kUnsupported.
  int64_t max_meshes = 100'000;
  int64_t max_vertices = 10'000'000;
  int64_t max_triangles = 20'000'000;
  int64_t max_groups = 1'000'000;
  int64_t max_indices = 100'000'000;
  int max_depth = 256;
  int max_scene_nodes = 200'000;
  // Scale each skinned vertex's weights to sum 1 (when the sum is > 0).
  bool normalize_weights = true;
};

// A run of triangles that one primitive element (<triangles>, <polylist>,
// ...) gave.
struct ColladaPrimitiveGroup {
  std::string element;   // "triangles", "polylist", "polygons", "tristrips", "trifans"
  std::string material;  // the material symbol as written ("" when absent)
  // The <instance_material target> that the instance binds the symbol to
  // ("" when it binds none).
  std::string material_target;
  int64_t first_triangle = 0;  // into ColladaMesh::triangles / 3
  int64_t triangle_count = 0;
  int64_t line = 0;  // the primitive element's line
};

enum class ColladaMeshKind { kRigid, kSkinned };

// One placed mesh: an <instance_geometry> or an <instance_controller>.
struct ColladaMesh {
  ColladaMeshKind kind = ColladaMeshKind::kRigid;
  std::string geometry_id;    // the <geometry>'s id
  std::string geometry_name;  // its name attribute ("" when absent)
  // The <node> that holds the instance: its id, else its name ("" when it
  // has neither), and the instance element's line.
  std::string node;
  int64_t line = 0;
  // Rigid: index into ColladaSkeleton::joints, -1 for the model root.
  int joint = -1;
  // Rigid: the joint's rigid rest frame in model space (metres, Y up;
  // identity for the model root). model = joint_frame * position.
  Eigen::Matrix4d joint_frame = Eigen::Matrix4d::Identity();

  // Metres. Rigid: in the joint_frame; skinned: model space, bind pose.
  std::vector<Eigen::Vector3d> positions;
  // Unit normals, one per position, in the same frame; empty when the
  // geometry has none. A vertex of a primitive without normals in a mesh
  // whose other primitives have them gets a zero normal (a note says so).
  std::vector<Eigen::Vector3d> normals;
  // Per vertex: the <vertices> entry (position index) it came from.
  std::vector<uint32_t> source_vertices;
  // Three vertex indices per triangle, counter-clockwise as written.
  std::vector<uint32_t> triangles;
  std::vector<ColladaPrimitiveGroup> groups;

  // Skinned only: the <controller> with the <skin>, the matching entry of
  // ColladaSkeleton::skins (-1 when the skeleton has none for it).
  std::string controller_id;
  int skin = -1;
  // Per skin JOINT entry: unit_m * INV_BIND_MATRIX * inverse(
  // document_to_model). It maps a model-space bind-shape position into the
  // joint's frame in metres: the frame whose model-space matrix is the
  // joint's world transform (a FK Transform of the skeleton, or
  // ColladaJoint::model_matrix / unit_m for the scene pose). So a skinned
  // position is sum over influences of weight * world(joint) *
  // inverse_bind_model[entry] * position. Identity where the skin has no
  // INV_BIND_MATRIX.
  std::vector<Eigen::Matrix4d> inverse_bind_model;
  // Influences of vertex v: [influence_begin[v], influence_begin[v + 1]) into
  // the three arrays below (influence_begin has positions.size() + 1 entries).
  std::vector<uint32_t> influence_begin;
  std::vector<int> influence_joints;   // ColladaSkeleton::joints index or -1
  std::vector<int> influence_entries;  // skin JOINT entry, -1 for the bind shape
  std::vector<double> influence_weights;
};

struct ColladaGeometry {
  std::string version;  // "1.4.1" or "1.5.0"
  double unit_m = 1.0;
  ColladaUpAxis up_axis = ColladaUpAxis::kY;
  Eigen::Matrix4d document_to_model = Eigen::Matrix4d::Identity();
  // In scene order (depth-first, document order), one per placement.
  std::vector<ColladaMesh> meshes;
  // Skipped primitives, holes, renormalised weights, ... One sentence each.
  std::vector<std::string> notes;
};

// Reads the placed meshes of a COLLADA document (UTF-8, or UTF-16 with a
// BOM). `skeleton` is ReadColladaSkeleton's result for the same bytes, or
// empty (see the header). `file_for_errors` goes into errors and notes only.
Result<ColladaGeometry> ReadColladaGeometry(std::string_view bytes,
                                            const std::string& file_for_errors,
                                            const ColladaSkeleton& skeleton,
                                            const ColladaGeometryOptions& options = {});

// The same, from a document parsed once (core/formats/collada_document.h).
Result<ColladaGeometry> ReadColladaGeometry(const ColladaDocument& document,
                                            const ColladaSkeleton& skeleton,
                                            const ColladaGeometryOptions& options = {});

// ColladaDocument::Load(path), ReadColladaSkeleton (with
// `skeleton_options`), then ReadColladaGeometry: one parse. A document
// without joints (ReadColladaSkeleton's kUnsupported "no skeleton") reads
// with an empty skeleton; *skeleton_out, when given, receives the skeleton
// used.
Result<ColladaGeometry> LoadColladaGeometry(const std::string& path,
                                            const ColladaGeometryOptions& options = {},
                                            const ColladaReadOptions& skeleton_options = {},
                                            ColladaSkeleton* skeleton_out = nullptr);

}  // namespace pb
