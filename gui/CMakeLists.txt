# pb_gui: the pose studio's renderer, and headless rendering through OSMesa
# (`posebridge render`). Built when OSMesa and libpng are found
# (PB_WITH_OSMESA); the GL entry points come from the context, so nothing
# links libGL.
add_library(pb_gui
  image.cc
  gl_functions.cc
  osmesa_context.cc
  skeleton_renderer.cc
  figure_meshes.cc
)
target_link_libraries(pb_gui PUBLIC pb_core PRIVATE PkgConfig::OSMESA PNG::PNG)
target_include_directories(pb_gui PUBLIC ${OSMESA_INCLUDE_DIRS})
pb_target_defaults(pb_gui)

# The pose studio (posebridge-studio): GLFW and Dear ImGui (Debian's
# libglfw3-dev and libimgui-dev). Debian ships ImGui's GLFW and OpenGL 3
# backends as sources only; they are built here as they come, with their
# own warnings (third-party code, not held to ours).
# The studio's model and its live puppet (any device URI, through
# simulators/open_device.h) need no window: they are tested without one.
target_sources(pb_gui PRIVATE studio_model.cc live_puppet.cc)
target_link_libraries(pb_gui PUBLIC pb_simulators)
pkg_check_modules(GLFW IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI IMPORTED_TARGET imgui)
set(PB_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends CACHE PATH
    "Dear ImGui's backend sources (Debian: libimgui-dev)")
find_path(PB_IMGUI_BACKEND_HEADERS imgui_impl_glfw.h PATH_SUFFIXES imgui/backends)
if(GLFW_FOUND AND IMGUI_FOUND AND PB_IMGUI_BACKEND_HEADERS AND
   EXISTS ${PB_IMGUI_BACKENDS}/imgui_impl_glfw.cpp)
  add_library(pb_imgui_backends STATIC
    ${PB_IMGUI_BACKENDS}/imgui_impl_glfw.cpp
    ${PB_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp)
  target_link_libraries(pb_imgui_backends PUBLIC PkgConfig::IMGUI PkgConfig::GLFW)
  # Not the backend's own GL loader, which writes past its table in ImGui
  # 1.86, nor the gl* symbols of the link line (libOSMesa's among them):
  # the window context's entry points (gui/imgui_gl.h, gui/imgui_gl.cc).
  target_compile_definitions(pb_imgui_backends PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM
                                                       PB_IMGUI_GL_REDIRECT)
  target_compile_options(pb_imgui_backends PRIVATE
    -include ${CMAKE_CURRENT_SOURCE_DIR}/imgui_gl.h)
  target_include_directories(pb_imgui_backends PUBLIC ${PB_IMGUI_BACKEND_HEADERS})
  target_compile_options(pb_imgui_backends PRIVATE -w)
  add_executable(posebridge-studio studio_main.cc glfw_window.cc imgui_gl.cc)
  target_link_libraries(posebridge-studio PRIVATE pb_gui pb_cli pb_imgui_backends)
  pb_target_defaults(posebridge-studio)
  set(PB_HAVE_STUDIO ON PARENT_SCOPE)
else()
  message(STATUS "GLFW or Dear ImGui not found: posebridge-studio is not built "
                 "(install libglfw3-dev libimgui-dev)")
  set(PB_HAVE_STUDIO OFF PARENT_SCOPE)
endif()
