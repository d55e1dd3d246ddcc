# pb_gui: the pose studio's renderer, and headless rendering through OSMesa
# (`posebridge render`). Built when OSMesa and libpng are found
# (PB_WITH_OSMESA); the GL entry points come from the context, so nothing
# links libGL.
add_library(pb_gui
  image.cc
  gl_functions.cc
  osmesa_context.cc
  skeleton_renderer.cc
)
target_link_libraries(pb_gui PUBLIC pb_core PRIVATE PkgConfig::OSMESA PNG::PNG)
target_include_directories(pb_gui PUBLIC ${OSMESA_INCLUDE_DIRS})
pb_target_defaults(pb_gui)

