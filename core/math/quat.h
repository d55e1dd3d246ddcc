// core/math/quat.h: quaternion conventions, in one place.
//
// posebridge rotations are Eigen::Quaterniond: Hamilton, unit length, active
// (v_parent = q * v_local). Eigen *stores* x, y, z, w but its 4-scalar
// constructor takes w, x, y, z. To keep that trap out of the code base, build
// quaternions only through QuatFromWxyz / QuatFromXyzw below, never from a raw
// array, a Vector4d or coeffs(). Files always name the components.
//
// Compare rotations with AngleBetween(), never component by component: q and
// -q are the same rotation.
#pragma once

#include <Eigen/Geometry>

namespace pb {

using Quat = Eigen::Quaterniond;
using Vec3 = Eigen::Vector3d;

inline Quat QuatFromWxyz(double w, double x, double y, double z) {
  return Quat(w, x, y, z);
}

// For external data that lists components positionally as x, y, z, w
// (Kinect, Vicon, ozz).
inline Quat QuatFromXyzw(double x, double y, double z, double w) {
  return Quat(w, x, y, z);
}

// The representative with w >= 0 (ties broken on the first non-zero of x, y,
// z), so that equal rotations store equal components.
Quat Canonicalize(const Quat& q);

// Rotation angle in [0, pi] between two unit quaternions.
double AngleBetween(const Quat& a, const Quat& b);

// Spherical linear interpolation along the shortest arc: constant angular
// speed, Slerp(a, b, 0) == a, Slerp(a, b, 1) is the rotation b. t in [0, 1].
Quat SlerpShortest(const Quat& a, const Quat& b, double t);

// True when |q| is within `tolerance` of 1 and no component is NaN or inf.
bool IsUnit(const Quat& q, double tolerance = 1e-6);

// Rotation about a unit axis by `angle_rad`.
Quat AxisAngle(const Vec3& unit_axis, double angle_rad);

}  // namespace pb
