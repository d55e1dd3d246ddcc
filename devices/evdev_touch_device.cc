#include "devices/evdev_touch_device.h"

#include <dirent.h>
#include <fcntl.h>
#include <libevdev/libevdev.h>
#include <linux/input.h>
#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace pb {
namespace {

constexpr std::string_view kScheme = "evdev:";
// As many slots as the frame assembler keeps.
constexpr int kMaxSlots = 256;

std::string Errno(int err) { return std::strerror(err); }

uint16_t MaxCode(uint16_t type) {
  const int max = libevdev_event_type_get_max(type);
  return max < 0 ? 0 : static_cast<uint16_t>(max);
}

void SetBit(std::vector<uint8_t>* bits, unsigned bit) {
  if (bits->size() <= bit / 8) bits->resize(bit / 8 + 1, 0);
  (*bits)[bit / 8] = static_cast<uint8_t>((*bits)[bit / 8] | (1u << (bit % 8)));
}

// libevdev_next_event() on a real device.
class LibevdevSource final : public EvdevEventSource {
 public:
  explicit LibevdevSource(libevdev* dev) : dev_(dev) {}
  int Next(bool sync, RawInputEvent* out) override {
    input_event ev{};
    const int rc = libevdev_next_event(
        dev_, sync ? LIBEVDEV_READ_FLAG_SYNC : LIBEVDEV_READ_FLAG_NORMAL, &ev);
    if (rc >= 0) {
      out->time_us = int64_t{ev.input_event_sec} * 1000000 + int64_t{ev.input_event_usec};
      out->type = ev.type;
      out->code = ev.code;
      out->value = ev.value;
    }
    return rc;
  }

 private:
  libevdev* dev_;
};

}  // namespace

void LibevdevDeleter::operator()(libevdev* dev) const { libevdev_free(dev); }

Result<UniqueLibevdev> LibevdevFromInfo(const EvdevDeviceInfo& info) {
  UniqueLibevdev dev(libevdev_new());
  if (!dev) return Fail(ErrorCode::kIo, "libevdev_new failed (out of memory)");
  libevdev_set_name(dev.get(), info.name.c_str());
  libevdev_set_id_bustype(dev.get(), info.bus);
  libevdev_set_id_vendor(dev.get(), info.vendor);
  libevdev_set_id_product(dev.get(), info.product);
  libevdev_set_id_version(dev.get(), info.version);
  for (unsigned p = 0; p <= INPUT_PROP_MAX; ++p) {
    if (info.HasProperty(p)) libevdev_enable_property(dev.get(), p);
  }
  for (uint16_t type = 1; type <= EV_MAX; ++type) {
    // A type is there when the type bitmask says so, or when it has codes
    // (some recordings leave the type bitmask out).
    const auto bits = info.codes.find(type);
    const bool has_codes =
        bits != info.codes.end() &&
        std::any_of(bits->second.begin(), bits->second.end(), [](uint8_t b) { return b != 0; });
    if (!info.HasCode(EV_SYN, type) && !has_codes && !(type == EV_ABS && !info.abs.empty())) {
      continue;
    }
    if (libevdev_enable_event_type(dev.get(), type) != 0) {
      return Fail(ErrorCode::kInvalidArgument,
                  "libevdev refused event type " + std::to_string(type));
    }
    if (type == EV_REP) continue;  // autorepeat values are not in recordings
    for (uint16_t code = 0; code <= MaxCode(type); ++code) {
      // An axis with absinfo (evemu's A: line) is there even when its bit
      // is missing, as the frame assembler has always taken it.
      if (!info.HasCode(type, code) && !(type == EV_ABS && info.Abs(code))) continue;
      input_absinfo abs{};
      const void* data = nullptr;
      if (type == EV_ABS && code == ABS_MT_SLOT) {
        // libevdev allocates state for every slot the range allows.
        const EvdevAbsInfo* a = info.Abs(code);
        if (a && (a->minimum != 0 || a->maximum < 0 || a->maximum >= kMaxSlots)) {
          return Fail(ErrorCode::kOutOfRange,
                      "ABS_MT_SLOT range " + std::to_string(a->minimum) + ".." +
                          std::to_string(a->maximum) + ": a device has slots 0..N-1, at most " +
                          std::to_string(kMaxSlots));
        }
      }
      if (type == EV_ABS) {
        const EvdevAbsInfo* a = info.Abs(code);
        if (a) {
          abs.value = a->value;
          abs.minimum = a->minimum;
          abs.maximum = a->maximum;
          abs.fuzz = a->fuzz;
          abs.flat = a->flat;
          abs.resolution = a->resolution;
        }
        data = &abs;
      }
      if (libevdev_enable_event_code(dev.get(), type, code, data) != 0) {
        return Fail(ErrorCode::kInvalidArgument, "libevdev refused event type " +
                                                     std::to_string(type) + " code " +
                                                     std::to_string(code));
      }
    }
  }
  return dev;
}

