#include "protocols/evdev/evemu_recording.h"

#include <gtest/gtest.h>
#include <linux/input.h>

#include <filesystem>

#include "tests/helpers/test_data.h"

namespace pb {
namespace {

// A small protocol B touchscreen in format 1.3, as evemu-record writes it.
constexpr const char* kTouch13 =
    "# EVEMU 1.3\n"
    "# Input device name: \"Test Touch\"\n"
    "N: Test Touch\n"
    "I: 0003 2575 0204 0111\n"
    "P: 02 00 00 00 00 00 00 00\n"
    "B: 00 0b 00 00 00 00 00 00 00\n"
    "B: 03 03 00 00 00 00 80 60 02\n"
    "A: 00 0 32767 0 0 55\n"
    "A: 01 0 32767 0 0 98\n"
    "A: 2f 0 4 0 0 0\n"
    "A: 35 0 32767 0 0 55\n"
    "A: 36 0 32767 0 0 98\n"
    "A: 39 0 65535 0 0 0\n"
    "################################\n"
    "E: 0.000001 0003 0039 0000\t# EV_ABS / ABS_MT_TRACKING_ID   0\n"
    "E: 0.000001 0003 0035 8822\t# EV_ABS / ABS_MT_POSITION_X    8822\n"
    "E: 0.000001 0000 0000 0000\t# ------------ SYN_REPORT (0) ---------- +0ms\n"
    "E: 0.006980 0003 0039 -001\n"
    "E: 0.006980 0000 0000 0000\n";

TEST(ParseEvemu, ReadsAFormat13DescriptionAndEvents) {
  auto r = ParseEvemu(kTouch13, "touch.evemu");
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(r->format_version, "1.3");
  EXPECT_TRUE(r->has_description);
  EXPECT_EQ(r->device.name, "Test Touch");
  EXPECT_EQ(r->device.bus, 3);
  EXPECT_EQ(r->device.vendor, 0x2575);
  EXPECT_EQ(r->device.product, 0x0204);
  EXPECT_EQ(r->device.version, 0x0111);
  EXPECT_TRUE(r->device.HasProperty(INPUT_PROP_DIRECT));
  EXPECT_FALSE(r->device.HasProperty(INPUT_PROP_POINTER));
  EXPECT_TRUE(r->device.HasCode(EV_ABS, ABS_MT_TRACKING_ID));
  EXPECT_TRUE(r->device.HasCode(EV_ABS, ABS_X));
  EXPECT_FALSE(r->device.HasCode(EV_ABS, ABS_PRESSURE));
  EXPECT_TRUE(r->device.HasCode(EV_SYN, EV_ABS));
  ASSERT_NE(r->device.Abs(ABS_MT_POSITION_Y), nullptr);
  EXPECT_EQ(r->device.Abs(ABS_MT_POSITION_Y)->maximum, 32767);
  EXPECT_EQ(r->device.Abs(ABS_MT_POSITION_Y)->resolution, 98);
  ASSERT_EQ(r->events.size(), 5u);
  // Times start at the first event; "-001" is -1 (zero-padded values).
  EXPECT_EQ(r->events[0], (EvdevEvent{0, EV_ABS, ABS_MT_TRACKING_ID, 0}));
  EXPECT_EQ(r->events[1], (EvdevEvent{0, EV_ABS, ABS_MT_POSITION_X, 8822}));
  EXPECT_EQ(r->events[3], (EvdevEvent{6979, EV_ABS, ABS_MT_TRACKING_ID, -1}));
}

TEST(ParseEvemu, ReadsOldFormatsAndMakesEpochTimesRelative) {
  // Format 1.1 (A: without resolution) and absolute epoch timestamps.
  const char* v11 =
      "# EVEMU 1.1\n"
      "N: eGalax\n"
      "I: 0003 0eef 72a1 0210\n"
      "A: 35 0 32760 31 0\n"
      "E: 1288981453.965969 0003 0039 0431\n"
      "E: 1288981453.965979 0003 0035 13552\n"
      "E: 1288981454.000000 0000 0000 0\n";
  auto r = ParseEvemu(v11, "wetab.event");
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(r->format_version, "1.1");
  EXPECT_EQ(r->device.Abs(ABS_MT_POSITION_X)->fuzz, 31);
  EXPECT_EQ(r->device.Abs(ABS_MT_POSITION_X)->resolution, 0);
  ASSERT_EQ(r->events.size(), 3u);
  EXPECT_EQ(r->events[0].time_us, 0);
  EXPECT_EQ(r->events[1].time_us, 10);
  EXPECT_EQ(r->events[2].time_us, 34031);
  EXPECT_EQ(r->events[0].value, 431);

  // Format 1.0: no version line; an events-only file has no description.
  auto events = ParseEvemu("E: 1357751031.716015 0003 0000 1588\n", "a.events");
  ASSERT_TRUE(events);
  EXPECT_EQ(events->format_version, "");
  EXPECT_FALSE(events->has_description);
  auto desc = ParseEvemu("N: N-Trig MultiTouch\nI: 0003 1b96 0001 0000\nA: 00 0 9600 0 0\n",
                         "a.desc");
  ASSERT_TRUE(desc);
  auto merged = MergeEvemu(*desc, *events);
  ASSERT_TRUE(merged);
  EXPECT_EQ(merged->device.name, "N-Trig MultiTouch");
  EXPECT_EQ(merged->events.size(), 1u);
  EXPECT_FALSE(MergeEvemu(*events, *desc));
}

TEST(ParseEvemu, LocatesEveryError) {
  struct Case {
    const char* text;
    int64_t line, column;
    const char* words;
  } cases[] = {
      {"N: x\nQ: 1\n", 2, 1, "unknown line type 'Q:'"},
      {"garbage\n", 1, 1, "expected a line like"},
      {" E: 0.1 0 0 0\n", 1, 2, "expected a line like"},
      {"I: 0003 zz 0001 0000\n", 1, 9, "not a 16-bit hex number"},
      {"I: 0003 0001\n", 1, 1, "I: needs 4 hex fields"},
      {"P: 02 100\n", 1, 7, "not a hex byte"},
      {"B: 40 00\n", 1, 4, "not an event type"},
      {"A: 35 0 10 0\n", 1, 1, "4 or 5 numbers"},
      {"A: 35 10 0 0 0\n", 1, 7, "is above maximum"},
      {"A: 35 0 x1 0 0\n", 1, 9, "not a 32-bit integer"},
      {"E: 0.1 0003 0000\n", 1, 1, "E: needs time, type, code and value"},
      {"E: 1,5 0003 0000 1\n", 1, 4, "not a time"},
      {"E: 1.-5 0003 0000 1\n", 1, 4, "not a time"},
      {"E: 0.1 0003 0000 99999999999\n", 1, 18, "not a 32-bit value"},
      {"E: 0.1 0003 00g0 1\n", 1, 13, "not a hex event code"},
      {"E: 2.0 0003 0000 1\nE: 1.0 0003 0000 1\n", 2, 4, "goes back in time"},
  };
  for (const Case& c : cases) {
    auto r = ParseEvemu(c.text, "bad.evemu");
    ASSERT_FALSE(r) << c.text;
    EXPECT_EQ(r.error().code, ErrorCode::kParse);
    EXPECT_EQ(r.error().file, "bad.evemu");
    EXPECT_EQ(r.error().line, c.line) << c.text;
    EXPECT_EQ(r.error().column, c.column) << c.text << r.error().message;
    EXPECT_NE(r.error().message.find(c.words), std::string::npos) << r.error().message;
  }
  auto missing = LoadEvemu("/no/such/file.evemu");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().ToString().find("/no/such/file.evemu"), std::string::npos);
}

TEST(SerializeEvemu, WritesFormat13ThatParsesBackEqual) {
  auto r = ParseEvemu(kTouch13, "touch.evemu");
  ASSERT_TRUE(r);
  const std::string text = SerializeEvemu(*r);
  EXPECT_EQ(text.rfind("# EVEMU 1.3\n", 0), 0u);
  EXPECT_NE(text.find("A: 35 0 32767 0 0 55\n"), std::string::npos);
  EXPECT_NE(text.find("E: 0.006979 0003 0039 -1\n"), std::string::npos);
  auto back = ParseEvemu(text, "out.evemu");
  ASSERT_TRUE(back) << back.error().ToString();
  EXPECT_EQ(back->device, r->device);
  EXPECT_EQ(back->events, r->events);

  const std::string dir = testing::TempDir("evemu-save");
  ASSERT_TRUE(SaveEvemu(dir + "/t.evemu", *r));
  auto loaded = LoadEvemu(dir + "/t.evemu");
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->events, r->events);
}

