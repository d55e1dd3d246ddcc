#include "simulators/open_device.h"

#include "devices/device_uri.h"
#include "protocols/hid/hid_recording.h"
#include "simulators/virtual_puppet.h"
#ifdef PB_WITH_HIDAPI
#include "devices/hidapi_puppet_device.h"
#endif

namespace pb {

Result<std::unique_ptr<InputDevice>> OpenDevice(const std::string& uri, Clock& clock,
                                                ReplayOptions replay) {
  auto parsed = ParseDeviceUri(uri);
  if (!parsed) return Fail(parsed.error());
  switch (parsed->scheme) {
    case DeviceUri::Scheme::kReplay: {
      auto rec = LoadHidRecording(parsed->path);
      if (!rec) return Fail(rec.error());
      auto dev = HidReplayDevice::Create(std::move(*rec), uri, clock, replay);
      if (!dev) return Fail(dev.error().InFile(parsed->path));
      return std::unique_ptr<InputDevice>(std::move(*dev));
    }
    case DeviceUri::Scheme::kSim: {
      auto rec = RecordVirtualPuppet(DefaultPuppetSpec(), WaveScript());
      if (!rec) return Fail(rec.error());
      auto dev = HidReplayDevice::Create(std::move(*rec), uri, clock, replay);
      if (!dev) return Fail(dev.error());
      return std::unique_ptr<InputDevice>(std::move(*dev));
    }
    case DeviceUri::Scheme::kHid:
    case DeviceUri::Scheme::kHidraw:
#ifdef PB_WITH_HIDAPI
      return OpenHidapiPuppet(*parsed, uri, clock);
#else
      return Fail(ErrorCode::kUnsupported,
                  uri + ": this build has no hidapi backend (configure with "
                        "libhidapi-dev installed and -DPB_WITH_HIDAPI=ON)");
#endif
  }
  return Fail(ErrorCode::kInvalidArgument, "unknown device URI " + uri);
}

}  // namespace pb