EvdevDeviceInfo InfoFromLibevdev(const libevdev* dev) {
  EvdevDeviceInfo info;
  const char* name = libevdev_get_name(dev);
  info.name = name ? name : "";
  info.bus = static_cast<uint16_t>(libevdev_get_id_bustype(dev));
  info.vendor = static_cast<uint16_t>(libevdev_get_id_vendor(dev));
  info.product = static_cast<uint16_t>(libevdev_get_id_product(dev));
  info.version = static_cast<uint16_t>(libevdev_get_id_version(dev));
  for (unsigned p = 0; p <= INPUT_PROP_MAX; ++p) {
    if (libevdev_has_property(dev, p)) SetBit(&info.properties, p);
  }
  SetBit(&info.codes[EV_SYN], EV_SYN);
  for (uint16_t type = 1; type <= EV_MAX; ++type) {
    if (!libevdev_has_event_type(dev, type)) continue;
    SetBit(&info.codes[EV_SYN], type);
    std::vector<uint8_t>& bits = info.codes[type];
    for (uint16_t code = 0; code <= MaxCode(type); ++code) {
      if (!libevdev_has_event_code(dev, type, code)) continue;
      SetBit(&bits, code);
      if (type != EV_ABS) continue;
      if (const input_absinfo* a = libevdev_get_abs_info(dev, code)) {
        info.abs[code] = EvdevAbsInfo{a->value, a->minimum, a->maximum,
                                      a->fuzz,  a->flat,    a->resolution};
      }
    }
  }
  return info;
}

Result<EvdevDeviceInfo> ThroughLibevdev(const EvdevDeviceInfo& info) {
  auto dev = LibevdevFromInfo(info);
  if (!dev) return Fail(dev.error());
  return InfoFromLibevdev(dev->get());
}

bool IsEvdevUri(std::string_view uri) {
  return uri.substr(0, kScheme.size()) == kScheme || uri.substr(0, 11) == "/dev/input/";
}

Result<std::string> ParseEvdevUri(std::string_view uri) {
  std::string_view path = uri.substr(0, kScheme.size()) == kScheme ? uri.substr(kScheme.size()) : uri;
  if (path.empty() || path.front() != '/') {
    return Fail(ErrorCode::kInvalidArgument,
                std::string(uri) + ": expected evdev:/dev/input/eventN (an absolute path)");
  }
  return std::string(path);
}

