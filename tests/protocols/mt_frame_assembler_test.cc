#include "protocols/evdev/mt_frame_assembler.h"

#include <gtest/gtest.h>
#include <linux/input.h>

#include <map>
#include <string>

#include "protocols/evdev/evemu_recording.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

EvdevDeviceInfo Screen(bool protocol_b, int slots = 5) {
  EvdevDeviceInfo d;
  d.name = "test screen";
  d.properties = {1u << INPUT_PROP_DIRECT};
  d.abs[ABS_MT_POSITION_X] = EvdevAbsInfo{0, 0, 1000, 0, 0, 10};
  d.abs[ABS_MT_POSITION_Y] = EvdevAbsInfo{0, 0, 500, 0, 0, 10};
  if (protocol_b) {
    d.abs[ABS_MT_SLOT] = EvdevAbsInfo{0, 0, slots - 1, 0, 0, 0};
    d.abs[ABS_MT_TRACKING_ID] = EvdevAbsInfo{0, 0, 65535, 0, 0, 0};
  }
  return d;
}

// Feeds `events` and returns every frame they complete.
std::vector<TouchFrame> Feed(MtFrameAssembler* a, const std::vector<EvdevEvent>& events) {
  std::vector<TouchFrame> out;
  for (const EvdevEvent& e : events) {
    if (auto f = a->Feed(e)) out.push_back(*f);
  }
  return out;
}

EvdevEvent Abs(int64_t t, uint16_t code, int32_t v) { return {t, EV_ABS, code, v}; }
EvdevEvent Key(int64_t t, uint16_t code, int32_t v) { return {t, EV_KEY, code, v}; }
EvdevEvent Syn(int64_t t, uint16_t code = SYN_REPORT) { return {t, EV_SYN, code, 0}; }

TEST(MtFrameAssembler, FollowsProtocolBSlotsAndTrackingIds) {
  MtFrameAssembler a(Screen(true));
  ASSERT_TRUE(a.is_multitouch());
  ASSERT_TRUE(a.protocol_b());
  EXPECT_EQ(a.slots(), 5);
  EXPECT_TRUE(a.axes().direct);
  EXPECT_DOUBLE_EQ(a.axes().XMm(250), 25.0);
  const auto frames = Feed(&a, {
      // Slot 0 is implicit: the first contact comes without ABS_MT_SLOT.
      Abs(0, ABS_MT_TRACKING_ID, 7), Abs(0, ABS_MT_POSITION_X, 100),
      Abs(0, ABS_MT_POSITION_Y, 200), Key(0, BTN_TOUCH, 1), Syn(0),
      // A second finger in slot 1; slot 0 sends only its changed X.
      Abs(10, ABS_MT_POSITION_X, 110), Abs(10, ABS_MT_SLOT, 1), Abs(10, ABS_MT_TRACKING_ID, 8),
      Abs(10, ABS_MT_POSITION_X, 600), Abs(10, ABS_MT_POSITION_Y, 300), Syn(10),
      // Nothing changes: the frame still holds both.
      Syn(20),
      // Slot 0 lifts; slot 1 ends and restarts with a new tracking ID in
      // the same frame.
      Abs(30, ABS_MT_SLOT, 0), Abs(30, ABS_MT_TRACKING_ID, -1), Abs(30, ABS_MT_SLOT, 1),
      Abs(30, ABS_MT_TRACKING_ID, 9), Syn(30),
      Abs(40, ABS_MT_TRACKING_ID, -1), Key(40, BTN_TOUCH, 0), Syn(40),
  });
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(frames[0].time_us, 0);
  ASSERT_EQ(frames[0].contacts.size(), 1u);
  const int64_t first = frames[0].contacts[0].id;
  EXPECT_EQ(frames[0].contacts[0].slot, 0);
  EXPECT_EQ(frames[0].contacts[0].x, 100);
  EXPECT_EQ(frames[0].began, std::vector<int64_t>{first});
  EXPECT_TRUE(frames[0].btn_touch);

  ASSERT_EQ(frames[1].contacts.size(), 2u);
  EXPECT_EQ(frames[1].contacts[0].id, first);
  EXPECT_EQ(frames[1].contacts[0].x, 110);
  EXPECT_EQ(frames[1].contacts[0].y, 200);  // kept: only changed values are sent
  EXPECT_EQ(frames[1].contacts[1].x, 600);
  const int64_t second = frames[1].contacts[1].id;
  EXPECT_NE(second, first);
  EXPECT_EQ(frames[1].began, std::vector<int64_t>{second});

  EXPECT_EQ(frames[2].contacts, frames[1].contacts);
  EXPECT_TRUE(frames[2].began.empty() && frames[2].ended.empty());

  ASSERT_EQ(frames[3].contacts.size(), 1u);
  const int64_t third = frames[3].contacts[0].id;
  EXPECT_NE(third, second);
  EXPECT_EQ(frames[3].contacts[0].x, 600);  // the slot's values carry over
  EXPECT_EQ(frames[3].began, std::vector<int64_t>{third});
  EXPECT_EQ(frames[3].ended, (std::vector<int64_t>{first, second}));

  EXPECT_TRUE(frames[4].contacts.empty());
  EXPECT_EQ(frames[4].ended, std::vector<int64_t>{third});
  EXPECT_FALSE(frames[4].btn_touch);
  EXPECT_EQ(a.stats().contacts, 3);
  EXPECT_EQ(a.stats().max_concurrent, 2);
  EXPECT_EQ(a.stats().frames, 5);
}

