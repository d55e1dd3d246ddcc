// The interpolators: SLERP's constant speed, NLERP's short arc, and the
// spline's continuity (it passes through the keys, its angular velocity and
// its root velocity are continuous at them, where SLERP's are not).
#include "core/animation/interpolation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <pugixml.hpp>

#include "core/formats/collada_writer.h"
#include "core/skeleton/default_humanoid.h"
#include "core/skeleton/skeleton_builder.h"
#include "tests/helpers/gtest_math.h"

namespace pb {
namespace {

constexpr double kPi = std::numbers::pi;

Quat RandomRotation(std::mt19937& rng, double max_angle_rad) {
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> angle(0.0, max_angle_rad);
  const Vec3 axis = Vec3(n(rng), n(rng), n(rng)).normalized();
  return AxisAngle(axis, angle(rng));
}

// `num_keys` keys at uneven times (gaps 0.2 .. 1.0 s), random rotations of
// every joint and a random root translation.
KeyPoseTrack RandomTrack(const Skeleton& skel, std::mt19937& rng, int num_keys,
                         double max_angle_rad = 2.0) {
  std::uniform_real_distribution<double> gap(0.2, 1.0), offset(-0.3, 0.3);
  KeyPoseTrack track;
  double t = 0.5;
  for (int k = 0; k < num_keys; ++k) {
    KeyPose key{t, 0, Pose::Rest(skel)};
    for (Quat& q : key.pose.local_rotations) q = RandomRotation(rng, max_angle_rad);
    key.pose.root_translation_m += Vec3(offset(rng), offset(rng), offset(rng));
    EXPECT_TRUE(track.Insert(skel, std::move(key)).has_value());
    t += gap(rng);
  }
  return track;
}

Pose At(const Skeleton& skel, const KeyPoseTrack& track, double t, Interpolation i) {
  Result<Pose> p = track.Sample(skel, t, i);
  EXPECT_TRUE(p.has_value()) << "t=" << t;
  return p ? *p : Pose::Rest(skel);
}

// One-sided angular velocities (rad/s, body frame) of `joint` just before and
// just after time t, by finite differences over `dt`; returns |left - right|.
double AngularVelocityJump(const Skeleton& skel, const KeyPoseTrack& track, Interpolation i,
                           double t, size_t joint, double dt) {
  const Quat before = At(skel, track, t - dt, i).local_rotations[joint];
  const Quat at = At(skel, track, t, i).local_rotations[joint];
  const Quat after = At(skel, track, t + dt, i).local_rotations[joint];
  const Vec3 left = RotationVector(before.conjugate() * at) / dt;
  const Vec3 right = RotationVector(at.conjugate() * after) / dt;
  return (left - right).norm();
}

double RootVelocityJump(const Skeleton& skel, const KeyPoseTrack& track, Interpolation i,
                        double t, double dt) {
  const Vec3 before = At(skel, track, t - dt, i).root_translation_m;
  const Vec3 at = At(skel, track, t, i).root_translation_m;
  const Vec3 after = At(skel, track, t + dt, i).root_translation_m;
  return ((at - before) / dt - (after - at) / dt).norm();
}

TEST(Interpolation, NamesRoundTripAndUnknownNamesListTheChoices) {
  for (Interpolation i : kAllInterpolations) {
    auto parsed = ParseInterpolation(InterpolationName(i));
    ASSERT_TRUE(parsed.has_value());
    EXPECT_EQ(*parsed, i);
  }
  EXPECT_EQ(InterpolationNames(), "slerp|nlerp|spline");
  auto bad = ParseInterpolation("cubic");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(bad.error().message.find("slerp, nlerp, spline"), std::string::npos)
      << bad.error().message;
}

TEST(Interpolation, RotationVectorsRoundTripWithoutNaNNearZeroAndPi) {
  std::mt19937 rng(3);
  for (double angle : {0.0, 1e-300, 1e-15, 1e-9, 1e-4, 0.5, 2.0, kPi - 1e-9, kPi}) {
    for (int k = 0; k < 20; ++k) {
      std::normal_distribution<double> n;
      const Vec3 axis = Vec3(n(rng), n(rng), n(rng)).normalized();
      const Quat q = AxisAngle(axis, angle);
      const Vec3 r = RotationVector(q);
      ASSERT_TRUE(r.allFinite()) << angle;
      EXPECT_NEAR(r.norm(), angle, 1e-12) << angle;
      // q and -q are the same rotation and give the same vector.
      EXPECT_VEC3_NEAR(r, RotationVector(QuatFromWxyz(-q.w(), -q.x(), -q.y(), -q.z())),
                       angle > kPi - 1e-6 ? 2 * kPi : 1e-12);
      const Quat back = FromRotationVector(r);
      EXPECT_NEAR(back.norm(), 1.0, 1e-15);
      EXPECT_QUAT_NEAR(q, back, 1e-12) << angle;
    }
  }
  EXPECT_QUAT_NEAR(Quat::Identity(), FromRotationVector(Vec3::Zero()), 0.0);
}

TEST(Interpolation, SlerpTurnsAtConstantAngularSpeedWithinEachSpan) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(7);
  const KeyPoseTrack track = RandomTrack(skel, rng, 4);
  const auto keys = track.keys();
  for (size_t s = 0; s + 1 < keys.size(); ++s) {
    const double t0 = keys[s].time_s, h = keys[s + 1].time_s - t0;
    constexpr int kSteps = 50;
    for (size_t j = 0; j < keys[s].pose.local_rotations.size(); ++j) {
      const double total =
          AngleBetween(keys[s].pose.local_rotations[j], keys[s + 1].pose.local_rotations[j]);
      Quat prev = keys[s].pose.local_rotations[j];
      for (int k = 1; k <= kSteps; ++k) {
        const Quat q =
            At(skel, track, t0 + h * k / kSteps, Interpolation::kSlerp).local_rotations[j];
        EXPECT_NEAR(AngleBetween(prev, q), total / kSteps, 1e-9)
            << "span " << s << " joint " << j << " step " << k;
        prev = q;
      }
    }
  }
}

TEST(Interpolation, NlerpStaysOnTheShortArcAtAVaryingSpeed) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(8);
  KeyPoseTrack track = RandomTrack(skel, rng, 3, kPi);
  const auto keys = track.keys();
  for (size_t s = 0; s + 1 < keys.size(); ++s) {
    const double t0 = keys[s].time_s, h = keys[s + 1].time_s - t0;
    for (size_t j = 0; j < keys[s].pose.local_rotations.size(); ++j) {
      const Quat& a = keys[s].pose.local_rotations[j];
      const Quat& b = keys[s + 1].pose.local_rotations[j];
      const double total = AngleBetween(a, b);
      double last_from_a = 0.0;
      for (int k = 1; k < 40; ++k) {
        const Quat q = At(skel, track, t0 + h * k / 40, Interpolation::kNlerp).local_rotations[j];
        EXPECT_NEAR(q.norm(), 1.0, 1e-15);
        // On the arc from a to b (never the long way round), moving forward.
        const double from_a = AngleBetween(a, q);
        EXPECT_NEAR(from_a + AngleBetween(q, b), total, 1e-9) << "joint " << j << " k " << k;
        EXPECT_GE(from_a, last_from_a - 1e-12);
        last_from_a = from_a;
      }
    }
  }
  // Across a 180-degree span it turns twice as fast in the middle as at the
  // ends (SLERP: at the same speed), and it takes the short way between keys
  // stored with opposite signs.
  KeyPoseTrack half_turn;
  KeyPose k0{0.0, 0, Pose::Rest(skel)}, k1{1.0, 0, Pose::Rest(skel)};
  k0.pose.local_rotations[6] = AxisAngle(Vec3::UnitX(), -kPi / 2 + 0.1);
  k1.pose.local_rotations[6] = AxisAngle(Vec3::UnitX(), kPi / 2 + 0.1);
  ASSERT_TRUE(half_turn.Insert(skel, k0).has_value());
  ASSERT_TRUE(half_turn.Insert(skel, k1).has_value());
  auto speed = [&](double t, Interpolation i) {
    constexpr double dt = 1e-6;
    return AngleBetween(At(skel, half_turn, t - dt, i).local_rotations[6],
                        At(skel, half_turn, t + dt, i).local_rotations[6]) /
           (2 * dt);
  };
  // NLERP's angular speed across a half turn is proportional to
  // 1 / ((1-u)^2 + u^2): 2 in the middle, 1 at the ends.
  EXPECT_NEAR(speed(0.5, Interpolation::kNlerp) / speed(0.01, Interpolation::kNlerp),
              2.0 * (0.99 * 0.99 + 0.01 * 0.01), 1e-6);
  EXPECT_NEAR(speed(0.5, Interpolation::kSlerp) / speed(0.01, Interpolation::kSlerp), 1.0, 1e-6);
  KeyPoseTrack wrap;
  k0.pose.local_rotations[6] = AxisAngle(Vec3::UnitX(), kPi - 0.1);
  k1.pose.local_rotations[6] = AxisAngle(Vec3::UnitX(), -kPi + 0.1);
  ASSERT_TRUE(wrap.Insert(skel, k0).has_value());
  ASSERT_TRUE(wrap.Insert(skel, k1).has_value());
  EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), kPi),
                   At(skel, wrap, 0.5, Interpolation::kNlerp).local_rotations[6], 1e-9);
}

