// tests/core/formats/collada_geometry_test.cc: COLLADA mesh import.
//
// Small documents written here (triangles with shared offsets, polylist,
// polygons with a hole, strips and fans, rigid attachment to joints through
// instance_node, a skin with bind shape and weights, unit and up-axis
// conversion, located errors, limits), then every file in
// ../shared/data/collada that has geometry: it reads, and rigid and
// skinned meshes satisfy what the file says. Expected values are worked out
// by hand in the comments, never taken from the reader. The comparison with
// assimp is in collada_geometry_assimp_test.cc.
#include "core/formats/collada_geometry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/file.h"
#include "tests/helpers/gtest_math.h"
#include "tests/helpers/collada_files.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

std::string Doc(const std::string& scene_nodes, const std::string& libraries,
                const std::string& asset = "<unit meter=\"1\"/><up_axis>Y_UP</up_axis>") {
  return "<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"http://www.collada.org/2005/11/"
         "COLLADASchema\" version=\"1.4.1\">\n<asset>" +
         asset + "</asset>\n" + libraries +
         "\n<library_visual_scenes><visual_scene id=\"S\">\n" + scene_nodes +
         "\n</visual_scene></library_visual_scenes>\n"
         "<scene><instance_visual_scene url=\"#S\"/></scene>\n</COLLADA>\n";
}

// A float source of `values` with params X Y Z (or `params`).
std::string FloatSource(const std::string& id, const std::string& values, int count,
                        const std::string& params = "<param name=\"X\" type=\"float\"/>"
                                                    "<param name=\"Y\" type=\"float\"/>"
                                                    "<param name=\"Z\" type=\"float\"/>",
                        int stride = 3) {
  return "<source id=\"" + id + "\"><float_array id=\"" + id + "-a\">" + values +
         "</float_array><technique_common><accessor source=\"#" + id + "-a\" count=\"" +
         std::to_string(count) + "\" stride=\"" + std::to_string(stride) + "\">" + params +
         "</accessor></technique_common></source>\n";
}

// A unit square in z = 0 (corners 0..3 counter-clockwise from (0,0,0)) and
// one normal +Z, with the primitives given.
std::string Square(const std::string& id, const std::string& primitives) {
  return "<geometry id=\"" + id + "\" name=\"" + id + "-name\"><mesh>\n" +
         FloatSource(id + "-pos", "0 0 0  1 0 0  1 1 0  0 1 0", 4) +
         FloatSource(id + "-nrm", "0 0 1", 1) + "<vertices id=\"" + id +
         "-v\"><input semantic=\"POSITION\" source=\"#" + id + "-pos\"/></vertices>\n" +
         primitives + "\n</mesh></geometry>\n";
}

std::string Inputs(const std::string& id, int vertex_offset, int normal_offset) {
  return "<input semantic=\"VERTEX\" source=\"#" + id + "-v\" offset=\"" +
         std::to_string(vertex_offset) + "\"/><input semantic=\"NORMAL\" source=\"#" + id +
         "-nrm\" offset=\"" + std::to_string(normal_offset) + "\"/>";
}

ColladaGeometry Read(const std::string& doc, const ColladaSkeleton& skeleton = {},
                     const ColladaGeometryOptions& options = {}) {
  auto r = ReadColladaGeometry(doc, "test.dae", skeleton, options);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().ToString());
  return r ? std::move(*r) : ColladaGeometry{};
}

Error ReadError(const std::string& doc, const ColladaSkeleton& skeleton = {},
                const ColladaGeometryOptions& options = {}) {
  auto r = ReadColladaGeometry(doc, "test.dae", skeleton, options);
  EXPECT_FALSE(r.has_value());
  return r ? Error{} : r.error();
}

ColladaSkeleton Skeleton(const std::string& doc) {
  auto r = ReadColladaSkeleton(doc, "test.dae");
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().ToString());
  return r ? std::move(*r) : ColladaSkeleton{};
}

Vec3 Model(const ColladaMesh& m, size_t v) {
  return (m.joint_frame * m.positions[v].homogeneous()).head<3>();
}

bool HasNote(const std::vector<std::string>& notes, const std::string& part) {
  return std::any_of(notes.begin(), notes.end(),
                     [&](const std::string& n) { return n.find(part) != std::string::npos; });
}

std::string Placed(const std::string& geometry, const std::string& extra = "") {
  return "<node id=\"n\" name=\"n\"><instance_geometry url=\"#" + geometry + "\">" + extra +
         "</instance_geometry></node>";
}

