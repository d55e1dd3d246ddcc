// core/math/transform.h: a rigid transform (rotation then translation).
//
// Applied to a point p: translation_m + rotation * p. Lengths are metres.
// Composition follows matrices: (a * b)(p) == a(b(p)).
#pragma once

#include <Eigen/Geometry>

#include "core/math/quat.h"

namespace pb {

struct Transform {
  Vec3 translation_m = Vec3::Zero();
  Quat rotation = Quat::Identity();

  static Transform Identity() { return {}; }

  Vec3 Apply(const Vec3& p) const { return translation_m + rotation * p; }

  Transform operator*(const Transform& rhs) const {
    return Transform{translation_m + rotation * rhs.translation_m,
                     rotation * rhs.rotation};
  }

  // Column-vector 4x4 homogeneous matrix.
  Eigen::Matrix4d ToMatrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation.toRotationMatrix();
    m.topRightCorner<3, 1>() = translation_m;
    return m;
  }
};

}  // namespace pb
