// protocols/evdev/evdev_device.h: what an evdev device is and sends, as
// plain values: its description (name, IDs, properties, supported codes,
// absolute-axis info) and its events.
//
// The same description comes from a recording's header (evemu_recording.h)
// or, on real hardware, from the kernel through libevdev, so everything
// above it (the multitouch frame assembler, the gestures) cannot tell a
// replay from a device. Codes are the kernel's (<linux/input-event-codes.h>).
//
// Thread safety: plain values.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pb {

// One absolute axis (struct input_absinfo; evemu's A: line).
struct EvdevAbsInfo {
  int32_t value = 0;       // the axis' value when the description was taken
  int32_t minimum = 0, maximum = 0;
  int32_t fuzz = 0, flat = 0;
  int32_t resolution = 0;  // units per mm (x/y), 0 when the device gives none

  friend bool operator==(const EvdevAbsInfo&, const EvdevAbsInfo&) = default;
};

struct EvdevDeviceInfo {
  std::string name;
  uint16_t bus = 0, vendor = 0, product = 0, version = 0;
  // The INPUT_PROP_* bitmask, byte 0 bit 0 = property 0 (evemu's P: lines).
  std::vector<uint8_t> properties;
  // Per event type: its code bitmask, byte 0 bit 0 = code 0 (evemu's B:
  // lines). Type 0 (EV_SYN) holds the supported types.
  std::map<uint16_t, std::vector<uint8_t>> codes;
  std::map<uint16_t, EvdevAbsInfo> abs;  // by ABS_* code

  bool HasProperty(unsigned property) const;
  bool HasCode(uint16_t type, uint16_t code) const;
  const EvdevAbsInfo* Abs(uint16_t code) const;

  friend bool operator==(const EvdevDeviceInfo&, const EvdevDeviceInfo&) = default;
};

// `info` with every bitmask (properties and each type's codes) cut after
// its last set bit, the types with no codes left out, and every type that
// has codes named in type 0 (the supported types). Only the lengths of the
// masks differ between sources (evemu writes whole kernel-sized masks,
// libinput record lists codes), and some real evemu files have codes of a
// type their B: 00 line leaves out (EV_MSC, EV_FF), which libinput record
// cannot express; so descriptions of one device from two sources compare
// equal after it. HasProperty() and HasCode() answer as before, except that
// HasCode(EV_SYN, type) is now true for such a type.
EvdevDeviceInfo CanonicalBitmasks(EvdevDeviceInfo info);

struct EvdevEvent {
  int64_t time_us = 0;  // since the stream's first event
  uint16_t type = 0, code = 0;
  int32_t value = 0;

  friend bool operator==(const EvdevEvent&, const EvdevEvent&) = default;
};

}  // namespace pb
