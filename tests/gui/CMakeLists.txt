pb_add_test(image_test SOURCES image_test.cc LIBS pb_gui)
pb_add_test(skeleton_renderer_test SOURCES skeleton_renderer_test.cc LIBS pb_gui LABELS render)