TEST(Interpolation, SplinePassesThroughEveryKeyFromBothSides) {
  const Skeleton skel = DefaultHumanoid();
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    const KeyPoseTrack track = RandomTrack(skel, rng, 6);
    for (const KeyPose& key : track.keys()) {
      const Pose at = At(skel, track, key.time_s, Interpolation::kSpline);
      const Pose before = At(skel, track, key.time_s - 1e-9, Interpolation::kSpline);
      const Pose after = At(skel, track, key.time_s + 1e-9, Interpolation::kSpline);
      for (size_t j = 0; j < at.local_rotations.size(); ++j) {
        EXPECT_QUAT_NEAR(key.pose.local_rotations[j], at.local_rotations[j], 1e-12)
            << "seed " << seed << " t=" << key.time_s << " joint " << j;
        EXPECT_QUAT_NEAR(key.pose.local_rotations[j], before.local_rotations[j], 1e-7);
        EXPECT_QUAT_NEAR(key.pose.local_rotations[j], after.local_rotations[j], 1e-7);
      }
      EXPECT_VEC3_NEAR(key.pose.root_translation_m, at.root_translation_m, 1e-15);
      EXPECT_VEC3_NEAR(key.pose.root_translation_m, before.root_translation_m, 1e-8);
    }
  }
}

