# pb_core: maths, skeletons, kinematics, animation and file formats.
# Standard library, Eigen, pugixml, fast_float and tl::expected only: no OS, devices or GL.
add_library(pb_core
  result.cc
  io/file.cc
  math/quat.cc math/euler.cc
  skeleton/skeleton.cc
  skeleton/default_humanoid.cc
  skeleton/skeleton_scaling.cc
  kinematics/forward_kinematics.cc
  kinematics/joint_limits.cc
  kinematics/ik_analytic_arm.cc kinematics/pose_handles.cc
  kinematics/ik_solver.cc kinematics/ik_ccd.cc kinematics/ik_fabrik.cc kinematics/ik_dls.cc
  kinematics/internal/ik_common.cc
  animation/key_pose_track.cc
  animation/interpolation.cc
  animation/pose_complexity.cc
  formats/collada_writer.cc
  formats/collada_document.cc
  formats/collada_reader.cc formats/internal/collada_common.cc
  formats/internal/collada_kinematics.cc
  formats/collada_animation.cc
  formats/collada_geometry.cc
  formats/anvil_spec.cc formats/anvil_annotation.cc formats/internal/anvil_xml.cc
  formats/eaf_writer.cc formats/eaf_reader.cc formats/eaf_import.cc formats/bvh_writer.cc
  view/camera.cc
)
target_include_directories(pb_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pb_core PUBLIC Eigen3::Eigen tl::expected PRIVATE pugixml::pugixml
                      FastFloat::fast_float nlohmann_json::nlohmann_json)
pb_target_defaults(pb_core)
