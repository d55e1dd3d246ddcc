// core/formats/internal/collada_kinematics.h: the skeleton of COLLADA 1.5
// kinematics models (<library_kinematics_models>, <library_joints>,
// <library_articulated_systems>), for collada_reader.cc. Private to
// core/formats; the behaviour is documented in core/formats/collada_reader.h.
//
// Thread safety: pure functions.
#pragma once

#include <string>
#include <string_view>
#include <unordered_map>

#include <pugixml.hpp>

#include "core/formats/collada_reader.h"
#include "core/formats/internal/collada_common.h"
#include "core/result.h"

namespace pb::collada_internal {

// True when the document has a <kinematics_model>.
bool HasKinematicsModel(pugi::xml_node root);

// Reads the kinematics models of the document whose root element is `root`
// into out->joints, out->skeleton (joints, limits, chains), out->roots,
// out->kinematic_axes and out->notes. out's header fields (unit_m,
// document_to_model) must be set already. `ids` is IndexIds(root).
Result<void> ReadKinematicsSkeleton(
    pugi::xml_node root, const IdIndex& ids,
    const std::string& file, std::string_view utf8, const ColladaReadOptions& options,
    ColladaSkeleton* out);

}  // namespace pb::collada_internal
