// core/formats/bvh_writer.h: a key-pose track out to Biovision BVH.
//
// BVH is the motion format Blender, MotionBuilder and most motion tools
// read. The file holds the skeleton (HIERARCHY) and one line of channel
// values per frame (MOTION), sampled from KeyPoseTrack::Sample at the
// integer frames k/fps that cover [start_s, end_s], so it holds exactly what
// posebridge plays back; no second interpolator lives here. See
// docs/formats/bvh-export.md.
//
// Conventions of the file (the same right-handed, Y-up model space as
// posebridge; no axis change):
//   - lengths in metres by default (BvhLengthUnit::kCentimetre scales every
//     OFFSET and position by 100);
//   - each JOINT's OFFSET is its rest translation relative to its parent;
//     every ROOT's OFFSET is 0 0 0 and its six channels
//       Xposition Yposition Zposition Zrotation Xrotation Yrotation
//     hold its model-space position each frame (the pose's root translation
//     for joint 0, the rest translation for further roots), so readers that
//     add the root OFFSET and readers that replace it agree;
//   - every other joint has three channels, Zrotation Xrotation Yrotation, in
//     degrees: the joint's full local rotation (Pose::local_rotations, which
//     replaces the rest rotation) is R = Rz(z) * Rx(x) * Ry(y), applied to
//     column vectors, so a joint's transform is T(OFFSET) * R and model
//     positions come out as posebridge FK gives them. The zero frame (all
//     channels 0) is therefore the skeleton with identity rotations, which is
//     its rest pose only when its rest rotations are identities (the default
//     humanoid's are);
//   - of the equivalent angle triples each frame takes the one nearest the
//     previous frame, so importers that interpolate between frames do not
//     spin a joint the long way round;
//   - leaf joints end in an End Site: the effector offset of a chain that
//     ends there, else a quarter of the joint's own OFFSET (0 0.05 0 m when
//     that is zero). It only shapes the last bone in viewers.
// Joint names become single tokens: whitespace, '{' and '}' turn into '_', a
// numeric suffix keeps them unique; names of the default humanoid are kept.
// Frame 0 of the file is media time floor(start_s * fps) / fps; BVH has no
// time offset, so a reader that needs media time adds it.
//
// Ownership: the functions borrow their arguments and keep nothing.
// Thread safety: pure functions; call from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "core/animation/key_pose_track.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

enum class BvhLengthUnit {
  kMetre,       // 1 BVH unit = 1 m (Blender's default import scale)
  kCentimetre,  // 1 BVH unit = 1 cm (MotionBuilder and many mocap files)
};

struct BvhExportOptions {
  // Sampling rate (frames per second, finite, > 0); Frame Time is 1 / fps.
  // Samples lie at the integer frames k/fps from floor(start_s * fps) to
  // ceil(end_s * fps).
  double fps = 25.0;
  // The exported time range; default: the first and the last key time.
  std::optional<double> start_s, end_s;
  Interpolation interpolation = Interpolation::kSlerp;
  BvhLengthUnit length_unit = BvhLengthUnit::kMetre;
};

// The frames a BVH export holds: file frame i is media time
// (first_frame + i) / fps.
struct BvhFrameRange {
  int64_t first_frame = 0;
  size_t num_frames = 0;
};

// The frame range WriteBvhAnimation samples for `keys` and `options`. Fails
// with kInvalidArgument on an empty track, fps not finite or <= 0, start_s or
// end_s not finite, or end_s < start_s.
Result<BvhFrameRange> BvhFrames(const KeyPoseTrack& keys,
                                const BvhExportOptions& options);

// At most this many channel values (frames x channels) per file; beyond it
// the export fails rather than writing gigabytes.
inline constexpr double kMaxBvhValues = 20'000'000.0;

// The BVH text. Fails with kInvalidArgument when the track is empty or does
// not fit `skeleton`, fps is not finite or <= 0, start_s or end_s is not
// finite, end_s < start_s, or the export would exceed kMaxBvhValues.
Result<std::string> WriteBvhAnimation(const Skeleton& skeleton,
                                      const KeyPoseTrack& keys,
                                      const BvhExportOptions& options);

// WriteBvhAnimation, then pb::WriteFileAtomic(path, ...): an existing file is
// replaced only when everything succeeded.
Result<void> SaveBvhAnimation(const std::string& path,
                              const Skeleton& skeleton,
                              const KeyPoseTrack& keys,
                              const BvhExportOptions& options);

}  // namespace pb