TEST(MtFrameAssembler, IgnoresPalmsAndEndsAFingerThatBecomesOne) {
  EvdevDeviceInfo d = Screen(true);
  d.abs[ABS_MT_TOOL_TYPE] = EvdevAbsInfo{0, 0, MT_TOOL_MAX, 0, 0, 0};
  MtFrameAssembler a(d);
  const auto frames = Feed(&a, {
      Abs(0, ABS_MT_TRACKING_ID, 1), Abs(0, ABS_MT_TOOL_TYPE, MT_TOOL_FINGER), Syn(0),
      Abs(5, ABS_MT_SLOT, 1), Abs(5, ABS_MT_TRACKING_ID, 2), Abs(5, ABS_MT_TOOL_TYPE, MT_TOOL_PALM),
      Syn(5),
      Abs(9, ABS_MT_SLOT, 0), Abs(9, ABS_MT_TOOL_TYPE, MT_TOOL_PALM), Syn(9),
  });
  ASSERT_EQ(frames.size(), 3u);
  ASSERT_EQ(frames[0].contacts.size(), 1u);
  ASSERT_EQ(frames[1].contacts.size(), 1u);  // the palm in slot 1 is not a contact
  EXPECT_TRUE(frames[1].began.empty());
  EXPECT_TRUE(frames[2].contacts.empty());
  EXPECT_EQ(frames[2].ended, std::vector<int64_t>{frames[0].contacts[0].id});
  EXPECT_EQ(a.stats().palms, 2);
  EXPECT_EQ(a.stats().contacts, 1);
}