TEST(ColladaGeometryTest, TrianglesWithSharedOffsets) {
  // VERTEX and NORMAL share offset 0 in the first group (so the normal
  // source must have an entry per corner index: here a 4-entry one), and
  // have offsets 0 and 1 in the second; a TEXCOORD at offset 2 only widens
  // the stride.
  const std::string g =
      "<geometry id=\"g\"><mesh>" + FloatSource("g-pos", "0 0 0  1 0 0  1 1 0  0 1 0", 4) +
      FloatSource("g-nrm", "0 0 1", 1) +
      FloatSource("g-nrm4", "0 0 1  0 0 1  0 0 1  0 0 2", 4) +
      FloatSource("g-uv", "0 0", 1,
                  "<param name=\"S\" type=\"float\"/><param name=\"T\" type=\"float\"/>", 2) +
      "<vertices id=\"g-v\"><input semantic=\"POSITION\" source=\"#g-pos\"/></vertices>"
      "<triangles count=\"1\" material=\"red\"><input semantic=\"VERTEX\" source=\"#g-v\" "
      "offset=\"0\"/><input semantic=\"NORMAL\" source=\"#g-nrm4\" offset=\"0\"/>"
      "<p>0 1 2</p></triangles>"
      "<triangles count=\"1\" material=\"blue\"><input semantic=\"VERTEX\" source=\"#g-v\" "
      "offset=\"0\"/><input semantic=\"NORMAL\" source=\"#g-nrm\" offset=\"1\"/>"
      "<input semantic=\"TEXCOORD\" source=\"#g-uv\" offset=\"2\" set=\"0\"/>"
      "<p>0 0 0  2 0 0  3 0 0</p></triangles></mesh></geometry>";
  const ColladaGeometry geo = Read(Doc(
      Placed("g", "<bind_material><technique_common><instance_material symbol=\"red\" "
                  "target=\"#RedMat\"/></technique_common></bind_material>"),
      "<library_geometries>" + g + "</library_geometries>"));
  ASSERT_EQ(geo.meshes.size(), 1u);
  const ColladaMesh& m = geo.meshes[0];
  EXPECT_EQ(m.kind, ColladaMeshKind::kRigid);
  EXPECT_EQ(m.joint, -1);
  EXPECT_EQ(m.geometry_id, "g");
  EXPECT_EQ(m.node, "n");
  // Group 1: (0,n0) (1,n1) (2,n2); group 2: (0,N0) (2,N0) (3,N0), where
  // (2,n2) and (2,N0) are distinct pairs: 6 vertices.
  ASSERT_EQ(m.positions.size(), 6u);
  ASSERT_EQ(m.triangles.size(), 6u);
  EXPECT_EQ(m.triangles, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(m.source_vertices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_VEC3_NEAR(Vec3(1, 1, 0), m.positions[4], 0.0);
  ASSERT_EQ(m.normals.size(), 6u);
  // n2 = (0 0 2) comes out unit length.
  EXPECT_VEC3_NEAR(Vec3(0, 0, 1), m.normals[2], 1e-15);
  ASSERT_EQ(m.groups.size(), 2u);
  EXPECT_EQ(m.groups[0].material, "red");
  EXPECT_EQ(m.groups[0].material_target, "#RedMat");
  EXPECT_EQ(m.groups[1].material, "blue");
  EXPECT_EQ(m.groups[1].material_target, "");
  EXPECT_EQ(m.groups[1].first_triangle, 1);
  EXPECT_EQ(m.groups[1].triangle_count, 1);
}

TEST(ColladaGeometryTest, PolylistIsFanTriangulated) {
  // A quad (4 corners) and a triangle: 2 + 1 triangles; the quad's fan is
  // (0 1 2) (0 2 3).
  const ColladaGeometry geo = Read(Doc(
      Placed("q"), "<library_geometries>" +
                       Square("q", "<polylist count=\"2\">" + Inputs("q", 0, 1) +
                                       "<vcount>4 3</vcount><p>0 0 1 0 2 0 3 0  0 0 1 0 "
                                       "3 0</p></polylist>") +
                       "</library_geometries>"));
  ASSERT_EQ(geo.meshes.size(), 1u);
  const ColladaMesh& m = geo.meshes[0];
  EXPECT_EQ(m.positions.size(), 4u);  // (v, n0) for v = 0..3, shared
  EXPECT_EQ(m.triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 3}));
  EXPECT_EQ(m.groups[0].element, "polylist");
}

TEST(ColladaGeometryTest, PolygonsWithAHoleSkipThatPolygon) {
  const ColladaGeometry geo = Read(Doc(
      Placed("q"),
      "<library_geometries>" +
          Square("q", "<polygons count=\"3\">" + Inputs("q", 0, 1) +
                          "<p>0 0 1 0 2 0 3 0</p>"
                          "<ph><p>0 0 1 0 2 0 3 0</p><h>0 0 1 0 2 0</h></ph>"
                          "<p>2 0 3 0 0 0</p></polygons>") +
          "</library_geometries>"));
  ASSERT_EQ(geo.meshes.size(), 1u);
  const ColladaMesh& m = geo.meshes[0];
  // The quad (2 triangles) and the last triangle; the <ph> is not read.
  EXPECT_EQ(m.triangles.size(), 9u);
  EXPECT_EQ(m.groups[0].triangle_count, 3);
  EXPECT_TRUE(HasNote(geo.notes, "1 polygon(s) with holes (<ph>) skipped")) << geo.notes.size();
}

