#include "devices/device_uri.h"

#include <charconv>

namespace pb {
namespace {

bool ParseHex16(std::string_view s, uint16_t* out) {
  if (s.empty() || s.size() > 4) return false;
  unsigned v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (ec != std::errc() || p != s.data() + s.size()) return false;
  *out = static_cast<uint16_t>(v);
  return true;
}

}  // namespace

Result<DeviceUri> ParseDeviceUri(std::string_view uri) {
  auto bad = [&](const std::string& why) {
    return Fail(ErrorCode::kInvalidArgument,
                "bad device URI '" + std::string(uri) + "': " + why);
  };
  DeviceUri u;
  const auto colon = uri.find(':');
  const std::string_view scheme = colon == std::string_view::npos ? "" : uri.substr(0, colon);
  const std::string_view rest = colon == std::string_view::npos ? uri : uri.substr(colon + 1);
  if (scheme == "hid") {
    u.scheme = DeviceUri::Scheme::kHid;
    const auto c1 = rest.find(':');
    if (c1 == std::string_view::npos) return bad("expected hid:VID:PID[:SERIAL]");
    const auto c2 = rest.find(':', c1 + 1);
    const std::string_view vid = rest.substr(0, c1);
    const std::string_view pid =
        rest.substr(c1 + 1, c2 == std::string_view::npos ? std::string_view::npos : c2 - c1 - 1);
    if (!ParseHex16(vid, &u.vendor_id) || !ParseHex16(pid, &u.product_id)) {
      return bad("VID and PID are 1 to 4 hex digits, e.g. hid:1209:0001");
    }
    if (c2 != std::string_view::npos) u.serial = std::string(rest.substr(c2 + 1));
    return u;
  }
  if (scheme == "hidraw") {
    u.scheme = DeviceUri::Scheme::kHidraw;
    if (rest.empty()) return bad("expected hidraw:/dev/hidrawN");
    u.path = std::string(rest);
    return u;
  }
  if (scheme == "sim") {
    u.scheme = DeviceUri::Scheme::kSim;
    if (rest != "virtual-puppet" && rest != "calibration-puppet") {
      return bad("the simulators are sim:virtual-puppet and sim:calibration-puppet");
    }
    u.path = std::string(rest);
    return u;
  }
  if (scheme == "replay") {
    if (rest.empty()) return bad("expected replay:FILE");
    u.path = std::string(rest);
    return u;
  }
  if (scheme == "evdev" || scheme == "tuio") {
    return Fail(ErrorCode::kUnsupported,
                "device URI '" + std::string(uri) + "': " + std::string(scheme) +
                    " devices are touch input: they replay as touch frames and gestures "
                    "('posebridge replay URI --gestures'); puppet commands do not take them yet");
  }
  if (!scheme.empty() && scheme.size() > 1) {  // "C:" style drive letters aside
    return bad("unknown scheme '" + std::string(scheme) +
               "' (hid:, hidraw:, replay:, sim:)");
  }
  u.path = std::string(uri);
  return u;
}

}  // namespace pb
