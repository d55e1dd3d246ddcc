// The evdev backend above the system call: descriptions through libevdev
// (as a real device's are read), the read loop with libevdev's SYN_DROPPED
// resync (scripted the way libevdev_next_event() reports it), and the
// errors of opening things that are not touchscreens. This machine has no
// /dev/input, so nothing here opens a real device.
#include "devices/evdev_touch_device.h"

#include <gtest/gtest.h>
#include <libevdev/libevdev.h>
#include <linux/input.h>

#include <deque>
#include <fstream>

#include "protocols/evdev/evemu_recording.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

// Compares what a description says, whatever the bitmask lengths.
void ExpectSameCapabilities(const EvdevDeviceInfo& a, const EvdevDeviceInfo& b,
                            const std::string& what) {
  EXPECT_EQ(a.name, b.name) << what;
  EXPECT_EQ(a.bus, b.bus) << what;
  EXPECT_EQ(a.vendor, b.vendor) << what;
  EXPECT_EQ(a.product, b.product) << what;
  EXPECT_EQ(a.version, b.version) << what;
  for (unsigned p = 0; p <= INPUT_PROP_MAX; ++p) {
    EXPECT_EQ(a.HasProperty(p), b.HasProperty(p)) << what << ": property " << p;
  }
  for (uint16_t type = 1; type <= EV_MAX; ++type) {
    if (type == EV_REP) continue;
    const int max = libevdev_event_type_get_max(type);
    for (int code = 0; code <= max; ++code) {
      EXPECT_EQ(a.HasCode(type, static_cast<uint16_t>(code)),
                b.HasCode(type, static_cast<uint16_t>(code)))
          << what << ": type " << type << " code " << code;
    }
  }
  EXPECT_EQ(a.abs, b.abs) << what;
}

std::vector<TouchFrame> Frames(const EvdevDeviceInfo& info, const std::vector<EvdevEvent>& events) {
  MtFrameAssembler a(info);
  std::vector<TouchFrame> frames;
  for (const EvdevEvent& e : events) {
    if (auto f = a.Feed(e)) frames.push_back(std::move(*f));
  }
  return frames;
}

bool SameFrames(const std::vector<TouchFrame>& a, const std::vector<TouchFrame>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    if (a[k].contacts != b[k].contacts || a[k].began != b[k].began || a[k].ended != b[k].ended ||
        a[k].time_us != b[k].time_us || a[k].btn_touch != b[k].btn_touch) {
      return false;
    }
  }
  return true;
}