TEST(ColladaGeometryTest, StripsFansAndLines) {
  const std::string vertex_only = "<input semantic=\"VERTEX\" source=\"#q-v\" offset=\"0\"/>";
  const ColladaGeometry geo = Read(Doc(
      Placed("q"),
      "<library_geometries>" +
          Square("q", "<tristrips count=\"1\">" + vertex_only +
                          "<p>0 1 3 2</p></tristrips>"
                          "<trifans count=\"1\">" + vertex_only +
                          "<p>0 1 2 3</p></trifans>"
                          "<lines count=\"1\">" + vertex_only + "<p>0 1</p></lines>") +
          "</library_geometries>"));
  ASSERT_EQ(geo.meshes.size(), 1u);
  const ColladaMesh& m = geo.meshes[0];
  // Output vertices in order of first use: positions 0, 1, 3, 2. The strip
  // 0 1 3 2 gives (0 1 3) and, every second triangle with its first two
  // corners swapped, (3 1 2): both counter-clockwise seen from +Z. The fan
  // 0 1 2 3 gives (0 1 2) (0 2 3). In output indices:
  EXPECT_EQ(m.source_vertices, (std::vector<uint32_t>{0, 1, 3, 2}));
  EXPECT_EQ(m.triangles, (std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 0, 1, 3, 0, 3, 2}));
  EXPECT_TRUE(m.normals.empty());
  for (size_t t = 0; t < m.triangles.size(); t += 3) {
    const Vec3 a = m.positions[m.triangles[t]], b = m.positions[m.triangles[t + 1]],
               c = m.positions[m.triangles[t + 2]];
    EXPECT_GT((b - a).cross(c - a).z(), 0.0) << "triangle " << t / 3;
  }
  EXPECT_TRUE(HasNote(geo.notes, "<lines>/<linestrips> element(s) skipped"));
}

// A joint J at (0, 2, 0) turned 90 degrees about Z, a plain node N below it
// (translate 1 0 0 in J's frame: model (0, 3, 0)), and the square placed in
// N through <instance_node> of a library node; a second square at the
// scene root. With <unit meter="0.5"> and Z_UP.
std::string RigidDoc() {
  return Doc(
      "<node id=\"J\" name=\"J\" sid=\"J\" type=\"JOINT\"><translate>0 0 4</translate>"
      "<rotate>0 0 1 90</rotate>"
      "<node id=\"N\" name=\"N\"><translate>2 0 0</translate>"
      "<instance_node url=\"#L\"/></node></node>"
      "<node id=\"top\"><translate>0 0 2</translate><instance_geometry url=\"#q\"/></node>",
      "<library_geometries>" +
          Square("q", "<triangles count=\"2\">" + Inputs("q", 0, 1) +
                          "<p>0 0 1 0 2 0  0 0 2 0 3 0</p></triangles>") +
          "</library_geometries><library_nodes><node id=\"L\"><scale>2 2 2</scale>"
          "<instance_geometry url=\"#q\"/></node></library_nodes>",
      "<unit meter=\"0.5\"/><up_axis>Z_UP</up_axis>");
}

TEST(ColladaGeometryTest, RigidMeshesAttachToTheNearestJoint) {
  const std::string doc = RigidDoc();
  const ColladaSkeleton skeleton = Skeleton(doc);
  ASSERT_EQ(skeleton.joints.size(), 1u);
  const ColladaGeometry geo = Read(doc, skeleton);
  ASSERT_EQ(geo.meshes.size(), 2u);
  // Document Z_UP (x, y, z) is model (x, z, -y), times 0.5 m.
  // J: document (0 0 4) -> model (0, 2, 0); its rotation: 90 degrees about
  // document +Z = model +Y. N: J * translate(2 0 0): document (0, 2, 4) ->
  // model (0, 2, -1). L scales by 2: the square's corner (1, 1, 0) is at
  // document (0, 2, 4) + Rz90 * (2, 2, 0) = (-2, 4, 4) -> model (-1, 2, -2).
  const ColladaMesh& a = geo.meshes[0];
  EXPECT_EQ(a.joint, 0);
  EXPECT_EQ(a.node, "L");
  EXPECT_VEC3_NEAR(Vec3(0, 2, 0), Vec3(a.joint_frame.topRightCorner<3, 1>()), 1e-12);
  ASSERT_EQ(a.positions.size(), 4u);
  EXPECT_VEC3_NEAR(Vec3(-1, 2, -2), Model(a, 2), 1e-12);
  // In J's frame, whose axes are J's own (the document's axes turned by
  // J's rotation; the up-axis conversion is part of joint_frame): the
  // offset from J is (2, 0, 0) + 2 * (1, 1, 0) = (4, 2, 0) units = (2, 1, 0) m.
  EXPECT_VEC3_NEAR(Vec3(2, 1, 0), a.positions[2], 1e-12);
  // The normal: +Z of the square = +Z of J's frame (J turns about it).
  EXPECT_VEC3_NEAR(Vec3(0, 0, 1), a.normals[0], 1e-12);
  EXPECT_VEC3_NEAR(Vec3(0, 1, 0), Vec3(a.joint_frame.topLeftCorner<3, 3>() * a.normals[0]),
                   1e-12);
  // The root-placed one: model root, document (0 0 2) -> model (0, 1, 0).
  const ColladaMesh& b = geo.meshes[1];
  EXPECT_EQ(b.joint, -1);
  EXPECT_TRUE(b.joint_frame.isIdentity());
  EXPECT_VEC3_NEAR(Vec3(0.5, 1, -0.5), b.positions[2], 1e-12);
}

