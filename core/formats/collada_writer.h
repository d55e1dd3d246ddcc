// core/formats/collada_writer.h: a key-pose track out to COLLADA 1.4.1 or 1.5.
//
// Writes the skeleton as a JOINT node hierarchy in <library_visual_scenes>
// and its animation in <library_animations>, in one of two forms
// (ColladaExportOptions::transform_form):
//
// kMatrix (default): each node's <matrix sid="transform"> is the joint's
// rest local transform, and one <animation> per joint has a channel that
// targets "<joint id>/transform" with sampled float4x4 matrices.
//
// kDecomposedRotations: the joint stack that Maya's COLLADA exporter
// (ColladaMaya / FCollada) writes and reads, with rotate order xyz. Each
// node holds, in this document order,
//   <translate sid="translate">                  the rest translation (m)
//   <rotate sid="jointOrientZ">0 0 1 a</rotate>  the rest rotation,
//   <rotate sid="jointOrientY">0 1 0 b</rotate>  Rz(a) Ry(b) Rx(c)
//   <rotate sid="jointOrientX">1 0 0 c</rotate>
//   <rotate sid="rotateZ">0 0 1 0</rotate>       the animated rotation
//   <rotate sid="rotateY">0 1 0 0</rotate>       relative to the rest,
//   <rotate sid="rotateX">1 0 0 0</rotate>       0 at rest
// so local = T * JOz * JOy * JOx * Rz * Ry * Rx. Every joint gets three
// channels "<joint id>/rotateZ.ANGLE", ".../rotateY.ANGLE",
// ".../rotateX.ANGLE" (one float, degrees, per sample) that decompose
// rest^-1 * local rotation; joint 0 (the root, whose translation the pose
// moves) also gets "<joint id>/translate" (float3: X Y Z, metres) when its
// translation differs from the rest at some sample. The angles are
// continuous from sample to sample (core/math/euler.h): no 360-degree jumps,
// so they pass +-180 degrees when a joint keeps turning, and through gimbal
// lock (rotateY = +-90 degrees) they take the solution nearest the previous
// sample. The first sample is the solution nearest 0 (the rest).
//
// Both forms: one <animation> per channel with its own TIME, output and
// INTERPOLATION sources, every key LINEAR, every <param> named (Blender
// skips unnamed ones). The samples come from KeyPoseTrack::Sample at the
// integer frames k/fps that cover [start_s, end_s], so the file holds
// exactly what posebridge plays back at those frames; no second
// interpolator lives here. Between samples the importer interpolates: a
// matrix or three angles, which differ slightly from posebridge's SLERP.
//
// The document validates against the official COLLADA 1.4.1 schema in both
// forms. Measured read-backs at every sample (tests/core/formats/): our own
// readers give joint positions within 1e-9 m of posebridge FK in both
// forms, assimp 5.2.5 within 1e-4 m in both (it computes in float). Blender
// 3.4 reads the matrix form within 1e-4 m, but the decomposed form only
// where the root stays at rest and the rest rotations are identities: its
// importer puts the translate and rotate channels straight onto the pose
// bone's location and Euler angles, relative to the bone's rest
// (docs/formats/collada-export.md). Units are metres, Y up.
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
#include <string_view>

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

// How joint transforms and their animation are written (see the header).
enum class ColladaTransformForm {
  kMatrix,               // <matrix sid="transform">, "<id>/transform"
  kDecomposedRotations,  // Maya: translate, jointOrientZ/Y/X, rotateZ/Y/X
};

// "1.4.1" or "1.5" (the CLI's --collada-version names), and the inverse;
// kInvalidArgument naming the valid names for anything else.
std::string_view ColladaVersionName(ColladaVersion version);
Result<ColladaVersion> ParseColladaVersion(std::string_view name);

// "matrix" or "maya" (the CLI's --collada-form names).
std::string_view ColladaTransformFormName(ColladaTransformForm form);
// The inverse; kInvalidArgument naming the valid names for anything else.
Result<ColladaTransformForm> ParseColladaTransformForm(std::string_view name);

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
  // kMatrix keeps the output byte for byte what it was before this option.
  ColladaTransformForm transform_form = ColladaTransformForm::kMatrix;
};

// At most this many matrices (samples x joints) per document; beyond it the
// export fails rather than allocating gigabytes.
inline constexpr double kMaxColladaMatrices = 10'000'000.0;

// The COLLADA document as text. Fails with kInvalidArgument when the track
// is empty or does not fit `skeleton`, fps is not finite or <= 0, start_s or
// end_s is not finite, end_s < start_s, transform_form is not one of the
// enumerators, or the export would exceed kMaxColladaMatrices (samples x
// joints, in either form).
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
