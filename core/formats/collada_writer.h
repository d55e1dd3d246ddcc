// core/formats/collada_writer.h: a key-pose track out to COLLADA 1.4.1.
//
// Writes the skeleton as a JOINT node hierarchy in <library_visual_scenes>
// (each node's <matrix sid="transform"> is the joint's rest local transform)
// and one <animation> per joint whose channel targets "<joint id>/transform"
// with sampled float4x4 matrices and LINEAR interpolation. The samples come
// from KeyPoseTrack::Sample at the integer frames k/fps that cover
// [start_s, end_s], so the file holds exactly what posebridge plays back; no
// second interpolator lives here.
//
// The document validates against the official COLLADA 1.4.1 schema and is
// the form that Blender 3.4's importer reads back exactly (bone heads within
// 1e-4 m of posebridge FK at every frame; see
// tests/core/formats/blender_roundtrip_test.cc). Units are metres, Y up.
//
// COLLADA 1.5 (ColladaVersion::k150): the same visual scene and animation
// in the 1.5 namespace, plus the skeleton as a kinematics model that
// ReadColladaSkeleton() reads back into the same chains and limits. Every
// joint below a root is a <link> hung from its parent's by an
// <attachment_full> at the joint's rest transform; its <joint> in
// <library_joints> is a <revolute> about the hinge axis with the limits in
// degrees for a hinge, and three <revolute>s (twist, swing a, swing b, with
// the swing-twist ranges) for a ball or (unlimited, x y z) for a free
// joint. Because three Euler-like axes only approximate a swing-twist
// ellipse, such joints also carry the exact limit in an
// <extra><technique profile="posebridge">, which posebridge reads and other
// tools ignore. Each chain is an <articulated_system> whose <frame_origin>
// is the link above the chain's root and whose <frame_tip> is the tip's
// link translated by the end-effector offset. A chain that starts at a
// root joint has no link above it and fails the export (kInvalidArgument);
// a root joint's own limit is not written (a root link has no joint). The
// document validates against the official COLLADA 1.5 schema.
//
// Joint names that are not XML NCNames are rewritten ('_' for each bad
// character, a numeric suffix when that collides) in the id, sid and name
// attributes; names of the default humanoid are kept as they are.
//
// Ownership: the functions borrow their arguments and keep nothing.
// Thread safety: pure functions; call from any thread.
#pragma once

#include <optional>
#include <string>

#include "core/animation/key_pose_track.h"
#include "core/result.h"
#include "core/skeleton/skeleton.h"

namespace pb {

enum class ColladaVersion {
  // COLLADA 1.4.1: what Blender, Maya and assimp read (default).
  k141,
  // COLLADA 1.5.0 with the skeleton's chains and joint limits as a
  // kinematics model (see the header comment).
  k150,
};

struct ColladaExportOptions {
  // Sampling rate (frames per second, finite, > 0). Samples lie at the
  // integer frames k/fps from floor(start_s * fps) to ceil(end_s * fps).
  double fps = 25.0;
  // The exported time range; default: the first and the last key time.
  std::optional<double> start_s, end_s;
  Interpolation interpolation = Interpolation::kSlerp;
  ColladaVersion version = ColladaVersion::k141;
  // Free text for <asset><contributor><comments> (e.g. the ANVIL file and
  // track the animation came from). Left out when empty.
  std::string source_comment;
};

// At most this many matrices (samples x joints) per document; beyond it the
// export fails rather than allocating gigabytes.
inline constexpr double kMaxColladaMatrices = 10'000'000.0;

// The COLLADA document as text. Fails with kInvalidArgument when the track
// is empty or does not fit `skeleton`, fps is not finite or <= 0, start_s or
// end_s is not finite, end_s < start_s, or the export would exceed
// kMaxColladaMatrices.
Result<std::string> WriteColladaAnimation(const Skeleton& skeleton,
                                          const KeyPoseTrack& keys,
                                          const ColladaExportOptions& options);

// WriteColladaAnimation, then pb::WriteFileAtomic(path, ...): an existing
// file is replaced only when everything succeeded.
Result<void> SaveColladaAnimation(const std::string& path,
                                  const Skeleton& skeleton,
                                  const KeyPoseTrack& keys,
                                  const ColladaExportOptions& options);

}  // namespace pb