TEST(ColladaGeometryTest, ANodeInstancedTwiceAttachesEachCopyToItsJoint) {
  // Joint LJ (in library_nodes, holding the square) placed under A at
  // x = 1 and under B at x = 5: two joints, two meshes, each on its own.
  // All on one line, so lines cannot tell the copies apart.
  std::string doc = Doc(
      "<node id=\"A\" name=\"A\" type=\"JOINT\"><translate>1 0 0</translate>"
      "<instance_node url=\"#LJ\"/></node>"
      "<node id=\"B\" name=\"B\" type=\"JOINT\"><translate>5 0 0</translate>"
      "<instance_node url=\"#LJ\"/></node>",
      "<library_geometries>" +
          Square("q", "<triangles count=\"2\">" + Inputs("q", 0, 1) +
                          "<p>0 0 1 0 2 0  0 0 2 0 3 0</p></triangles>") +
          "</library_geometries><library_nodes><node id=\"LJ\" name=\"LJ\" "
          "type=\"JOINT\"><translate>0 1 0</translate><instance_geometry url=\"#q\"/>"
          "</node></library_nodes>");
  std::replace(doc.begin(), doc.end(), '\n', ' ');
  const ColladaSkeleton skeleton = Skeleton(doc);
  ASSERT_EQ(skeleton.joints.size(), 4u);  // A, LJ, B, LJ (renamed)
  const ColladaGeometry geo = Read(doc, skeleton);
  ASSERT_EQ(geo.meshes.size(), 2u);
  EXPECT_EQ(geo.meshes[0].joint, 1);
  EXPECT_EQ(geo.meshes[1].joint, 3);
  EXPECT_VEC3_NEAR(Vec3(1, 1, 0), Vec3(geo.meshes[0].joint_frame.topRightCorner<3, 1>()), 0.0);
  EXPECT_VEC3_NEAR(Vec3(5, 1, 0), Vec3(geo.meshes[1].joint_frame.topRightCorner<3, 1>()), 0.0);
  // Positions relative to the joint are the square as written.
  EXPECT_VEC3_NEAR(Vec3(1, 1, 0), geo.meshes[1].positions[2], 1e-15);
  EXPECT_VEC3_NEAR(Vec3(6, 2, 0), Model(geo.meshes[1], 2), 1e-15);

  // With only the skeleton under B, A's copy hangs from the model root.
  ColladaReadOptions only_b;
  only_b.root = "B";
  auto b = ReadColladaSkeleton(doc, "test.dae", only_b);
  ASSERT_TRUE(b.has_value()) << b.error().ToString();
  const ColladaGeometry geo_b = Read(doc, *b);
  ASSERT_EQ(geo_b.meshes.size(), 2u);
  EXPECT_EQ(geo_b.meshes[0].joint, -1);
  EXPECT_VEC3_NEAR(Vec3(2, 2, 0), geo_b.meshes[0].positions[2], 1e-15);
  EXPECT_EQ(geo_b.meshes[1].joint, 1);
}

TEST(ColladaGeometryTest, WithoutSkeletonEverythingHangsFromTheRoot) {
  const ColladaGeometry geo = Read(RigidDoc());
  ASSERT_EQ(geo.meshes.size(), 2u);
  EXPECT_EQ(geo.meshes[0].joint, -1);
  EXPECT_VEC3_NEAR(Vec3(-1, 2, -2), geo.meshes[0].positions[2], 1e-12);
  EXPECT_DOUBLE_EQ(geo.unit_m, 0.5);
}

TEST(ColladaGeometryTest, ASkeletonOfAnotherDocumentIsRefused) {
  const ColladaSkeleton other = Skeleton(
      Doc("<node id=\"X\" name=\"X\" type=\"JOINT\"/>", "", "<unit meter=\"1\"/>"));
  const Error e = ReadError(RigidDoc(), other);
  EXPECT_EQ(e.code, ErrorCode::kInvalidArgument) << e.ToString();
}

// Two joints A (origin) and B (at x = 1), a skin with a bind shape that
// moves the square up by 10, weights: vertex 0 all A, 1 all B, 2 half and
// half (written 0.25 + 0.25: normalised), 3 A with a -1 (bind shape) entry.
std::string SkinDoc(const std::string& v = "0 0  1 0  0 1 1 1  0 0 -1 2",
                    const std::string& vcount = "1 1 2 2") {
  return Doc(
      "<node id=\"A\" name=\"A\" sid=\"A\" type=\"JOINT\">"
      "<node id=\"B\" name=\"B\" sid=\"B\" type=\"JOINT\"><translate>1 0 0</translate></node>"
      "</node>"
      "<node id=\"mesh\"><translate>100 0 0</translate>"
      "<instance_controller url=\"#morphy\"><skeleton>#A</skeleton></instance_controller>"
      "</node>",
      "<library_geometries>" +
          Square("q", "<triangles count=\"2\">" + Inputs("q", 0, 1) +
                          "<p>0 0 1 0 2 0  0 0 2 0 3 0</p></triangles>") +
          "</library_geometries><library_controllers>"
          "<controller id=\"morphy\"><morph source=\"#sk\" method=\"NORMALIZED\"/></controller>"
          "<controller id=\"sk\"><skin source=\"#q\">"
          "<bind_shape_matrix>1 0 0 0  0 1 0 10  0 0 1 0  0 0 0 1</bind_shape_matrix>"
          "<source id=\"sk-j\"><Name_array id=\"sk-ja\" count=\"2\">A B</Name_array>"
          "<technique_common><accessor source=\"#sk-ja\" count=\"2\"><param name=\"JOINT\" "
          "type=\"name\"/></accessor></technique_common></source>" +
          FloatSource("sk-m",
                      "1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1   1 0 0 -1  0 1 0 0  0 0 1 0  0 0 0 1",
                      2, "<param name=\"TRANSFORM\" type=\"float4x4\"/>", 16) +
          FloatSource("sk-w", "1 0.25 0.5", 3, "<param type=\"float\"/>", 1) +
          "<joints><input semantic=\"JOINT\" source=\"#sk-j\"/>"
          "<input semantic=\"INV_BIND_MATRIX\" source=\"#sk-m\"/></joints>"
          "<vertex_weights count=\"4\"><input semantic=\"JOINT\" source=\"#sk-j\" offset=\"0\"/>"
          "<input semantic=\"WEIGHT\" source=\"#sk-w\" offset=\"1\"/>"
          "<vcount>" + vcount + "</vcount><v>" + v + "</v></vertex_weights>"
          "</skin></controller></library_controllers>");
}

