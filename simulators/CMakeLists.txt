# pb_simulators: what replaces the hardware (replays, the virtual puppet)
# and OpenDevice(), which knows every backend.
add_library(pb_simulators
  virtual_puppet.cc
  hid_replay_device.cc
  open_device.cc
  fault_injection.cc
)
target_link_libraries(pb_simulators PUBLIC pb_devices)
pb_target_defaults(pb_simulators)