// evemu writes whole kernel-sized masks, zero types included; the
// canonical form keeps exactly the set bits.
TEST(CanonicalBitmasks, KeepsTheBitsAndDropsThePadding) {
  auto r = ParseEvemu(
      "N: x\nP: 02 00 00 00 00 00 00 00\nB: 00 0b 00 00 00 00 00 00 00\n"
      "B: 01 00 00 00 00 00 00 00 00\nB: 01 00 04 00 00 00 00 00 00\n"
      "B: 01 00 00 00 00 00 00 00 00\nB: 02 00 00 00 00 00 00 00 00\n"
      "B: 03 03 00 00 00 00 80 00 00\nB: 04 20 00 00 00 00 00 00 00\n",
      "padded.desc");
  ASSERT_TRUE(r) << r.error().ToString();
  const EvdevDeviceInfo c = CanonicalBitmasks(r->device);
  EXPECT_EQ(c.properties, (std::vector<uint8_t>{0x02}));
  EXPECT_EQ(c.codes.size(), 4u);  // EV_REL had no codes
  EXPECT_EQ(c.codes.count(EV_REL), 0u);
  // EV_MSC has codes but B: 00 left it out (as in real files): it is added.
  EXPECT_FALSE(r->device.HasCode(EV_SYN, EV_MSC));
  EXPECT_EQ(c.codes.at(EV_SYN), (std::vector<uint8_t>{0x1b}));
  EXPECT_TRUE(c.HasCode(EV_MSC, MSC_TIMESTAMP));
  EXPECT_EQ(c.codes.at(EV_KEY), (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0x04}));
  EXPECT_EQ(c.codes.at(EV_ABS), (std::vector<uint8_t>{0x03, 0, 0, 0, 0, 0x80}));
  for (unsigned code = 0; code < 0x300; ++code) {
    EXPECT_EQ(c.HasCode(EV_KEY, static_cast<uint16_t>(code)),
              r->device.HasCode(EV_KEY, static_cast<uint16_t>(code)));
  }
  EXPECT_TRUE(c.HasCode(EV_KEY, KEY_KPMINUS));  // 74: byte 9, bit 2
  EXPECT_TRUE(c.HasCode(EV_ABS, ABS_MT_SLOT));
  EXPECT_TRUE(c.HasProperty(INPUT_PROP_DIRECT));
  EXPECT_EQ(CanonicalBitmasks(c), c);
  EXPECT_EQ(c.name, "x");
}

// Every real recording in ../shared/data parses, and writing it out as 1.3
// gives back the same description and events.
TEST(ParseEvemu, ReadsAndRewritesEveryRealRecording) {
  PB_REQUIRE_SHARED_DATA("recordings/evemu");
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(testing::SharedDataPath("recordings/evemu"))) {
    const std::string path = entry.path().string();
    if (entry.path().extension() == ".md") continue;
    auto r = LoadEvemu(path);
    ASSERT_TRUE(r) << r.error().ToString();
    auto back = ParseEvemu(SerializeEvemu(*r), path + " (rewritten)");
    ASSERT_TRUE(back) << back.error().ToString();
    EXPECT_EQ(back->device, r->device) << path;
    EXPECT_EQ(back->events, r->events) << path;
    ++files;
  }
  EXPECT_EQ(files, 11);
}

}  // namespace
}  // namespace pb