TEST(ColladaGeometryTest, SkinnedMeshHasBindShapeAndWeights) {
  const std::string doc = SkinDoc();
  const ColladaSkeleton skeleton = Skeleton(doc);
  ASSERT_EQ(skeleton.joints.size(), 2u);
  ASSERT_EQ(skeleton.skins.size(), 1u);
  const ColladaGeometry geo = Read(doc, skeleton);
  ASSERT_EQ(geo.meshes.size(), 1u);
  const ColladaMesh& m = geo.meshes[0];
  EXPECT_EQ(m.kind, ColladaMeshKind::kSkinned);
  EXPECT_EQ(m.controller_id, "sk");
  EXPECT_EQ(m.skin, 0);
  EXPECT_EQ(m.geometry_id, "q");
  // The bind shape lifts by 10; the node's translate 100 is not applied.
  ASSERT_EQ(m.positions.size(), 4u);
  EXPECT_VEC3_NEAR(Vec3(1, 11, 0), m.positions[2], 1e-12);
  ASSERT_EQ(m.influence_begin.size(), 5u);
  // Vertex 0: A (joint 0) weight 1.
  EXPECT_EQ(m.influence_begin[1] - m.influence_begin[0], 1u);
  EXPECT_EQ(m.influence_joints[m.influence_begin[0]], 0);
  // Vertex 1: B weight 0.25 alone -> normalised to 1.
  EXPECT_EQ(m.influence_joints[m.influence_begin[1]], 1);
  EXPECT_DOUBLE_EQ(m.influence_weights[m.influence_begin[1]], 1.0);
  // Vertex 2: A 0.25 + B 0.25 -> 0.5 each.
  EXPECT_DOUBLE_EQ(m.influence_weights[m.influence_begin[2]], 0.5);
  EXPECT_DOUBLE_EQ(m.influence_weights[m.influence_begin[2] + 1], 0.5);
  // Vertex 3: A 1 and the bind shape (-1) 0.5 -> 2/3 and 1/3.
  EXPECT_EQ(m.influence_entries[m.influence_begin[3] + 1], -1);
  EXPECT_EQ(m.influence_joints[m.influence_begin[3] + 1], -1);
  EXPECT_NEAR(m.influence_weights[m.influence_begin[3]], 2.0 / 3.0, 1e-15);
  EXPECT_TRUE(HasNote(geo.notes, "normalised"));
  EXPECT_TRUE(HasNote(geo.notes, "morph targets are not applied"));
  // B's inverse bind matrix (unit 1, Y up: as written): translate -1.
  ASSERT_EQ(m.inverse_bind_model.size(), 2u);
  EXPECT_DOUBLE_EQ(m.inverse_bind_model[1](0, 3), -1.0);
}

TEST(ColladaGeometryTest, SkinErrorsAreLocated) {
  // A JOINT index 2 of a 2-joint skin.
  Error e = ReadError(SkinDoc("0 0  2 0  0 1 1 1  0 0 -1 2"));
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_NE(e.message.find("JOINT index 2"), std::string::npos) << e.ToString();
  EXPECT_NE(e.element_path.find("vertex_weights"), std::string::npos) << e.ToString();
  // v shorter than vcount says.
  e = ReadError(SkinDoc("0 0  1 0  0 1 1 1  0 0", "1 1 2 2"));
  EXPECT_NE(e.message.find("<v> has 10"), std::string::npos) << e.ToString();
  // vcount for 3 vertices of 4.
  e = ReadError(SkinDoc("0 0  1 0  0 1 1 1", "1 1 2"));
  EXPECT_NE(e.message.find("<vcount> has 3 entries"), std::string::npos) << e.ToString();
}

