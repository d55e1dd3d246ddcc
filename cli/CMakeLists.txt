# pb_cli: the posebridge subcommands as a library (tests call Run()
# in-process), and the `posebridge` executable.
add_library(pb_cli
  args.cc
  common.cc
  cli.cc
  cmd_stream.cc
  cmd_annotation.cc
)
target_link_libraries(pb_cli PUBLIC pb_simulators nlohmann_json::nlohmann_json)
pb_target_defaults(pb_cli)

add_executable(posebridge main.cc)
target_link_libraries(posebridge PRIVATE pb_cli)
pb_target_defaults(posebridge)
