// simulators/open_device.h: any device URI -> an open InputDevice.
//
// The one place that knows every backend: real puppets (hid:, hidraw:,
// through devices/), recordings (replay:FILE or a bare path) and the
// virtual puppet (sim:virtual-puppet). It lives here, above devices/, since
// simulators depend on devices and not the other way round.
#pragma once

#include <memory>
#include <string>

#include "core/time.h"
#include "devices/input_device.h"
#include "simulators/hid_replay_device.h"

namespace pb {

Result<std::unique_ptr<InputDevice>> OpenDevice(const std::string& uri, Clock& clock,
                                                ReplayOptions replay = {});

}  // namespace pb
