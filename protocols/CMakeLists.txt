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
  evdev/mt_frame_assembler.cc
  tuio/osc_packet.cc
  tuio/tuio_decoder.cc
)
target_link_libraries(pb_protocols PUBLIC pb_core PRIVATE PkgConfig::LIBLO)
pb_target_defaults(pb_protocols)
