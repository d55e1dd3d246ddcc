# pb_protocols: bytes or text <-> typed values. Depends on core only; no OS calls.
add_library(pb_protocols
  hid/report_descriptor.cc
  hid/hid_recording.cc
  puppet/puppet_profile.cc
  puppet/puppet_decoder.cc
  mapping/mapping_file.cc
  mapping/mapped_hid_decoder.cc
  mapping/hid_frame_decoder.cc
  evdev/evdev_device.cc
  evdev/evemu_recording.cc
  evdev/libinput_recording.cc
  evdev/mt_frame_assembler.cc
  tuio/osc_packet.cc
  tuio/tuio_decoder.cc
)
target_link_libraries(pb_protocols PUBLIC pb_core PRIVATE PkgConfig::LIBLO)
# yaml-cpp stays an implementation detail of the libinput-record reader: no
# public header includes it. Its target is yaml-cpp::yaml-cpp from 0.8 on,
# plain yaml-cpp in Debian 12's 0.7; either is an imported target, so its
# headers are system headers and our warning flags do not reach them.
if(TARGET yaml-cpp::yaml-cpp)
  target_link_libraries(pb_protocols PRIVATE yaml-cpp::yaml-cpp)
else()
  target_link_libraries(pb_protocols PRIVATE yaml-cpp)
endif()
pb_target_defaults(pb_protocols)
