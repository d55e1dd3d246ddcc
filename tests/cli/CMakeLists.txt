pb_add_test(cli_test SOURCES cli_test.cc LIBS pb_cli)
add_dependencies(cli_test posebridge)
pb_add_test(cli_blender_test SOURCES cli_blender_test.cc LIBS pb_cli LABELS blender)
