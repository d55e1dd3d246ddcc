// core/animation/pose_complexity.h: how much a key-pose track moves the body,
// as one number, K = T + R.
//
// The measure of the original ANVIL pose-annotation evaluation (Nguyen and
// Kipp, "Annotation of Human Gesture using 3D Skeleton Controls", LREC 2010),
// generalized from one pose to any skeleton and a whole key-pose track:
//
//   T = mean end-effector path length (m) x number of effectors moved
//   R = mean joint rotation angle (rad) x number of joints changed
//   K = T + R   (the plain sum of the two numbers: metres plus radians)
//
// with, exactly:
//   effectors  the end effector of every chain of the skeleton (the tip
//              joint's model transform applied to Chain::effector_offset_m).
//              Path length L_c: the length of the effector's model-space path
//              along the interpolated motion, root translation included.
//   movable    every non-root joint whose limit allows some rotation (a free
//   joints     limit counts as movable; a hinge with min == max or a ball
//              with all ranges zero does not). Roots are left out: their
//              rotation is the figure's orientation in the scene, and their
//              motion already shows in the effector paths. Rotation angle
//              A_j: the angle the joint's local rotation turns through along
//              the motion (the sum of AngleBetween over the samples), so a
//              joint that bends and comes back counts both ways.
//   means      over all effectors and all movable joints, moved or not:
//              T = (sum L_c / #effectors) * #moved and
//              R = (sum A_j / #movable) * #changed, so complexity grows with
//              how far and with how many parts move. 0 when the skeleton
//              has no chain (T) or no movable joint (R).
//   moved /    L_c > effector_threshold_m (default 1 cm) / A_j >
//   changed    joint_threshold_rad (default 1 degree): above the jitter of a
//              puppet's sensors, below any deliberate movement.
//   motion     the track's keys from the first to the last, interpolated with
//              `interpolation` and sampled at the keys and in between: each
//              span is cut into max(min_steps_per_span, ceil(duration /
//              max_step_s)) equal steps (at most 1,000,000); lengths and
//              angles are sums of chords between the samples, which converge
//              from below: an arc of angle a cut into n chords comes out
//              short by about a^2 / (24 n^2) of its length (3e-6 for a
//              90-degree bend over 1 s at the defaults).
//              With from_rest, the SLERP from the skeleton's rest pose to the
//              first key comes first: for a one-key track that is the
//              original per-pose measure (the effort of posing the figure
//              from rest).
//
// The original evaluation scored single poses set from a rest pose in a GUI;
// for a track we score the motion between its keys. docs/kinematics/
// interpolation.md ("Pose complexity") has the same definition with examples.
//
// Ownership: the functions borrow their arguments and return values.
// Thread safety: pure functions; call from any thread.
#pragma once

#include <string>
#include <vector>

#include "core/animation/key_pose_track.h"
#include "core/animation/pose.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

struct ComplexityOptions {
  // The motion between keys.
  Interpolation interpolation = Interpolation::kSlerp;
  // An effector counts as moved when its path is longer than this (m, >= 0).
  double effector_threshold_m = 0.01;
  // A joint counts as changed when it turns through more than this (rad, >= 0;
  // default 1 degree).
  double joint_threshold_rad = 0.017453292519943295;
  // Sampling of the motion: the longest step (s, > 0) and the fewest steps
  // per span between two keys (>= 1).
  double max_step_s = 0.005;
  int min_steps_per_span = 32;
  // Start at the skeleton's rest pose: prepend the SLERP from Pose::Rest to
  // the first key.
  bool from_rest = false;
};

struct EffectorPath {
  std::string chain;    // Chain::name
  double path_m = 0.0;  // model-space path length of the effector, metres
  bool moved = false;   // path_m > effector_threshold_m
};

struct JointTurn {
  int joint = 0;           // Skeleton joint index
  std::string name;
  double angle_rad = 0.0;  // angle turned through along the motion, radians
  bool changed = false;    // angle_rad > joint_threshold_rad
};

struct PoseComplexity {
  double k = 0.0;      // T + R
  double t_m = 0.0;    // mean_effector_path_m * effectors_moved
  double r_rad = 0.0;  // mean_joint_angle_rad * joints_changed
  double mean_effector_path_m = 0.0;  // over all effectors
  double mean_joint_angle_rad = 0.0;  // over all movable joints
  int effectors = 0, effectors_moved = 0;
  int movable_joints = 0, joints_changed = 0;
  int samples = 0;  // poses sampled along the motion
  std::vector<EffectorPath> effector_paths;  // one per chain, skeleton order
  std::vector<JointTurn> joint_turns;        // one per movable joint, skeleton order
};

// The joints R counts (see above), in skeleton order.
std::vector<int> MovableJoints(const Skeleton& skeleton);

// K of the track's motion. Fails (kInvalidArgument) on an empty track or one
// that does not fit `skeleton`, and on options out of their domains.
Result<PoseComplexity> MeasureComplexity(const Skeleton& skeleton, const KeyPoseTrack& track,
                                         const ComplexityOptions& options = {});

// K of moving from pose `from` to pose `to` along the shortest arcs (SLERP;
// options.interpolation and from_rest are ignored): with from = the rest
// pose, the original per-pose measure. Fails (kInvalidArgument) when a pose
// does not fit `skeleton` or has a rotation that is not a unit quaternion.
Result<PoseComplexity> MeasurePoseChange(const Skeleton& skeleton, const Pose& from,
                                         const Pose& to, const ComplexityOptions& options = {});

}  // namespace pb