TEST(MtFrameAssembler, MatchesProtocolAContactsNearestFirst) {
  EvdevDeviceInfo d = Screen(false);
  d.abs[ABS_MT_PRESSURE] = EvdevAbsInfo{0, 0, 255, 0, 0, 0};
  MtFrameAssembler a(d);
  ASSERT_FALSE(a.protocol_b());
  auto contact = [](int64_t t, int32_t x, int32_t y, int32_t p) {
    return std::vector<EvdevEvent>{Abs(t, ABS_MT_POSITION_X, x), Abs(t, ABS_MT_POSITION_Y, y),
                                   Abs(t, ABS_MT_PRESSURE, p), Syn(t, SYN_MT_REPORT)};
  };
  std::vector<EvdevEvent> ev;
  auto add = [&](std::vector<EvdevEvent> more) { ev.insert(ev.end(), more.begin(), more.end()); };
  add(contact(0, 100, 100, 50));
  add(contact(0, 800, 400, 60));
  add({Key(0, BTN_TOUCH, 1), Key(0, BTN_TOOL_DOUBLETAP, 1), Syn(0)});
  // The same two fingers, reported in the other order.
  add(contact(10, 790, 410, 61));
  add(contact(10, 105, 98, 52));
  add({Syn(10)});
  // One lifts: only the one near (790, 410) is left.
  add(contact(20, 780, 420, 62));
  add({Key(20, BTN_TOOL_DOUBLETAP, 0), Key(20, BTN_TOOL_FINGER, 1), Syn(20)});
  // All lift: an empty SYN_MT_REPORT, then the frame.
  add({Syn(30, SYN_MT_REPORT), Key(30, BTN_TOUCH, 0), Key(30, BTN_TOOL_FINGER, 0), Syn(30)});
  const auto frames = Feed(&a, ev);
  ASSERT_EQ(frames.size(), 4u);
  ASSERT_EQ(frames[0].contacts.size(), 2u);
  const int64_t left = frames[0].contacts[0].id, right = frames[0].contacts[1].id;
  EXPECT_EQ(frames[0].contacts[0].pressure, 50);
  EXPECT_EQ(frames[0].tool_fingers, 2);
  ASSERT_EQ(frames[1].contacts.size(), 2u);
  EXPECT_EQ(frames[1].contacts[0].id, right);
  EXPECT_EQ(frames[1].contacts[1].id, left);
  EXPECT_TRUE(frames[1].began.empty());
  ASSERT_EQ(frames[2].contacts.size(), 1u);
  EXPECT_EQ(frames[2].contacts[0].id, right);
  EXPECT_EQ(frames[2].ended, std::vector<int64_t>{left});
  EXPECT_EQ(frames[2].tool_fingers, 1);
  EXPECT_TRUE(frames[3].contacts.empty());
  EXPECT_EQ(frames[3].ended, std::vector<int64_t>{right});
  EXPECT_EQ(frames[3].tool_fingers, 0);
  EXPECT_FALSE(frames[3].btn_touch);
}

TEST(MtFrameAssembler, DiscardsEverythingUpToTheReportAfterSynDropped) {
  MtFrameAssembler a(Screen(true));
  const auto frames = Feed(&a, {
      Abs(0, ABS_MT_TRACKING_ID, 1), Abs(0, ABS_MT_POSITION_X, 10), Syn(0),
      Syn(5, SYN_DROPPED), Abs(6, ABS_MT_POSITION_X, 999), Abs(6, ABS_MT_TRACKING_ID, -1), Syn(6),
      // What libevdev's sync mode would send: the state now.
      Abs(7, ABS_MT_POSITION_X, 20), Syn(7),
  });
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_FALSE(frames[0].resynced);
  EXPECT_TRUE(frames[1].resynced);
  ASSERT_EQ(frames[1].contacts.size(), 1u);  // the dropped lift never happened
  EXPECT_EQ(frames[1].contacts[0].x, 20);
  EXPECT_EQ(a.stats().syn_dropped, 1);
  EXPECT_EQ(a.stats().events_dropped, 3);
}

TEST(MtFrameAssembler, IgnoresSlotsOutsideTheDescription) {
  MtFrameAssembler a(Screen(true, 2));
  const auto frames = Feed(&a, {
      Abs(0, ABS_MT_SLOT, 7), Abs(0, ABS_MT_TRACKING_ID, 3), Abs(0, ABS_MT_SLOT, -1),
      Abs(0, ABS_MT_TRACKING_ID, 4), Abs(0, ABS_MT_SLOT, 1), Abs(0, ABS_MT_TRACKING_ID, 5), Syn(0),
  });
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_EQ(frames[0].contacts.size(), 1u);
  EXPECT_EQ(frames[0].contacts[0].slot, 1);
  EXPECT_EQ(a.stats().bad_slots, 2);
}