TEST(EvdevThroughLibevdev, KeepsEveryRealRecordingsDescriptionAndFrames) {
  PB_REQUIRE_SHARED_DATA("recordings/evemu");
  const std::pair<const char*, const char*> kRecordings[] = {
      {"Atmel_maXTouch_Touchscreen.desc", "Atmel_maXTouch_Touchscreen.2-fingers-touch-release.events"},
      {"EP0430M09.desc", "EP0430M09.2-finger-scroll-down.events"},
      {"N-Trig_MultiTouch.desc", "N-Trig_MultiTouch.2-fingers-touch-release.events"},
      {"Wacom_ISDv4_E6_Finger.desc", "Wacom_ISDv4_E6_Finger.double-center-circle.events"},
      {"dell_canvas_touch.evemu", nullptr},
      {"wetab.event", nullptr},
      {"Mad_Catz_Wired_Xbox_360_Controller.events", nullptr},
  };
  int checked = 0;
  for (const auto& [desc_name, events_name] : kRecordings) {
    auto rec = LoadEvemu(testing::SharedDataPath(std::string("recordings/evemu/") + desc_name));
    ASSERT_TRUE(rec) << rec.error().ToString();
    if (events_name) {
      auto events =
          LoadEvemu(testing::SharedDataPath(std::string("recordings/evemu/") + events_name));
      ASSERT_TRUE(events) << events.error().ToString();
      auto merged = MergeEvemu(std::move(*rec), std::move(*events));
      ASSERT_TRUE(merged) << merged.error().ToString();
      rec = std::move(merged);
    }
    if (!rec->has_description) continue;
    auto through = ThroughLibevdev(rec->device);
    ASSERT_TRUE(through) << desc_name << ": " << through.error().ToString();
    ExpectSameCapabilities(rec->device, *through, desc_name);
    EXPECT_TRUE(SameFrames(Frames(rec->device, rec->events), Frames(*through, rec->events)))
        << desc_name;
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

// libevdev_next_event() as a script: each entry is a status and an event;
// the normal and sync queues are separate, as in libevdev.
class ScriptedSource final : public EvdevEventSource {
 public:
  struct Step {
    int rc;
    RawInputEvent ev;
  };
  std::deque<Step> normal, sync;
  int Next(bool from_sync, RawInputEvent* ev) override {
    auto& q = from_sync ? sync : normal;
    if (q.empty()) return -EAGAIN;
    const Step s = q.front();
    q.pop_front();
    *ev = s.ev;
    return s.rc;
  }
};

EvdevDeviceInfo Screen() {
  EvdevDeviceInfo info;
  info.name = "Scripted Touch";
  info.properties = {1u << INPUT_PROP_DIRECT};
  info.codes[EV_SYN] = {(1u << EV_SYN) | (1u << EV_KEY) | (1u << EV_ABS)};
  info.abs[ABS_MT_SLOT] = EvdevAbsInfo{0, 0, 9, 0, 0, 0};
  info.abs[ABS_MT_TRACKING_ID] = EvdevAbsInfo{0, 0, 65535, 0, 0, 0};
  info.abs[ABS_MT_POSITION_X] = EvdevAbsInfo{0, 0, 4000, 0, 0, 10};
  info.abs[ABS_MT_POSITION_Y] = EvdevAbsInfo{0, 0, 3000, 0, 0, 10};
  std::vector<uint8_t> abs_bits(8, 0);
  for (const auto& [code, a] : info.abs) abs_bits[code / 8] |= static_cast<uint8_t>(1u << (code % 8));
  info.codes[EV_ABS] = abs_bits;
  return info;
}

RawInputEvent Ev(int64_t t_us, uint16_t type, uint16_t code, int32_t value) {
  return RawInputEvent{1'700'000'000'000'000 + t_us, type, code, value};
}

TEST(ReadEvdevEvents, ResyncsThroughSyncModeWithoutGhostsOrLostLifts) {
  const EvdevDeviceInfo info = Screen();
  ScriptedSource src;
  using S = ScriptedSource::Step;
  // A finger in slot 0 comes down.
  src.normal = {S{0, Ev(0, EV_ABS, ABS_MT_TRACKING_ID, 10)}, S{0, Ev(0, EV_ABS, ABS_MT_POSITION_X, 100)},
                S{0, Ev(0, EV_ABS, ABS_MT_POSITION_Y, 100)}, S{0, Ev(0, EV_SYN, SYN_REPORT, 0)},
                // The buffer overflows. Meanwhile the finger lifted and another
                // came down in slot 1: libevdev says SYNC and queues the difference.
                S{LIBEVDEV_READ_STATUS_SYNC, Ev(8000, EV_SYN, SYN_DROPPED, 0)}};
  src.sync = {S{1, Ev(9000, EV_ABS, ABS_MT_SLOT, 0)}, S{1, Ev(9000, EV_ABS, ABS_MT_TRACKING_ID, -1)},
              S{1, Ev(9000, EV_ABS, ABS_MT_SLOT, 1)}, S{1, Ev(9000, EV_ABS, ABS_MT_TRACKING_ID, 11)},
              S{1, Ev(9000, EV_ABS, ABS_MT_POSITION_X, 300)},
              S{1, Ev(9000, EV_ABS, ABS_MT_POSITION_Y, 200)}, S{1, Ev(9000, EV_SYN, SYN_REPORT, 0)}};
  MtFrameAssembler assembler(info);
  std::optional<int64_t> first;
  std::vector<TouchFrame> frames;
  EvdevReadStats stats;
  ASSERT_TRUE(ReadEvdevEvents(src, assembler, &first, &frames, &stats));
  // Then normal reading goes on: the new finger moves.
  src.normal = {S{0, Ev(10000, EV_ABS, ABS_MT_POSITION_X, 310)}, S{0, Ev(10000, EV_SYN, SYN_REPORT, 0)}};
  ASSERT_TRUE(ReadEvdevEvents(src, assembler, &first, &frames, &stats));

  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].time_us, 0);
  ASSERT_EQ(frames[0].contacts.size(), 1u);
  const int64_t first_finger = frames[0].contacts[0].id;
  EXPECT_TRUE(frames[1].resynced);
  EXPECT_EQ(frames[1].time_us, 9000);
  EXPECT_EQ(frames[1].ended, std::vector<int64_t>{first_finger});  // the lift is not lost
  ASSERT_EQ(frames[1].contacts.size(), 1u);                        // and no ghost stays
  EXPECT_EQ(frames[1].contacts[0].x, 300);
  ASSERT_EQ(frames[2].contacts.size(), 1u);
  EXPECT_EQ(frames[2].contacts[0].x, 310);
  EXPECT_FALSE(frames[2].resynced);
  EXPECT_EQ(stats.resyncs, 1);
  EXPECT_EQ(stats.sync_events, 7);
  EXPECT_EQ(assembler.stats().syn_dropped, 1);
  EXPECT_EQ(assembler.stats().events_dropped, 0);

  // 2b. What `record` writes (the tap) replays to the same contacts.
  {
    ScriptedSource again;
    again.normal = {S{0, Ev(0, EV_ABS, ABS_MT_TRACKING_ID, 10)},
                    S{0, Ev(0, EV_ABS, ABS_MT_POSITION_X, 100)},
                    S{0, Ev(0, EV_ABS, ABS_MT_POSITION_Y, 100)}, S{0, Ev(0, EV_SYN, SYN_REPORT, 0)},
                    S{LIBEVDEV_READ_STATUS_SYNC, Ev(8000, EV_SYN, SYN_DROPPED, 0)}};
    again.sync = {S{1, Ev(9000, EV_ABS, ABS_MT_SLOT, 0)}, S{1, Ev(9000, EV_ABS, ABS_MT_TRACKING_ID, -1)},
                  S{1, Ev(9000, EV_ABS, ABS_MT_SLOT, 1)}, S{1, Ev(9000, EV_ABS, ABS_MT_TRACKING_ID, 11)},
                  S{1, Ev(9000, EV_ABS, ABS_MT_POSITION_X, 300)},
                  S{1, Ev(9000, EV_ABS, ABS_MT_POSITION_Y, 200)}, S{1, Ev(9000, EV_SYN, SYN_REPORT, 0)}};
    MtFrameAssembler live(info);
    std::optional<int64_t> t0;
    std::vector<TouchFrame> live_frames;
    EvdevReadStats s2;
    std::vector<EvdevEvent> recorded;
    ASSERT_TRUE(ReadEvdevEvents(again, live, &t0, &live_frames, &s2,
                                [&](const EvdevEvent& e) { recorded.push_back(e); }));
    EXPECT_EQ(recorded.size(), 11u);  // the SYN_DROPPED is not recorded
    MtFrameAssembler replay(info);
    std::vector<TouchFrame> replayed;
    for (const EvdevEvent& e : recorded) {
      if (auto f = replay.Feed(e)) replayed.push_back(*f);
    }
    ASSERT_EQ(replayed.size(), live_frames.size());
    for (size_t k = 0; k < replayed.size(); ++k) {
      EXPECT_EQ(replayed[k].contacts, live_frames[k].contacts) << "frame " << k;
      EXPECT_EQ(replayed[k].ended, live_frames[k].ended) << "frame " << k;
    }
  }

  // Feeding libevdev's SYN_DROPPED to the assembler as if it were the raw
  // kernel stream would discard the sync events: the lifted finger would
  // stay down as a ghost. This is why the backend resyncs itself.
  MtFrameAssembler naive(info);
  std::vector<TouchFrame> naive_frames;
  for (const RawInputEvent& e :
       {Ev(0, EV_ABS, ABS_MT_TRACKING_ID, 10), Ev(0, EV_ABS, ABS_MT_POSITION_X, 100),
        Ev(0, EV_SYN, SYN_REPORT, 0), Ev(8000, EV_SYN, SYN_DROPPED, 0),
        Ev(9000, EV_ABS, ABS_MT_SLOT, 0), Ev(9000, EV_ABS, ABS_MT_TRACKING_ID, -1),
        Ev(9000, EV_ABS, ABS_MT_SLOT, 1), Ev(9000, EV_ABS, ABS_MT_TRACKING_ID, 11),
        Ev(9000, EV_SYN, SYN_REPORT, 0), Ev(10000, EV_ABS, ABS_MT_POSITION_X, 310),
        Ev(10000, EV_SYN, SYN_REPORT, 0)}) {
    if (auto f = naive.Feed(EvdevEvent{e.time_us, e.type, e.code, e.value})) {
      naive_frames.push_back(*f);
    }
  }
  ASSERT_EQ(naive_frames.size(), 2u);
  EXPECT_EQ(naive_frames[1].contacts[0].id, first_finger);  // the ghost
}

TEST(ReadEvdevEvents, ReportsAVanishedDeviceAndReadErrors) {
  const EvdevDeviceInfo info = Screen();
  MtFrameAssembler assembler(info);
  std::optional<int64_t> first;
  std::vector<TouchFrame> frames;
  EvdevReadStats stats;
  ScriptedSource gone;
  gone.normal = {{-ENODEV, {}}};
  auto r = ReadEvdevEvents(gone, assembler, &first, &frames, &stats);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kDisconnected);
  ScriptedSource broken;
  broken.normal = {{LIBEVDEV_READ_STATUS_SYNC, Ev(0, EV_SYN, SYN_DROPPED, 0)}};
  broken.sync = {{-EIO, {}}};
  r = ReadEvdevEvents(broken, assembler, &first, &frames, &stats);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_NE(r.error().message.find("reading the resync events: Input/output error"),
            std::string::npos)
      << r.error().message;
}