// The heart of the spline's contract. At every interior key of random tracks
// with unevenly spaced keys, the one-sided finite-difference angular
// velocities agree to within a tolerance proportional to the step (the
// one-sided differences are first-order accurate) and the disagreement
// shrinks with the step; SLERP's do not agree, whatever the step.
TEST(Interpolation, SplineAngularVelocityIsContinuousAtTheKeysAndSlerpsIsNot) {
  const Skeleton skel = DefaultHumanoid();
  double worst_spline_ratio = 0.0;
  double largest_slerp_jump = 0.0, largest_slerp_jump_fine = 0.0;
  for (unsigned seed : {11u, 12u, 13u, 14u}) {
    std::mt19937 rng(seed);
    const KeyPoseTrack track = RandomTrack(skel, rng, 5);
    const auto keys = track.keys();
    for (size_t k = 1; k + 1 < keys.size(); ++k) {
      const double t = keys[k].time_s;
      for (size_t j = 0; j < keys[k].pose.local_rotations.size(); ++j) {
        // Spans are >= 0.2 s and turn by <= pi, so the angular acceleration
        // is at most a few hundred rad/s^2: 1e3 * dt bounds the jump.
        for (double dt : {1e-3, 1e-4, 1e-5}) {
          const double jump = AngularVelocityJump(skel, track, Interpolation::kSpline, t, j, dt);
          EXPECT_LE(jump, 1e3 * dt) << "seed " << seed << " key " << k << " joint " << j
                                    << " dt " << dt;
          worst_spline_ratio = std::max(worst_spline_ratio, jump / dt);
        }
        const double coarse = AngularVelocityJump(skel, track, Interpolation::kSpline, t, j, 1e-3);
        const double fine = AngularVelocityJump(skel, track, Interpolation::kSpline, t, j, 1e-4);
        if (coarse > 1e-6) {
          EXPECT_LT(fine, 0.2 * coarse) << "the disagreement shrinks with the step";
        }
        largest_slerp_jump = std::max(
            largest_slerp_jump, AngularVelocityJump(skel, track, Interpolation::kSlerp, t, j, 1e-3));
        largest_slerp_jump_fine =
            std::max(largest_slerp_jump_fine,
                     AngularVelocityJump(skel, track, Interpolation::kSlerp, t, j, 1e-5));
      }
    }
  }
  // SLERP jumps by rad/s, and a finer step does not make that go away.
  EXPECT_GT(largest_slerp_jump, 1.0);
  EXPECT_GT(largest_slerp_jump_fine, 0.9 * largest_slerp_jump);
  // The spline's disagreement is first order in the step.
  EXPECT_LT(worst_spline_ratio, 1e3);
  RecordProperty("spline_worst_jump_per_step", std::to_string(worst_spline_ratio));
  RecordProperty("slerp_largest_jump_rad_s", std::to_string(largest_slerp_jump));
}

