# pb_cli: the posebridge subcommands as a library (tests call Run()
# in-process), and the `posebridge` executable.
add_library(pb_cli
  args.cc
  common.cc
  cli.cc
  cmd_stream.cc
  cmd_annotation.cc
  cmd_import.cc
  cmd_complexity.cc
  cmd_ik.cc
  cmd_touch.cc
  cmd_render.cc
)
target_link_libraries(pb_cli PUBLIC pb_simulators nlohmann_json::nlohmann_json)
# .zae (zipped COLLADA) skeletons: libzip, found with pkg-config. Without it
# LoadSkeleton says .zae is not supported in this build.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBZIP QUIET IMPORTED_TARGET libzip)
endif()
if(LIBZIP_FOUND)
  target_link_libraries(pb_cli PRIVATE PkgConfig::LIBZIP)
  target_compile_definitions(pb_cli PRIVATE PB_HAVE_LIBZIP)
else()
  message(STATUS "libzip not found: posebridge will not read .zae archives")
endif()
# `render` needs the OSMesa renderer (gui/); without it the command says so.
if(PB_WITH_OSMESA)
  target_link_libraries(pb_cli PRIVATE pb_gui)
  target_compile_definitions(pb_cli PRIVATE PB_HAVE_RENDER)
endif()
pb_target_defaults(pb_cli)

add_executable(posebridge main.cc)
target_link_libraries(posebridge PRIVATE pb_cli)
pb_target_defaults(posebridge)