// Exporters write plain integers; a whole number written otherwise is the
// same index ("+1", "1.0", "1e0", "-0" and padding zeros).
TEST(ColladaGeometryTest, WholeNumbersInAnyFormAreIndices) {
  auto doc = [](const std::string& p) {
    return Doc(Placed("q"), "<library_geometries>\n" +
                                Square("q", "<triangles count=\"2\">" + Inputs("q", 0, 1) +
                                                "<p>" + p + "</p></triangles>") +
                                "</library_geometries>");
  };
  const ColladaGeometry plain = Read(doc("0 0 1 0 2 0  0 0 2 0 3 0"));
  const ColladaGeometry odd = Read(doc(" -0 0\n+1 0.0 2.0 0e5\t0 -0 2e0 00 0003 0 "));
  ASSERT_EQ(plain.meshes.size(), 1u);
  ASSERT_EQ(odd.meshes.size(), 1u);
  EXPECT_EQ(plain.meshes[0].triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(odd.meshes[0].triangles, plain.meshes[0].triangles);
  EXPECT_EQ(odd.meshes[0].positions, plain.meshes[0].positions);
}

TEST(ColladaGeometryTest, BadIndicesGiveLocatedErrors) {
  auto doc = [](const std::string& primitives) {
    return Doc(Placed("q"), "<library_geometries>\n" + Square("q", primitives) +
                                "</library_geometries>");
  };
  // NORMAL index 1 of a one-entry source, on the line of the <p>.
  Error e = ReadError(doc("<triangles count=\"1\">" + Inputs("q", 0, 1) +
                          "\n<p>0 0 1 1 2 0</p></triangles>"));
  EXPECT_EQ(e.code, ErrorCode::kParse);
  EXPECT_EQ(e.file, "test.dae");
  EXPECT_NE(e.message.find("NORMAL index 1 (number 4)"), std::string::npos) << e.ToString();
  EXPECT_GT(e.line, 1);
  EXPECT_GT(e.column, 0);
  EXPECT_NE(e.element_path.find("/triangles[1]/p"), std::string::npos) << e.element_path;
  // VERTEX index 4 of 4.
  e = ReadError(doc("<triangles count=\"1\">" + Inputs("q", 0, 1) +
                    "<p>0 0 1 0 4 0</p></triangles>"));
  EXPECT_NE(e.message.find("VERTEX index 4"), std::string::npos) << e.ToString();
  // A <p> shorter than the vcount sum times the stride.
  e = ReadError(doc("<polylist count=\"1\">" + Inputs("q", 0, 1) +
                    "<vcount>4</vcount><p>0 0 1 0 2 0</p></polylist>"));
  EXPECT_NE(e.message.find("<p> has 6"), std::string::npos) << e.ToString();
  // Not a multiple of 3 corners.
  e = ReadError(doc("<triangles count=\"1\">" + Inputs("q", 0, 1) +
                    "<p>0 0 1 0</p></triangles>"));
  EXPECT_NE(e.message.find("not a multiple of 3"), std::string::npos) << e.ToString();
  // Negative and fractional indices.
  e = ReadError(doc("<triangles count=\"1\">" + Inputs("q", 0, 1) +
                    "<p>0 0 -1 0 2 0</p></triangles>"));
  EXPECT_NE(e.message.find("not an index"), std::string::npos) << e.ToString();
  e = ReadError(doc("<triangles count=\"1\">" + Inputs("q", 0, 1) +
                    "<p>0 0 1.5 0 2 0</p></triangles>"));
  EXPECT_NE(e.message.find("not an index"), std::string::npos) << e.ToString();
  // What the error shows of the first bad token, and which number it is.
  const std::pair<const char*, const char*> shown[] = {
      {"0 0 1 0 2147483648 0", "number 5 (\"2147483648\")"},
      {"0 0 1 0 12345678901 0", "number 5 (\"12345678901\")"},
      {"0 0 1 0 2.5e0 x", "number 5 (\"2.5\")"},
      {"0 0 1 0 - 0", "number 5 (\"-\")"},
      {"0 0 1 0 2 zero", "number 6 (\"zero\")"},
      {"0 0 1 0 2 inf", "number 6 (\"inf\")"},
  };
  for (const auto& [p, message] : shown) {
    e = ReadError(doc("<triangles count=\"1\">" + Inputs("q", 0, 1) + "<p>" + p +
                      "</p></triangles>"));
    EXPECT_NE(e.message.find(std::string(message) + " is not an index"), std::string::npos)
        << p << ": " << e.ToString();
  }
  // The limit on indices comes first, whatever the tokens are.
  ColladaGeometryOptions few;
  few.max_indices = 4;
  e = ReadError(doc("<triangles count=\"1\">" + Inputs("q", 0, 1) +
                    "<p>0 0 x 0 2 0</p></triangles>"),
                {}, few);
  EXPECT_EQ(e.code, ErrorCode::kUnsupported) << e.ToString();
  // A missing source and a missing <vertices>.
  e = ReadError(doc("<triangles count=\"1\"><input semantic=\"VERTEX\" source=\"#q-v\" "
                    "offset=\"0\"/><input semantic=\"NORMAL\" source=\"#nothing\" "
                    "offset=\"1\"/><p>0 0 1 0 2 0</p></triangles>"));
  EXPECT_NE(e.message.find("names no <source>"), std::string::npos) << e.ToString();
  e = ReadError(doc("<triangles count=\"1\"><input semantic=\"VERTEX\" source=\"#q-pos\" "
                    "offset=\"0\"/><p>0 1 2</p></triangles>"));
  EXPECT_NE(e.message.find("names no <vertices>"), std::string::npos) << e.ToString();
  // A primitive input without its offset.
  e = ReadError(doc("<triangles count=\"1\"><input semantic=\"VERTEX\" source=\"#q-v\"/>"
                    "<p>0 1 2</p></triangles>"));
  EXPECT_NE(e.message.find("has no offset"), std::string::npos) << e.ToString();
}

TEST(ColladaGeometryTest, BadSourcesGiveErrors) {
  auto doc = [](const std::string& positions, int count) {
    return Doc(Placed("g"),
               "<library_geometries><geometry id=\"g\"><mesh>" +
                   FloatSource("g-pos", positions, count) +
                   "<vertices id=\"g-v\"><input semantic=\"POSITION\" source=\"#g-pos\"/>"
                   "</vertices><triangles count=\"1\"><input semantic=\"VERTEX\" "
                   "source=\"#g-v\" offset=\"0\"/><p>0 1 2</p></triangles></mesh></geometry>"
                   "</library_geometries>");
  };
  Error e = ReadError(doc("0 0 0 1 0 0 1 1 inf", 3));
  EXPECT_NE(e.message.find("\"inf\" is not a finite number"), std::string::npos) << e.ToString();
  e = ReadError(doc("0 0 0 1 0 0 1 1", 3));
  EXPECT_NE(e.message.find("reaches past the end of its array (8 numbers)"), std::string::npos)
      << e.ToString();
  e = ReadError(doc("0 0 0 1 0 0 1 1 0", 2));
  EXPECT_NE(e.message.find("VERTEX index 2"), std::string::npos) << e.ToString();
}

TEST(ColladaGeometryTest, LimitsAreUnsupported) {
  const std::string doc = RigidDoc();
  ColladaGeometryOptions options;
  options.max_vertices = 6;  // two placements of 4 vertices
  EXPECT_EQ(ReadError(doc, {}, options).code, ErrorCode::kUnsupported);
  options = {};
  options.max_indices = 10;
  EXPECT_EQ(ReadError(doc, {}, options).code, ErrorCode::kUnsupported);
  options = {};
  options.max_triangles = 3;
  EXPECT_EQ(ReadError(doc, {}, options).code, ErrorCode::kUnsupported);
  options = {};
  options.max_meshes = 1;
  EXPECT_EQ(ReadError(doc, {}, options).code, ErrorCode::kUnsupported);
  options = {};
  options.max_groups = 1;  // one group, placed twice
  EXPECT_EQ(ReadError(doc, {}, options).code, ErrorCode::kUnsupported);
}

TEST(ColladaGeometryTest, DegeneratePolygonsAndNoMeshAreNotes) {
  const ColladaGeometry geo = Read(Doc(
      Placed("q") + "<node id=\"c\"><instance_geometry url=\"#curve\"/></node>",
      "<library_geometries>" +
          Square("q", "<polylist count=\"2\">" + Inputs("q", 0, 1) +
                          "<vcount>2 3</vcount><p>0 0 1 0  0 0 1 0 2 0</p></polylist>") +
          "<geometry id=\"curve\"><spline><control_vertices/></spline></geometry>"
          "</library_geometries>"));
  ASSERT_EQ(geo.meshes.size(), 2u);
  EXPECT_EQ(geo.meshes[0].triangles.size(), 3u);
  EXPECT_TRUE(geo.meshes[1].triangles.empty());
  EXPECT_TRUE(HasNote(geo.notes, "fewer than 3 corners skipped"));
  EXPECT_TRUE(HasNote(geo.notes, "is <spline>, not a <mesh>"));
}

// ---- Conformance: the real files ---------------------------------------

std::vector<std::string> FilesWithGeometry() {
  std::vector<std::string> files;
  for (const std::string& f : testing::SharedColladaFiles(/*with_zae=*/false)) {
    auto bytes = ReadFile(testing::SharedDataPath("collada/" + f));
    if (bytes && bytes->find("<geometry") != std::string::npos) files.push_back(f);
  }
  return files;
}

TEST(ColladaGeometryConformanceTest, EveryFileWithGeometryReads) {
  PB_REQUIRE_SHARED_DATA("collada");
  const std::vector<std::string> files = FilesWithGeometry();
  ASSERT_GE(files.size(), 20u);
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    ColladaSkeleton skeleton;
    auto geo = LoadColladaGeometry(testing::SharedDataPath("collada/" + f), {}, {}, &skeleton);
    ASSERT_TRUE(geo.has_value()) << geo.error().ToString();
    EXPECT_FALSE(geo->meshes.empty());
    size_t triangles = 0, vertices = 0;
    for (const ColladaMesh& m : geo->meshes) {
      triangles += m.triangles.size() / 3;
      vertices += m.positions.size();
      for (uint32_t i : m.triangles) ASSERT_LT(i, m.positions.size());
      for (const Eigen::Vector3d& n : m.normals) {
        ASSERT_TRUE(n.isZero() || std::abs(n.norm() - 1.0) < 1e-12);
      }
      if (m.kind == ColladaMeshKind::kSkinned) {
        ASSERT_EQ(m.influence_begin.size(), m.positions.size() + 1);
        for (size_t v = 0; v < m.positions.size(); ++v) {
          double sum = 0.0;
          for (uint32_t i = m.influence_begin[v]; i < m.influence_begin[v + 1]; ++i) {
            sum += m.influence_weights[i];
          }
          EXPECT_NEAR(sum, 1.0, 1e-6) << "vertex " << v;
        }
      }
    }
    std::printf("[ geometry ] %-44s %zu meshes, %zu vertices, %zu triangles, %zu joints\n",
                f.c_str(), geo->meshes.size(), vertices, triangles, skeleton.joints.size());
  }
}