TEST(Interpolation, SplineRootTranslationIsC1AndSlerpsIsNot) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(21);
  const KeyPoseTrack track = RandomTrack(skel, rng, 6);
  const auto keys = track.keys();
  double slerp_largest = 0.0;
  for (size_t k = 1; k + 1 < keys.size(); ++k) {
    const double t = keys[k].time_s;
    for (double dt : {1e-3, 1e-4, 1e-5}) {
      // Root accelerations stay below ~100 m/s^2 for these keys.
      EXPECT_LE(RootVelocityJump(skel, track, Interpolation::kSpline, t, dt), 1e2 * dt)
          << "key " << k << " dt " << dt;
    }
    slerp_largest =
        std::max(slerp_largest, RootVelocityJump(skel, track, Interpolation::kSlerp, t, 1e-5));
  }
  EXPECT_GT(slerp_largest, 0.1);
}

TEST(Interpolation, SplineStartsAndEndsAtRestAndIsC1IntoTheHolds) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(5);
  const KeyPoseTrack track = RandomTrack(skel, rng, 4);
  for (double t : {track.keys().front().time_s, track.keys().back().time_s}) {
    for (size_t j = 0; j < track.keys()[0].pose.local_rotations.size(); ++j) {
      EXPECT_LE(AngularVelocityJump(skel, track, Interpolation::kSpline, t, j, 1e-4), 0.1)
          << "t=" << t << " joint " << j;
    }
    EXPECT_LE(RootVelocityJump(skel, track, Interpolation::kSpline, t, 1e-4), 0.01);
  }
}