TEST(EvdevTouchDevice, SaysWhySomethingCannotBeOpened) {
  auto missing = EvdevTouchDevice::Open("/dev/input/event-none", false);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message.find("/dev/input/event-none: No such file or directory"),
            std::string::npos)
      << missing.error().message;
  auto null = EvdevTouchDevice::Open("/dev/null", false);
  ASSERT_FALSE(null);
  EXPECT_NE(null.error().message.find("/dev/null: not an evdev input device"), std::string::npos)
      << null.error().message;
}

TEST(EvdevTouchDevice, ListsNothingWhereThereAreNoInputDevices) {
  auto none = ListEvdevTouchDevices("/nonexistent/input");
  ASSERT_TRUE(none) << none.error().ToString();
  EXPECT_TRUE(none->devices.empty());
  const std::string dir = testing::TempDir("evdev-scan");
  std::ofstream(dir + "/event0") << "not a device";
  std::ofstream(dir + "/mice") << "ignored";
  auto scan = ListEvdevTouchDevices(dir);
  ASSERT_TRUE(scan) << scan.error().ToString();
  EXPECT_TRUE(scan->devices.empty());
  ASSERT_EQ(scan->unreadable.size(), 1u);
  EXPECT_NE(scan->unreadable[0].find("event0: not an evdev input device"), std::string::npos)
      << scan->unreadable[0];
}