TEST(ColladaGeometryConformanceTest, SkinnedFilesBindEveryInfluence) {
  for (const char* f : {"collada-dom/1.4/Seymour.dae", "cts/skin_4_influence_softimage75.dae"}) {
    PB_REQUIRE_SHARED_DATA(std::string("collada/") + f);
    SCOPED_TRACE(f);
    ColladaSkeleton skeleton;
    auto geo = LoadColladaGeometry(testing::SharedDataPath(std::string("collada/") + f), {}, {},
                                   &skeleton);
    ASSERT_TRUE(geo.has_value()) << geo.error().ToString();
    ASSERT_EQ(geo->meshes.size(), 1u);
    const ColladaMesh& m = geo->meshes[0];
    EXPECT_EQ(m.kind, ColladaMeshKind::kSkinned);
    EXPECT_EQ(m.skin, 0);
    size_t most = 0;
    for (size_t v = 0; v + 1 < m.influence_begin.size(); ++v) {
      most = std::max<size_t>(most, m.influence_begin[v + 1] - m.influence_begin[v]);
    }
    for (int j : m.influence_joints) {
      ASSERT_GE(j, 0);
      ASSERT_LT(static_cast<size_t>(j), skeleton.joints.size());
    }
    // At the bind pose, skinning must give back the bind shape: for every
    // influence, model world(bind) * inverse_bind_model = identity where
    // the joint's bind_model is the inverse of its first skin's IBM (one
    // skin here), so each vertex's skinned position equals its position.
    for (size_t v = 0; v < m.positions.size(); v += 97) {
      Vec3 skinned = Vec3::Zero();
      for (uint32_t i = m.influence_begin[v]; i < m.influence_begin[v + 1]; ++i) {
        const ColladaJoint& joint = skeleton.joints[static_cast<size_t>(m.influence_joints[i])];
        // The joint's bind frame in model space, metres: document_to_model *
        // inverse(IBM) / unit_m.
        const Eigen::Matrix4d unit_inverse =
            Eigen::Vector4d(1 / skeleton.unit_m, 1 / skeleton.unit_m, 1 / skeleton.unit_m, 1)
                .asDiagonal();
        const Eigen::Matrix4d bind =
            skeleton.document_to_model * joint.inverse_bind_matrix->inverse() * unit_inverse;
        const size_t entry = static_cast<size_t>(m.influence_entries[i]);
        skinned += m.influence_weights[i] *
                   (bind * m.inverse_bind_model[entry] * m.positions[v].homogeneous()).head<3>();
      }
      EXPECT_VEC3_NEAR(m.positions[v], skinned, 1e-9) << "vertex " << v;
    }
    std::printf("[ geometry ] %s: up to %zu influences per vertex\n", f, most);
    if (std::string(f).find("4_influence") != std::string::npos) {
      EXPECT_EQ(most, 4u);
    }
  }
}

