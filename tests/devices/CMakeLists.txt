pb_add_test(device_uri_test SOURCES device_uri_test.cc LIBS pb_devices)
pb_add_test(puppet_mapper_test SOURCES puppet_mapper_test.cc LIBS pb_devices)
