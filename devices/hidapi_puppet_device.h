// devices/hidapi_puppet_device.h: a real puppet over hidapi (hidraw backend).
//
// A thin layer: it opens the device, fetches the report descriptor (from
// sysfs, as hidapi 0.13 in Debian 12 has no hid_get_report_descriptor) and
// the joint directory (GET_FEATURE 0x20), then feeds every input report to
// the same PuppetDecoder that replays use, or, for a DIY board opened with
// a mapping file, to its MappedHidDecoder. Frame times are host times from
// the injected clock, taken when hid_read_timeout returns.
//
// UNTESTED ON HARDWARE in CI: the build machines have no USB bus. Everything
// above the hid_read call is covered by the replay tests.
//
// Thread safety: one thread per device.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/time.h"
#include "devices/device_uri.h"
#include "devices/input_device.h"
#include "protocols/mapping/mapping_file.h"

namespace pb {

// Opens `uri` (hid:VID:PID[:SERIAL] or hidraw:PATH). With `mapping`
// (borrowed for the call), the device is decoded through it instead of the
// puppet profile; a hid: device must match its [device] keys.
Result<std::unique_ptr<InputDevice>> OpenHidapiPuppet(const DeviceUri& uri,
                                                      const std::string& text,
                                                      Clock& clock,
                                                      const DeviceMapping* mapping = nullptr);

struct HidDeviceListing {
  std::string uri;     // hid:VID:PID:SERIAL
  std::string path;    // /dev/hidrawN
  std::string name;
  std::string serial;
  uint16_t vendor_id = 0, product_id = 0;
  bool is_puppet = false;  // its descriptor has the puppet collection
};

// Every HID device hidapi sees, marked when it speaks the puppet profile.
Result<std::vector<HidDeviceListing>> ListHidDevices();

}  // namespace pb