TEST(Interpolation, SplineReproducesUniformMotionInInteriorSpans) {
  // Keys of one steady turn (0.4 rad/s about a fixed axis) and a steady root
  // drift, evenly spaced: away from the first and last span the spline is
  // exactly that motion, as a C1 interpolant of uniform motion should be.
  const Skeleton skel = DefaultHumanoid();
  const Vec3 axis = Vec3(1, 2, -0.5).normalized();
  KeyPoseTrack track;
  for (int k = 0; k < 6; ++k) {
    KeyPose key{0.5 * k, 0, Pose::Rest(skel)};
    key.pose.local_rotations[3] = AxisAngle(axis, 0.2 * k);
    key.pose.root_translation_m += Vec3(0.1, 0, -0.05) * k;
    ASSERT_TRUE(track.Insert(skel, key).has_value());
  }
  for (double t = 0.5; t <= 2.0; t += 0.05) {
    const Pose p = At(skel, track, t, Interpolation::kSpline);
    EXPECT_QUAT_NEAR(AxisAngle(axis, 0.4 * t), p.local_rotations[3], 1e-12) << "t=" << t;
    EXPECT_VEC3_NEAR(Pose::Rest(skel).root_translation_m + Vec3(0.2, 0, -0.1) * t,
                     p.root_translation_m, 1e-12)
        << "t=" << t;
  }
}

TEST(Interpolation, UnevenKeysDoNotMakeTheSplineSpin) {
  // A fast span (1 ms) beside a slow one (10 s): an unlimited three-point
  // velocity would carry the fast turn into the slow span and spin it round
  // hundreds of times. The limited one keeps each span's path within a few
  // times its SLERP angle.
  const Skeleton skel = DefaultHumanoid();
  KeyPoseTrack track;
  const double times[] = {0.0, 0.001, 10.0, 10.5};
  const double angles[] = {0.0, 1.0, 2.0, 2.0};
  for (int k = 0; k < 4; ++k) {
    KeyPose key{times[k], 0, Pose::Rest(skel)};
    key.pose.local_rotations[6] = AxisAngle(Vec3::UnitX(), angles[k]);
    ASSERT_TRUE(track.Insert(skel, key).has_value());
  }
  double path = 0.0;
  Quat prev = track.keys()[1].pose.local_rotations[6];
  for (int k = 1; k <= 10000; ++k) {
    const Quat q =
        At(skel, track, 0.001 + (10.0 - 0.001) * k / 10000, Interpolation::kSpline)
            .local_rotations[6];
    path += AngleBetween(prev, q);
    prev = q;
  }
  EXPECT_LE(path, 3.0 * 1.0 + 1e-9);
  // The hold at the end (two equal keys) stays still: no drift past 2 rad.
  for (double t = 10.0; t <= 10.5; t += 0.01) {
    EXPECT_QUAT_NEAR(AxisAngle(Vec3::UnitX(), 2.0),
                     At(skel, track, t, Interpolation::kSpline).local_rotations[6], 1e-12);
  }
}

TEST(Interpolation, EveryInterpolatorGivesUnitQuaternionsOnDegenerateKeys) {
  const Skeleton skel = DefaultHumanoid();
  KeyPoseTrack track;
  // Equal keys, a half turn, opposite signs for one rotation, keys 1 ns apart.
  const double times[] = {0.0, 1.0, 2.0, 2.000000001, 3.0, 4.0};
  const Quat rots[] = {Quat::Identity(), Quat::Identity(), AxisAngle(Vec3::UnitY(), kPi),
                       QuatFromWxyz(0, 0, -1, 0), AxisAngle(Vec3::UnitZ(), 1e-12),
                       AxisAngle(Vec3::UnitZ(), kPi - 1e-12)};
  for (int k = 0; k < 6; ++k) {
    KeyPose key{times[k], 0, Pose::Rest(skel)};
    for (Quat& q : key.pose.local_rotations) q = rots[k];
    ASSERT_TRUE(track.Insert(skel, key).has_value());
  }
  // A zero quaternion is refused with a message, and the track stays valid.
  KeyPose zero{5.0, 0, Pose::Rest(skel)};
  zero.pose.local_rotations[4] = QuatFromWxyz(0, 0, 0, 0);
  auto refused = track.Insert(skel, zero);
  ASSERT_FALSE(refused.has_value());
  EXPECT_NE(refused.error().message.find("not a unit quaternion"), std::string::npos);
  for (Interpolation i : kAllInterpolations) {
    for (double t = -0.5; t <= 4.5; t += 0.001) {
      const Pose p = At(skel, track, t, i);
      for (const Quat& q : p.local_rotations) {
        ASSERT_TRUE(std::isfinite(q.norm())) << InterpolationName(i) << " t=" << t;
        ASSERT_NEAR(q.norm(), 1.0, 1e-12) << InterpolationName(i) << " t=" << t;
      }
      ASSERT_TRUE(p.root_translation_m.allFinite());
    }
  }
}