std::vector<EvdevEvent> TouchStateEvents(const libevdev* dev) {
  std::vector<EvdevEvent> events;
  const int slots = libevdev_get_num_slots(dev);
  bool any = false;
  const auto abs = [&](uint16_t code, int32_t value) {
    events.push_back(EvdevEvent{0, EV_ABS, code, value});
  };
  for (int s = 0; s < slots; ++s) {
    const int id = libevdev_get_slot_value(dev, static_cast<unsigned>(s), ABS_MT_TRACKING_ID);
    if (id < 0) continue;
    any = true;
    abs(ABS_MT_SLOT, s);
    abs(ABS_MT_TRACKING_ID, id);
    for (uint16_t code : {uint16_t{ABS_MT_POSITION_X}, uint16_t{ABS_MT_POSITION_Y},
                          uint16_t{ABS_MT_PRESSURE}, uint16_t{ABS_MT_TOUCH_MAJOR},
                          uint16_t{ABS_MT_TOUCH_MINOR}, uint16_t{ABS_MT_ORIENTATION},
                          uint16_t{ABS_MT_TOOL_TYPE}}) {
      if (libevdev_has_event_code(dev, EV_ABS, code)) {
        abs(code, libevdev_get_slot_value(dev, static_cast<unsigned>(s), code));
      }
    }
  }
  if (!any) return {};
  abs(ABS_MT_SLOT, libevdev_get_current_slot(dev));
  for (uint16_t key : {uint16_t{BTN_TOUCH}, uint16_t{BTN_TOOL_FINGER}, uint16_t{BTN_TOOL_DOUBLETAP},
                       uint16_t{BTN_TOOL_TRIPLETAP}, uint16_t{BTN_TOOL_QUADTAP},
                       uint16_t{BTN_TOOL_QUINTTAP}}) {
    if (libevdev_has_event_code(dev, EV_KEY, key) && libevdev_get_event_value(dev, EV_KEY, key)) {
      events.push_back(EvdevEvent{0, EV_KEY, key, 1});
    }
  }
  events.push_back(EvdevEvent{0, EV_SYN, SYN_REPORT, 0});
  return events;
}

Result<void> ReadEvdevEvents(EvdevEventSource& source, MtFrameAssembler& assembler,
                             std::optional<int64_t>* first_us, std::vector<TouchFrame>* frames,
                             EvdevReadStats* stats, const EvdevEventTap& tap) {
  const auto feed = [&](const RawInputEvent& raw) {
    if (!first_us->has_value()) *first_us = raw.time_us;
    EvdevEvent e{raw.time_us - **first_us, raw.type, raw.code, raw.value};
    ++stats->events;
    if (tap) tap(e);
    if (auto f = assembler.Feed(e)) frames->push_back(std::move(*f));
  };
  for (;;) {
    RawInputEvent ev;
    int rc = source.Next(false, &ev);
    if (rc == -EAGAIN) return {};
    if (rc == -ENODEV) return Fail(ErrorCode::kDisconnected, "the device went away");
    if (rc < 0) return Fail(ErrorCode::kIo, "reading events: " + Errno(-rc));
    if (rc == LIBEVDEV_READ_STATUS_SUCCESS) {
      feed(ev);
      continue;
    }
    // LIBEVDEV_READ_STATUS_SYNC: `ev` is the SYN_DROPPED. libevdev has
    // dropped the kernel's events up to the next SYN_REPORT already; its
    // sync queue holds the state difference, ending with a SYN_REPORT.
    ++stats->resyncs;
    assembler.SyncedByBackend();
    for (;;) {
      rc = source.Next(true, &ev);
      if (rc == -EAGAIN) break;  // the sync queue is drained
      if (rc == -ENODEV) return Fail(ErrorCode::kDisconnected, "the device went away");
      if (rc < 0) return Fail(ErrorCode::kIo, "reading the resync events: " + Errno(-rc));
      ++stats->sync_events;
      feed(ev);
    }
  }
}

EvdevTouchDevice::EvdevTouchDevice(std::string path, int fd, UniqueLibevdev dev,
                                   EvdevDeviceInfo info)
    : path_(std::move(path)),
      fd_(fd),
      dev_(std::move(dev)),
      info_(std::move(info)),
      assembler_(info_) {}

EvdevTouchDevice::~EvdevTouchDevice() {
  if (dev_) libevdev_grab(dev_.get(), LIBEVDEV_UNGRAB);
  dev_.reset();
  if (fd_ >= 0) close(fd_);
}