TEST(ColladaGeometryConformanceTest, KinematicsLinksAreRigidUnderTheirNodes) {
  PB_REQUIRE_SHARED_DATA("collada/cts/kin15_link_rotate_translate.dae");
  auto geo = LoadColladaGeometry(
      testing::SharedDataPath("collada/cts/kin15_link_rotate_translate.dae"));
  ASSERT_TRUE(geo.has_value()) << geo.error().ToString();
  // GREIFER holds OBERARM and UNTERARM (the ARM box, 500 x 50 x 50 mm) and
  // SCHWENKER1/2; no node is a joint (the skeleton is the 1.5 kinematics
  // model, whose joints are no visual node), so all four hang from the
  // model root, with a note. <unit meter="0.001">.
  ASSERT_EQ(geo->meshes.size(), 4u);
  EXPECT_TRUE(std::any_of(geo->notes.begin(), geo->notes.end(), [](const std::string& n) {
    return n.find("kinematics models") != std::string::npos;
  }));
  EXPECT_EQ(geo->meshes[0].node, "OBERARM");
  EXPECT_EQ(geo->meshes[0].geometry_id, "ARM");
  EXPECT_EQ(geo->meshes[0].joint, -1);
  EXPECT_EQ(geo->meshes[0].positions.size(), 8u * 3u);  // 8 corners x 3 face normals
  EXPECT_EQ(geo->meshes[0].triangles.size(), 12u * 3u);
  Eigen::Vector3d lo = geo->meshes[0].positions[0], hi = lo;
  for (const Eigen::Vector3d& p : geo->meshes[0].positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  EXPECT_NEAR((hi - lo).maxCoeff(), 0.5, 1e-9);
}

}  // namespace
}  // namespace pb
