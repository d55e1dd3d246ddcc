# pb_protocols: bytes or text <-> typed values. Depends on core only; no OS calls.
add_library(pb_protocols
  hid/hid_recording.cc
)
target_link_libraries(pb_protocols PUBLIC pb_core)
pb_target_defaults(pb_protocols)