TEST(EvdevTouchState, FingersAlreadyDownBecomeAFirstFrame) {
  auto dev = LibevdevFromInfo(Screen());
  ASSERT_TRUE(dev) << dev.error().ToString();
  EXPECT_TRUE(TouchStateEvents(dev->get()).empty()) << "no finger down";
  ASSERT_EQ(libevdev_set_slot_value(dev->get(), 2, ABS_MT_TRACKING_ID, 40), 0);
  ASSERT_EQ(libevdev_set_slot_value(dev->get(), 2, ABS_MT_POSITION_X, 1234), 0);
  ASSERT_EQ(libevdev_set_slot_value(dev->get(), 2, ABS_MT_POSITION_Y, 567), 0);
  const auto events = TouchStateEvents(dev->get());
  ASSERT_FALSE(events.empty());
  MtFrameAssembler a(InfoFromLibevdev(dev->get()));
  std::vector<TouchFrame> frames;
  for (const EvdevEvent& e : events) {
    if (auto f = a.Feed(e)) frames.push_back(*f);
  }
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_EQ(frames[0].contacts.size(), 1u);
  EXPECT_EQ(frames[0].contacts[0].slot, 2);
  EXPECT_EQ(frames[0].contacts[0].x, 1234);
  EXPECT_EQ(frames[0].contacts[0].y, 567);
  // A later move of that finger, sent as a change only, moves that contact.
  a.Feed(EvdevEvent{1000, EV_ABS, ABS_MT_SLOT, 2});
  a.Feed(EvdevEvent{1000, EV_ABS, ABS_MT_POSITION_X, 1300});
  auto moved = a.Feed(EvdevEvent{1000, EV_SYN, SYN_REPORT, 0});
  ASSERT_TRUE(moved);
  ASSERT_EQ(moved->contacts.size(), 1u);
  EXPECT_EQ(moved->contacts[0].x, 1300);
}

TEST(EvdevThroughLibevdev, RefusesASlotRangeLibevdevWouldAllocateForever) {
  EvdevDeviceInfo info = Screen();
  info.abs[ABS_MT_SLOT].maximum = 100'000'000;
  auto r = ThroughLibevdev(info);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kOutOfRange);
  EXPECT_NE(r.error().message.find("ABS_MT_SLOT range 0..100000000"), std::string::npos)
      << r.error().message;
}

TEST(EvdevUri, ParsesNodes) {
  EXPECT_TRUE(IsEvdevUri("evdev:/dev/input/event3"));
  EXPECT_TRUE(IsEvdevUri("/dev/input/event3"));
  EXPECT_FALSE(IsEvdevUri("hidraw:/dev/hidraw0"));
  auto p = ParseEvdevUri("evdev:/dev/input/event3");
  ASSERT_TRUE(p);
  EXPECT_EQ(*p, "/dev/input/event3");
  EXPECT_FALSE(ParseEvdevUri("evdev:event3"));
}

}  // namespace
}  // namespace pb