TEST(MtFrameAssembler, MakesFramesWithoutContactsForOtherDevices) {
  EvdevDeviceInfo pad;
  pad.abs[ABS_X] = EvdevAbsInfo{0, -32768, 32767, 16, 128, 0};
  pad.abs[ABS_Y] = EvdevAbsInfo{0, -32768, 32767, 16, 128, 0};
  MtFrameAssembler a(pad);
  EXPECT_FALSE(a.is_multitouch());
  const auto frames = Feed(&a, {Abs(0, ABS_X, 300), Syn(0), Abs(4, ABS_MT_SLOT, 3), Syn(4)});
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_TRUE(frames[1].contacts.empty());
}

// Every real touch recording replays with the frames, contacts and
// concurrency its source states (../shared/data/recordings/SOURCES.md,
// written from the upstream files, not from this code).
TEST(MtFrameAssembler, ReplaysEveryRealRecording) {
  PB_REQUIRE_SHARED_DATA("recordings/evemu");
  struct Case {
    const char* events;
    const char* desc;  // the separate description, or nullptr
    int64_t frames, contacts;
    int max_concurrent;
    bool protocol_b;
    int slots;
    double seconds;
  } cases[] = {
      {"dell_canvas_touch.evemu", nullptr, 450, 12, 5, true, 5, 13.87},
      {"EP0430M09.2-finger-scroll-down.events", nullptr, 98, 2, 2, true, 5, 0.75},
      {"Atmel_maXTouch_Touchscreen.2-fingers-touch-release.events", nullptr, 16, 2, 2, true, 10,
       0.82},
      {"Wacom_ISDv4_E6_Finger.double-center-circle.events", "Wacom_ISDv4_E6_Finger.desc", 129, 2,
       2, true, 2, 1.48},
      {"N-Trig_MultiTouch.2-fingers-touch-release.events", "N-Trig_MultiTouch.desc", 219, 2, 2,
       false, 0, 2.99},
      {"wetab.event", nullptr, 42, 11, 1, true, 2, 4.64},
      {"Mad_Catz_Wired_Xbox_360_Controller.events", nullptr, 234, 0, 0, false, 0, 3.48},
  };
  const std::string dir = "recordings/evemu/";
  for (const Case& c : cases) {
    SCOPED_TRACE(c.events);
    auto rec = LoadEvemu(testing::SharedDataPath(dir + c.events));
    ASSERT_TRUE(rec) << rec.error().ToString();
    if (c.desc) {
      auto desc = LoadEvemu(testing::SharedDataPath(dir + c.desc));
      ASSERT_TRUE(desc) << desc.error().ToString();
      auto merged = MergeEvemu(*desc, *rec);
      ASSERT_TRUE(merged);
      rec = *merged;
    }
    MtFrameAssembler a(rec->device);
    EXPECT_EQ(a.protocol_b(), c.protocol_b);
    EXPECT_EQ(a.slots(), c.slots);
    int64_t last_us = 0, mt_reports = 0;
    std::map<int64_t, std::pair<int64_t, int64_t>> life;  // id -> first, last frame
    for (const EvdevEvent& e : rec->events) {
      mt_reports += e.type == EV_SYN && e.code == SYN_MT_REPORT;
      auto f = a.Feed(e);
      if (!f) continue;
      last_us = f->time_us;
      for (const TouchContact& t : f->contacts) {
        auto [it, fresh] = life.try_emplace(t.id, f->index, f->index);
        if (!fresh) {
          EXPECT_EQ(it->second.second, f->index - 1) << "contact " << t.id << " came back";
          it->second.second = f->index;
        }
      }
    }
    EXPECT_EQ(a.stats().frames, c.frames);
    EXPECT_EQ(a.stats().contacts, c.contacts);
    EXPECT_EQ(static_cast<int64_t>(life.size()), c.contacts);
    EXPECT_EQ(a.stats().max_concurrent, c.max_concurrent);
    EXPECT_NEAR(static_cast<double>(last_us) / 1e6, c.seconds, 0.006);
    EXPECT_EQ(a.stats().bad_slots, 0);
    if (std::string(c.events).rfind("N-Trig", 0) == 0) {
      EXPECT_EQ(mt_reports, 267);
    }
  }
}

}  // namespace
}  // namespace pb