TEST(Interpolation, SplineInsertionChangesOnlyTheNearbySpans) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(31);
  const KeyPoseTrack before = RandomTrack(skel, rng, 8);
  const auto keys = before.keys();
  KeyPoseTrack after = before;
  KeyPose extra{0.5 * (keys[3].time_s + keys[4].time_s), 0, Pose::Rest(skel)};
  ASSERT_TRUE(after.Insert(skel, extra).has_value());
  // Changed: the spans from key 2 to key 5 (the new key's two, and one more
  // on each side). Unchanged: everything else, bit for bit.
  for (double t = keys.front().time_s - 0.5; t <= keys.back().time_s + 0.5; t += 0.01) {
    const Pose a = At(skel, before, t, Interpolation::kSpline);
    const Pose b = At(skel, after, t, Interpolation::kSpline);
    const double diff = AngleBetween(a.local_rotations[6], b.local_rotations[6]);
    if (t <= keys[2].time_s || t >= keys[5].time_s) {
      EXPECT_EQ(diff, 0.0) << "t=" << t;
    } else if (t > keys[3].time_s + 0.01 && t < keys[4].time_s - 0.01) {
      EXPECT_GT(diff, 1e-6) << "t=" << t;
    }
  }
}

TEST(PoseSampler, GivesExactlyWhatSampleGivesInAnyOrderAtAnyFrameRate) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(41);
  KeyPoseTrack track = RandomTrack(skel, rng, 7);
  const double first = track.keys().front().time_s, last = track.keys().back().time_s;
  for (Interpolation i : kAllInterpolations) {
    auto sampler = PoseSampler::Create(skel, track, i);
    ASSERT_TRUE(sampler.has_value());
    EXPECT_EQ(sampler->interpolation(), i);
    Pose out;
    auto check = [&](double t) {
      ASSERT_TRUE(sampler->Sample(t, &out).has_value());
      Pose expected;
      ASSERT_TRUE(track.Sample(skel, t, i, &expected).has_value());
      for (size_t j = 0; j < expected.local_rotations.size(); ++j) {
        ASSERT_EQ(out.local_rotations[j].coeffs(), expected.local_rotations[j].coeffs())
            << InterpolationName(i) << " t=" << t << " joint " << j;
      }
      ASSERT_EQ(out.root_translation_m, expected.root_translation_m);
    };
    for (double fps : {23.976, 25.0, 29.97, 60.0, 1000.0}) {
      for (auto n = static_cast<int64_t>(std::floor(first * fps));
           n <= static_cast<int64_t>(std::ceil(last * fps)); ++n) {
        check(static_cast<double>(n) / fps);
      }
    }
    std::uniform_real_distribution<double> any(first - 1.0, last + 1.0);
    for (int k = 0; k < 500; ++k) check(any(rng));
    for (const KeyPose& key : track.keys()) check(key.time_s);
    EXPECT_FALSE(sampler->Sample(std::nan(""), &out).has_value());
  }
  // The track's own interpolator is the default.
  track.set_interpolation(Interpolation::kSpline);
  auto own = PoseSampler::Create(skel, track);
  ASSERT_TRUE(own.has_value());
  EXPECT_EQ(own->interpolation(), Interpolation::kSpline);
  const double mid = 0.5 * (first + last);
  EXPECT_QUAT_NEAR(track.Sample(skel, mid)->local_rotations[6],
                   track.Sample(skel, mid, Interpolation::kSpline)->local_rotations[6], 0.0);
  EXPECT_GT(AngleBetween(track.Sample(skel, mid)->local_rotations[6],
                         track.Sample(skel, mid, Interpolation::kSlerp)->local_rotations[6]),
            1e-6);
}

