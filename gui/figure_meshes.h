// gui/figure_meshes.h: a COLLADA document's meshes on the figure: the
// wooden puppet of the original work (one rigid mesh per limb, under the
// limb's joint) and skinned characters, posed with the skeleton.
//
// The meshes come from ReadColladaGeometry (core/formats/collada_geometry.h)
// of the document the skeleton was built from. BindFigureMeshes finds, for
// each joint of the COLLADA skeleton, the joint of the built Skeleton of
// the same name. AppendPosedMeshes then poses every triangle on the CPU:
//   rigid:   model = M(j) * R(j)^-1 * joint_frame * position
//   skinned: model = sum_i w_i * M(j_i) * R(j_i)^-1 * S(j_i)
//                    * inverse_bind_model[e_i] * position / sum_i w_i
// where M is the pose's model transform (LocalToModel), R the rest pose's,
// and S the joint's frame at the document's scene pose (ColladaJoint::
// model_matrix, its linear part / unit_m, so scaled joints keep their
// scale). The rest pose thus shows every mesh exactly where the document
// puts it (as the conformance tests check against assimp), and a pose
// moves it by each joint's rigid motion. A mesh on the model root keeps
// its place; the bind shape's own entry (-1) keeps the bind position; an
// influence on a joint the Skeleton lacks is left out of the sum. Normals
// follow the linear parts (inverse transpose for rigid meshes),
// renormalised.
//
// Thread safety: plain values and pure functions.
#pragma once

#include <span>
#include <vector>

#include "core/formats/collada_geometry.h"
#include "core/formats/collada_reader.h"
#include "core/math/transform.h"
#include "core/skeleton/skeleton.h"
#include "gui/skeleton_renderer.h"

namespace pb::gui {

struct FigureMeshes {
  ColladaGeometry geometry;
  // Per ColladaSkeleton::joints index: the Skeleton's joint, or -1, and the
  // joint's scene-pose frame S (metres).
  std::vector<int> joint_of;
  std::vector<Eigen::Matrix4d> scene_frame;
  size_t triangles() const;
};

FigureMeshes BindFigureMeshes(ColladaGeometry geometry, const ColladaSkeleton& collada,
                              const Skeleton& skeleton);

// Appends the posed triangles in `colour` (SkeletonMesh's vertex layout).
// `rest_models` and `models` are LocalToModel of the rest pose and of the
// pose (size num_joints()).
void AppendPosedMeshes(const FigureMeshes& meshes, std::span<const Transform> rest_models,
                       std::span<const Transform> models, const Colour& colour, SkeletonMesh* out);

}  // namespace pb::gui
