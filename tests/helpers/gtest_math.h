// tests/helpers/gtest_math.h: rotation and vector assertions for GoogleTest.
//
// Rotations are compared by the angle between them (q and -q are equal), so a
// test never depends on the sign or component order of a quaternion. Both
// macros accept a streamed message: EXPECT_QUAT_NEAR(a, b, 1e-9) << "t=" << t;
#pragma once

#include <gtest/gtest.h>

#include "core/math/quat.h"

#define EXPECT_QUAT_NEAR(expected, actual, tolerance_rad)                  \
  EXPECT_LE(::pb::AngleBetween((expected), (actual)), (tolerance_rad))     \
      << "expected w,x,y,z = " << (expected).w() << "," << (expected).x()  \
      << "," << (expected).y() << "," << (expected).z() << "\n  actual = " \
      << (actual).w() << "," << (actual).x() << "," << (actual).y() << "," \
      << (actual).z() << "\n  "

#define EXPECT_VEC3_NEAR(expected, actual, tolerance)                        \
  EXPECT_LE(((expected) - (actual)).norm(), (tolerance))                     \
      << "expected " << (expected).transpose() << "\n  actual "              \
      << (actual).transpose() << "\n  "