Result<std::unique_ptr<EvdevTouchDevice>> EvdevTouchDevice::Open(const std::string& path,
                                                                 bool grab) {
  const int fd = open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    std::string why = path + ": " + Errno(err);
    if (err == EACCES) why += " (add yourself to the 'input' group, or see docs/devices/udev.md)";
    return Fail(err == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo, why);
  }
  libevdev* raw = nullptr;
  const int rc = libevdev_new_from_fd(fd, &raw);
  if (rc < 0) {
    close(fd);
    return Fail(ErrorCode::kInvalidArgument,
                path + ": not an evdev input device (" + Errno(-rc) + ")");
  }
  UniqueLibevdev dev(raw);
  EvdevDeviceInfo info = InfoFromLibevdev(dev.get());
  if (!info.HasCode(EV_ABS, ABS_MT_POSITION_X) || !info.HasCode(EV_ABS, ABS_MT_POSITION_Y)) {
    close(fd);
    return Fail(ErrorCode::kUnsupported,
                path + ": '" + info.name + "' is not a multitouch device (no ABS_MT_POSITION_X/Y)");
  }
  if (grab) {
    const int g = libevdev_grab(dev.get(), LIBEVDEV_GRAB);
    if (g < 0) {
      close(fd);
      return Fail(ErrorCode::kIo, path + ": cannot grab it exclusively (" + Errno(-g) +
                                      "; another program holds it)");
    }
  }
  // Event times from the monotonic clock: a wall-clock step (NTP) would
  // make a recording go back in time.
  libevdev_set_clock_id(dev.get(), CLOCK_MONOTONIC);
  std::unique_ptr<EvdevTouchDevice> device(
      new EvdevTouchDevice(path, fd, std::move(dev), std::move(info)));
  // Fingers already down: the kernel sends only changes, so without this
  // they would be ignored until lifted. Their first frame is `resynced`.
  const std::vector<EvdevEvent> state = TouchStateEvents(device->dev_.get());
  if (!state.empty()) {
    device->assembler_.SyncedByBackend();
    device->initial_ = state;
    for (const EvdevEvent& e : state) {
      if (auto f = device->assembler_.Feed(e)) device->pending_.push_back(std::move(*f));
    }
  }
  return device;
}

Result<std::vector<TouchFrame>> EvdevTouchDevice::Poll(std::chrono::milliseconds timeout) {
  std::vector<TouchFrame> frames = std::move(pending_);
  pending_.clear();
  if (!frames.empty()) timeout = std::chrono::milliseconds(0);
  // libevdev may hold events it read already; only wait when it has none.
  if (libevdev_has_event_pending(dev_.get()) == 0) {
    pollfd p{fd_, POLLIN, 0};
    const int ready =
        poll(&p, 1, static_cast<int>(std::clamp<int64_t>(timeout.count(), 0, 60000)));
    if (ready < 0 && errno != EINTR) return Fail(ErrorCode::kIo, path_ + ": poll: " + Errno(errno));
    if (ready <= 0) return frames;
    if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) {
      return Fail(ErrorCode::kDisconnected, path_ + ": the device went away");
    }
  }
  LibevdevSource source(dev_.get());
  auto read = ReadEvdevEvents(source, assembler_, &first_us_, &frames, &stats_, tap_);
  if (!read) {
    Error e = read.error();
    e.message = path_ + ": " + e.message;
    return Fail(std::move(e));
  }
  return frames;
}

Result<EvdevScan> ListEvdevTouchDevices(const std::string& dir) {
  EvdevScan scan;
  DIR* d = opendir(dir.c_str());
  if (!d) {
    const int err = errno;
    if (err == ENOENT) return scan;  // no input devices at all (a container, CI)
    return Fail(ErrorCode::kIo, dir + ": " + Errno(err));
  }
  std::vector<std::string> nodes;
  while (dirent* e = readdir(d)) {
    if (std::strncmp(e->d_name, "event", 5) == 0) nodes.push_back(dir + "/" + e->d_name);
  }
  closedir(d);
  std::sort(nodes.begin(), nodes.end());
  for (const std::string& path : nodes) {
    auto dev = EvdevTouchDevice::Open(path, false);
    if (!dev) {
      if (dev.error().code != ErrorCode::kUnsupported) {
        scan.unreadable.push_back(dev.error().message);
      }
      continue;
    }
    scan.devices.push_back({"evdev:" + path, (*dev)->info().name,
                            (*dev)->info().HasProperty(INPUT_PROP_DIRECT)});
  }
  return scan;
}

}  // namespace pb
