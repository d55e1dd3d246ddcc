// devices/evdev_touch_device.h: the evdev backend: a Linux touchscreen or
// touchpad (/dev/input/eventN) read through libevdev, as touch frames.
//
//   evdev:/dev/input/eventN   the device node (a bare /dev/input/... too)
//
// The thin part that touches the kernel is Open() and Poll(); everything
// above the read is shared with replays:
//   - the description: LibevdevFromInfo() and InfoFromLibevdev() move an
//     EvdevDeviceInfo in and out of a libevdev device. A real device's comes
//     from the kernel (libevdev_new_from_fd); a recording's header goes
//     through LibevdevFromInfo() and back (ThroughLibevdev()), so both are
//     read by the same capability code;
//   - the frames: the multitouch frame assembler
//     (protocols/evdev/mt_frame_assembler.h);
//   - the read loop: ReadEvdevEvents(), over an EvdevEventSource, which is
//     libevdev_next_event() on a real device and a script in tests.
// SYN_DROPPED: the kernel's buffer overflowed. libevdev then reports
// LIBEVDEV_READ_STATUS_SYNC, and the read loop drains its sync mode, which
// gives the difference between the state we last saw and the device's
// state now (a lift as tracking id -1, a new touch as a new id), ending with
// a SYN_REPORT: no ghost touch, no lost lift. That frame is `resynced`.
//
// Ownership: the caller owns the device; it owns its fd and libevdev
// handle. Thread safety: one thread calls Poll().
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"
#include "protocols/evdev/evdev_device.h"
#include "protocols/evdev/mt_frame_assembler.h"

struct libevdev;

namespace pb {

struct LibevdevDeleter {
  void operator()(libevdev* dev) const;
};
using UniqueLibevdev = std::unique_ptr<libevdev, LibevdevDeleter>;

// A libevdev device (no fd) with the description's name, IDs, properties,
// event types and codes, and absolute axes (an axis with absinfo but no
// code bit is taken as present). Codes beyond the kernel's maxima, which
// libevdev cannot hold, are left out.
Result<UniqueLibevdev> LibevdevFromInfo(const EvdevDeviceInfo& info);
// The description of a libevdev device, real or built.
EvdevDeviceInfo InfoFromLibevdev(const libevdev* dev);
// `info` as the backend sees it: through libevdev and back.
Result<EvdevDeviceInfo> ThroughLibevdev(const EvdevDeviceInfo& info);

bool IsEvdevUri(std::string_view uri);
// "evdev:/dev/input/event3" or "/dev/input/event3" -> the path.
Result<std::string> ParseEvdevUri(std::string_view uri);

// One libevdev_next_event() call: returns its status (0 success, 1 sync,
// -EAGAIN nothing more, another negative errno on failure) and the event.
struct RawInputEvent {
  int64_t time_us = 0;  // the kernel's timestamp
  uint16_t type = 0, code = 0;
  int32_t value = 0;
};
class EvdevEventSource {
 public:
  virtual ~EvdevEventSource() = default;
  // `sync`: read libevdev's sync queue (LIBEVDEV_READ_FLAG_SYNC) rather
  // than the normal one (LIBEVDEV_READ_FLAG_NORMAL).
  virtual int Next(bool sync, RawInputEvent* event) = 0;
};

struct EvdevReadStats {
  int64_t events = 0;
  int64_t resyncs = 0;       // SYN_DROPPED recoveries through sync mode
  int64_t sync_events = 0;   // events the sync mode gave
};

// Called with every event the assembler is fed, with its relative time:
// what `posebridge record` writes. The SYN_DROPPED itself is not passed on,
// the resync events are, so a recording replays to the same contacts.
using EvdevEventTap = std::function<void(const EvdevEvent&)>;

// Reads every event `source` has now, feeding `assembler` (and `tap`, when
// set), and appends the frames made. Times are made relative to `*first_us`
// (set on the first event). kIo on a read error, kDisconnected when the
// device went away.
Result<void> ReadEvdevEvents(EvdevEventSource& source, MtFrameAssembler& assembler,
                             std::optional<int64_t>* first_us, std::vector<TouchFrame>* frames,
                             EvdevReadStats* stats, const EvdevEventTap& tap = {});

// The device's touch state now, as the events that would set it up from
// nothing (each active slot's tracking id and values, the current slot, the
// touch buttons, a SYN_REPORT); none when no finger is down. Open() feeds
// them, so fingers already down when it opens are seen.
std::vector<EvdevEvent> TouchStateEvents(const libevdev* dev);

class EvdevTouchDevice {
 public:
  // Opens the node (read-only, non-blocking) and reads its description and
  // the fingers already down (the first Poll() gives them as a frame).
  // Event times come from CLOCK_MONOTONIC.
  // `grab`: take the device exclusively (EVIOCGRAB), so the desktop does
  // not also act on the fingers. Errors name the path and the reason
  // (missing, permission, not an evdev device, not multitouch).
  static Result<std::unique_ptr<EvdevTouchDevice>> Open(const std::string& path, bool grab);
  ~EvdevTouchDevice();
  EvdevTouchDevice(const EvdevTouchDevice&) = delete;
  EvdevTouchDevice& operator=(const EvdevTouchDevice&) = delete;

  const std::string& path() const { return path_; }
  const EvdevDeviceInfo& info() const { return info_; }
  const MtFrameAssembler& assembler() const { return assembler_; }
  const EvdevReadStats& stats() const { return stats_; }

  // Waits up to `timeout` for input, then reads all of it.
  Result<std::vector<TouchFrame>> Poll(std::chrono::milliseconds timeout);

  // Every event read from now on (see EvdevEventTap), after the events of
  // the state at Open() (TouchStateEvents), so a recording starts with the
  // fingers that were already down.
  void SetEventTap(EvdevEventTap tap) {
    tap_ = std::move(tap);
    if (tap_) {
      for (const EvdevEvent& e : initial_) tap_(e);
    }
  }

 private:
  EvdevTouchDevice(std::string path, int fd, UniqueLibevdev dev, EvdevDeviceInfo info);

  std::string path_;
  int fd_ = -1;
  UniqueLibevdev dev_;
  EvdevDeviceInfo info_;
  MtFrameAssembler assembler_;
  std::optional<int64_t> first_us_;
  EvdevReadStats stats_;
  EvdevEventTap tap_;
  std::vector<TouchFrame> pending_;  // the fingers down at Open(), as a frame
  std::vector<EvdevEvent> initial_;  // and as events
};

// The event nodes under `dir` (normally /dev/input) that are multitouch
// devices, for `posebridge devices`.
struct EvdevListing {
  std::string uri;   // evdev:/dev/input/eventN
  std::string name;
  bool direct = false;  // a touchscreen (INPUT_PROP_DIRECT), else a touchpad
};
struct EvdevScan {
  std::vector<EvdevListing> devices;
  std::vector<std::string> unreadable;  // "path: reason", e.g. permission
};
Result<EvdevScan> ListEvdevTouchDevices(const std::string& dir = "/dev/input");

}  // namespace pb
