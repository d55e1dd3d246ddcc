#include "gui/figure_meshes.h"

#include <Eigen/Geometry>
#include <optional>

namespace pb::gui {

size_t FigureMeshes::triangles() const {
  size_t n = 0;
  for (const ColladaMesh& m : geometry.meshes) n += m.triangles.size() / 3;
  return n;
}

FigureMeshes BindFigureMeshes(ColladaGeometry geometry, const ColladaSkeleton& collada,
                              const Skeleton& skeleton) {
  FigureMeshes out;
  out.geometry = std::move(geometry);
  out.joint_of.reserve(collada.joints.size());
  out.scene_frame.reserve(collada.joints.size());
  const double unit_m = collada.unit_m > 0.0 ? collada.unit_m : 1.0;
  for (const ColladaJoint& j : collada.joints) {
    out.joint_of.push_back(skeleton.FindJoint(j.name).value_or(-1));
    Eigen::Matrix4d frame = j.model_matrix;
    frame.topLeftCorner<3, 3>() /= unit_m;
    out.scene_frame.push_back(frame);
  }
  return out;
}

namespace {

Eigen::Matrix4d Matrix(const Transform& t) { return t.ToMatrix(); }

void Push(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Colour& c, SkeletonMesh* out) {
  out->Add(p, n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitY(), c);
}

}  // namespace

void AppendPosedMeshes(const FigureMeshes& meshes, std::span<const Transform> rest_models,
                       std::span<const Transform> models, const Colour& colour, SkeletonMesh* out) {
  const auto joint = [&](int collada_joint) {
    if (collada_joint < 0 || static_cast<size_t>(collada_joint) >= meshes.joint_of.size())
      return -1;
    const int j = meshes.joint_of[static_cast<size_t>(collada_joint)];
    return j >= 0 && static_cast<size_t>(j) < models.size() &&
                   static_cast<size_t>(j) < rest_models.size()
               ? j
               : -1;
  };
  // Per COLLADA joint, once: its pose motion M R^-1 (nullopt for a joint
  // the Skeleton lacks), and that motion applied to its scene frame S.
  std::vector<std::optional<Eigen::Matrix4d>> motion(meshes.joint_of.size());
  std::vector<Eigen::Matrix4d> skin_frame(meshes.joint_of.size(), Eigen::Matrix4d::Identity());
  for (size_t cj = 0; cj < meshes.joint_of.size(); ++cj) {
    const int j = joint(static_cast<int>(cj));
    if (j < 0) continue;
    motion[cj] = Matrix(models[static_cast<size_t>(j)]) *
                 Matrix(rest_models[static_cast<size_t>(j)]).inverse();
    skin_frame[cj] = *motion[cj] * meshes.scene_frame[cj];
  }
  std::vector<Eigen::Vector3d> positions, normals;
  for (const ColladaMesh& m : meshes.geometry.meshes) {
    positions.assign(m.positions.size(), Eigen::Vector3d::Zero());
    normals.assign(m.positions.size(), Eigen::Vector3d::Zero());
    const bool has_normals = m.normals.size() == m.positions.size();
    if (m.kind == ColladaMeshKind::kRigid) {
      Eigen::Matrix4d place = m.joint_frame;
      if (joint(m.joint) >= 0) place = *motion[static_cast<size_t>(m.joint)] * m.joint_frame;
      const Eigen::Matrix3d normal_map = place.topLeftCorner<3, 3>().inverse().transpose();
      for (size_t v = 0; v < m.positions.size(); ++v) {
        positions[v] = (place * m.positions[v].homogeneous()).head<3>();
        if (has_normals) normals[v] = normal_map * m.normals[v];
      }
    } else {
      const bool weighted = m.influence_begin.size() == m.positions.size() + 1;
      for (size_t v = 0; v < m.positions.size(); ++v) {
        const Eigen::Vector4d p = m.positions[v].homogeneous();
        Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_n = Eigen::Vector3d::Zero();
        double total = 0.0;
        if (weighted) {
          for (uint32_t i = m.influence_begin[v]; i < m.influence_begin[v + 1]; ++i) {
            const double w = m.influence_weights[i];
            const int e = m.influence_entries[i];
            Eigen::Matrix4d skin = Eigen::Matrix4d::Identity();  // the bind shape (e = -1)
            if (e >= 0) {
              const int cj = m.influence_joints[i];
              if (joint(cj) < 0 || static_cast<size_t>(e) >= m.inverse_bind_model.size()) continue;
              skin = skin_frame[static_cast<size_t>(cj)] *
                     m.inverse_bind_model[static_cast<size_t>(e)];
            }
            sum_p += w * (skin * p).head<3>();
            if (has_normals) sum_n += w * (skin.topLeftCorner<3, 3>() * m.normals[v]);
            total += w;
          }
        }
        if (total > 1e-12) {
          positions[v] = sum_p / total;
          normals[v] = sum_n;
        } else {  // no influence that counts: the bind shape
          positions[v] = m.positions[v];
          normals[v] = has_normals ? m.normals[v] : Eigen::Vector3d::Zero();
        }
      }
    }
    for (size_t t = 0; t + 2 < m.triangles.size(); t += 3) {
      const uint32_t a = m.triangles[t], b = m.triangles[t + 1], c = m.triangles[t + 2];
      if (a >= positions.size() || b >= positions.size() || c >= positions.size()) continue;
      // Without normals (or with zero ones), the face's own.
      const Eigen::Vector3d face = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
      for (const uint32_t i : {a, b, c}) {
        Push(positions[i], normals[i].norm() > 1e-12 ? normals[i] : face, colour, out);
      }
    }
  }
}

}  // namespace pb::gui