TEST(PoseSampler, RefusesEmptyTracksAndTracksOfAnotherSkeleton) {
  const Skeleton skel = DefaultHumanoid();
  KeyPoseTrack empty;
  auto s = PoseSampler::Create(skel, empty, Interpolation::kSpline);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  RawSkeleton raw;
  raw.roots.push_back(RawJoint{"only", {}, {}, JointLimit::Free()});
  const Skeleton tiny = std::move(BuildSkeleton(raw)).value();
  std::mt19937 rng(1);
  const KeyPoseTrack track = RandomTrack(skel, rng, 2);
  EXPECT_FALSE(PoseSampler::Create(tiny, track, Interpolation::kSlerp).has_value());
  Pose out;
  EXPECT_FALSE(track.Sample(tiny, 1.0, Interpolation::kSlerp, &out).has_value());
  EXPECT_TRUE(out.local_rotations.empty()) << "out is unchanged on failure";
}

// COLLADA export samples through KeyPoseTrack::Sample, so every interpolator
// reaches the file: the matrices are the spline's when asked for it.
TEST(Interpolation, ColladaExportWritesTheChosenInterpolator) {
  const Skeleton skel = DefaultHumanoid();
  std::mt19937 rng(51);
  const KeyPoseTrack track = RandomTrack(skel, rng, 4);
  const size_t elbow = static_cast<size_t>(*skel.FindJoint("l_elbow"));
  auto elbow_matrices = [&](Interpolation i) {
    ColladaExportOptions options;
    options.fps = 10.0;
    options.interpolation = i;
    auto text = WriteColladaAnimation(skel, track, options);
    EXPECT_TRUE(text.has_value());
    pugi::xml_document doc;
    EXPECT_TRUE(doc.load_string(text->c_str()));
    std::vector<double> values;
    for (pugi::xml_node a : doc.child("COLLADA").child("library_animations").children("animation")) {
      if (std::string(a.child("channel").attribute("target").value()) != "l_elbow/transform") {
        continue;
      }
      for (pugi::xml_node src : a.children("source")) {
        if (std::string(src.child("float_array").attribute("id").value()).find("matrix") ==
            std::string::npos) {
          continue;
        }
        std::istringstream in(src.child("float_array").text().get());
        double v;
        while (in >> v) values.push_back(v);
      }
    }
    return values;
  };
  const double first = track.keys().front().time_s;
  const auto first_frame = static_cast<int64_t>(std::floor(first * 10.0));
  for (Interpolation i : kAllInterpolations) {
    const std::vector<double> m = elbow_matrices(i);
    ASSERT_EQ(m.size() % 16, 0u);
    ASSERT_GT(m.size(), 16u * 10);
    for (size_t s = 0; s < m.size() / 16; ++s) {
      const double t = static_cast<double>(first_frame + static_cast<int64_t>(s)) / 10.0;
      const Eigen::Matrix3d expected =
          At(skel, track, t, i).local_rotations[elbow].toRotationMatrix();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
          ASSERT_NEAR(m[16 * s + static_cast<size_t>(4 * r + c)], expected(r, c), 1e-12)
              << InterpolationName(i) << " t=" << t;
        }
      }
    }
  }
  EXPECT_NE(elbow_matrices(Interpolation::kSlerp), elbow_matrices(Interpolation::kSpline));
}

}  // namespace
}  // namespace pb
