pb_add_test(device_uri_test SOURCES device_uri_test.cc LIBS pb_devices)
pb_add_test(puppet_mapper_test SOURCES puppet_mapper_test.cc LIBS pb_devices)
pb_add_test(one_euro_filter_test SOURCES one_euro_filter_test.cc LIBS pb_devices)
pb_add_test(filtered_device_test SOURCES filtered_device_test.cc LIBS pb_devices)
