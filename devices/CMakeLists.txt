# pb_devices: the device-abstraction layer (InputDevice, URIs, mapping) and
# the thin backends that touch the OS (hidapi).
add_library(pb_devices
  device_uri.cc
  puppet_mapper.cc
  one_euro_filter.cc
  filtered_device.cc
  calibration.cc
  calibration_session.cc
  calibrated_device.cc
  reconnecting_device.cc
  usb_hotplug.cc
  touch_gestures.cc
  pose_mixer.cc
  tuio_listener.cc
  evdev_touch_device.cc
)
target_link_libraries(pb_devices PUBLIC pb_protocols PRIVATE nlohmann_json::nlohmann_json
                                                         PkgConfig::LIBEVDEV)
if(PB_WITH_HIDAPI)
  target_sources(pb_devices PRIVATE hidapi_puppet_device.cc)
  target_link_libraries(pb_devices PRIVATE PkgConfig::HIDAPI)
  target_compile_definitions(pb_devices PUBLIC PB_WITH_HIDAPI=1)
endif()
if(PB_WITH_LIBUSB)
  target_link_libraries(pb_devices PRIVATE PkgConfig::LIBUSB)
  target_compile_definitions(pb_devices PRIVATE PB_WITH_LIBUSB=1)
endif()
pb_target_defaults(pb_devices)
