#include "protocols/evdev/libinput_recording.h"

#include <gtest/gtest.h>
#include <linux/input.h>

#include <cstdio>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/file.h"
#include "protocols/evdev/mt_frame_assembler.h"
#include "tests/helpers/test_data.h"

namespace pb {

// Readable failures: the description as evemu-like lines.
void PrintTo(const EvdevDeviceInfo& d, std::ostream* os) {
  char buf[8];
  auto hex = [&](const std::vector<uint8_t>& bytes) {
    for (uint8_t b : bytes) {
      std::snprintf(buf, sizeof buf, " %02x", b);
      *os << buf;
    }
  };
  *os << "\nN: " << d.name << "\nI: " << d.bus << " " << d.vendor << " " << d.product << " "
      << d.version << "\nP:";
  hex(d.properties);
  for (const auto& [type, bits] : d.codes) {
    *os << "\nB: " << type << ":";
    hex(bits);
  }
  for (const auto& [code, a] : d.abs) {
    *os << "\nA: " << code << " " << a.value << " " << a.minimum << " " << a.maximum << " "
        << a.fuzz << " " << a.flat << " " << a.resolution;
  }
  *os << "\n";
}

namespace {

// A two-finger tap on a protocol B touchscreen, laid out as libinput
// record 1.22 writes it (tools/libinput-record.c: iprintf indentation,
// flow lists, the description comments, udev/quirks/libinput keys, and a
// libinput event block after the evdev frames). Written for this test.
constexpr const char* kTouchscreen = R"(# libinput record
version: 1
ndevices: 1
libinput:
  version: "1.22.1"
  git: "unknown"
system:
  os: "debian:12"
  kernel: "6.1.0-18-amd64"
  dmi: "dmi:bvnLENOVO:bvrN2HET71W(1.54):svnLENOVO:pn20QDCTO1WW:"
devices:
- node: /dev/input/event7
  evdev:
    # Name: Test Touch Ünicode
    # ID: bus 0x0003 (usb) vendor 0x2575 product 0x0204 version 0x0111
    # Supported Events:
    # Event type 0 (EV_SYN)
    # Event type 1 (EV_KEY)
    #   Event code 330 (BTN_TOUCH)
    # Event type 3 (EV_ABS)
    #   Event code 53 (ABS_MT_POSITION_X)
    #       Value           0
    #       Min             0
    #       Max         32767
    # Properties:
    #    Property 1 (INPUT_PROP_DIRECT)
    name: "Test Touch Ünicode"
    id: [3, 9589, 516, 273]
    codes:
      0: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] # EV_SYN
      1: [330] # EV_KEY
      3: [0, 1, 47, 53, 54, 57] # EV_ABS
    absinfo:
      0: [0, 32767, 0, 0, 55]
      1: [0, 32767, 0, 0, 98]
      47: [0, 4, 0, 0, 0]
      53: [0, 32767, 0, 0, 55]
      54: [0, 32767, 0, 0, 98]
      57: [0, 65535, 0, 0, 0]
    properties: [1]
  hid: [
    0x05, 0x0d, 0x09, 0x04
  ]
  udev:
    properties:
    - ID_INPUT=1
    - ID_INPUT_TOUCHSCREEN=1
    - LIBINPUT_DEVICE_GROUP=3/2575/204:usb-0000:00:14.0-1
  quirks:
  - ModelTabletModeNoSuspend=1
  libinput:
    size: [595, 334]
    capabilities: [touch]
  events:
  # Current time is 10:21:33
  - evdev:
    - [  3, 500000,   3,  57,       7] # EV_ABS / ABS_MT_TRACKING_ID         7
    - [  3, 500000,   3,  53,    8822] # EV_ABS / ABS_MT_POSITION_X       8822 (+8822)
    - [  3, 500000,   3,  54,   21515] # EV_ABS / ABS_MT_POSITION_Y      21515 (+21515)
    - [  3, 500000,   1, 330,       1] # EV_KEY / BTN_TOUCH                  1
    - [  3, 500000,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +0ms
  - evdev:
    - [  3, 506980,   3,  47,       1] # EV_ABS / ABS_MT_SLOT                1
    - [  3, 506980,   3,  57,       8] # EV_ABS / ABS_MT_TRACKING_ID         8
    - [  3, 506980,   3,  53,     100] # EV_ABS / ABS_MT_POSITION_X        100 (+100)
    - [  3, 506980,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +7ms
    libinput:
    - {time: 3.506980, type: TOUCH_DOWN, slot: 1, seat_slot: 1, point: [ 0.33, 0.00], transformed: [ 0.09,  0.00]}
  - evdev:
    - [  4,      1,   3,  47,       0] # EV_ABS / ABS_MT_SLOT                0
    - [  4,      1,   3,  57,      -1] # EV_ABS / ABS_MT_TRACKING_ID        -1
    - [  4,      1,   3,  47,       1] # EV_ABS / ABS_MT_SLOT                1
    - [  4,      1,   3,  57,      -1] # EV_ABS / ABS_MT_TRACKING_ID        -1
    - [  4,      1,   1, 330,       0] # EV_KEY / BTN_TOUCH                  0
    - [  4,      1,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +494ms
                                 # Touch device in neutral state
  - libinput:
    - {time: 4.000001, type: TOUCH_UP, slot: 0, seat_slot: 0}
    - {time: 4.000001, type: TOUCH_FRAME}
)";

TEST(ParseLibinputRecording, ReadsWhatLibinputRecordWrites) {
  auto r = ParseLibinputRecording(kTouchscreen, "touch.yml");
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(r->format_version, 1);
  EXPECT_EQ(r->declared_devices, 1);
  EXPECT_EQ(r->libinput_version, "1.22.1");
  EXPECT_EQ(r->device_count, 1u);
  EXPECT_EQ(r->device_index, 0u);
  EXPECT_EQ(r->node, "/dev/input/event7");
  const EvemuRecording& rec = r->recording;
  EXPECT_TRUE(rec.has_description);
  EXPECT_EQ(rec.format_version, "");
  const EvdevDeviceInfo& d = rec.device;
  EXPECT_EQ(d.name, "Test Touch \xC3\x9Cnicode");
  EXPECT_EQ(d.bus, 3);
  EXPECT_EQ(d.vendor, 0x2575);
  EXPECT_EQ(d.product, 0x0204);
  EXPECT_EQ(d.version, 0x0111);
  EXPECT_TRUE(d.HasProperty(INPUT_PROP_DIRECT));
  EXPECT_FALSE(d.HasProperty(INPUT_PROP_POINTER));
  // Type 0 holds the supported types (the keys of codes), not EV_SYN's
  // code list: bits 0, 1 and 3.
  EXPECT_EQ(d.codes.at(EV_SYN), (std::vector<uint8_t>{0x0b}));
  EXPECT_TRUE(d.HasCode(EV_KEY, BTN_TOUCH));
  EXPECT_FALSE(d.HasCode(EV_KEY, BTN_TOOL_FINGER));
  EXPECT_TRUE(d.HasCode(EV_ABS, ABS_MT_TRACKING_ID));
  EXPECT_FALSE(d.HasCode(EV_ABS, ABS_PRESSURE));
  EXPECT_EQ(d.codes.size(), 3u);
  EXPECT_EQ(d.abs.size(), 6u);
  EXPECT_EQ(*d.Abs(ABS_MT_POSITION_Y), (EvdevAbsInfo{0, 0, 32767, 0, 0, 98}));
  EXPECT_EQ(d.Abs(ABS_MT_SLOT)->maximum, 4);
  EXPECT_EQ(d, CanonicalBitmasks(d));

  // The libinput: blocks (a separate item, and a key beside evdev:) are
  // skipped; times count from the first event.
  ASSERT_EQ(rec.events.size(), 15u);
  EXPECT_EQ(rec.events[0], (EvdevEvent{0, EV_ABS, ABS_MT_TRACKING_ID, 7}));
  EXPECT_EQ(rec.events[4], (EvdevEvent{0, EV_SYN, SYN_REPORT, 0}));
  EXPECT_EQ(rec.events[5], (EvdevEvent{6980, EV_ABS, ABS_MT_SLOT, 1}));
  EXPECT_EQ(rec.events[10], (EvdevEvent{500001, EV_ABS, ABS_MT_TRACKING_ID, -1}));
  EXPECT_EQ(rec.events[14], (EvdevEvent{500001, EV_SYN, SYN_REPORT, 0}));

  MtFrameAssembler a(d);
  std::vector<TouchFrame> frames;
  for (const EvdevEvent& e : rec.events) {
    if (auto f = a.Feed(e)) frames.push_back(*f);
  }
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[1].contacts.size(), 2u);
  EXPECT_EQ(frames[2].contacts.size(), 0u);
  EXPECT_EQ(frames[2].ended.size(), 2u);
  EXPECT_TRUE(a.axes().direct);
}

// A keyboard and a touchscreen recorded together (`libinput record
// /dev/input/event3 /dev/input/event7`): the writer counts times from the
// start of the recording, and appends the second device after the first.
constexpr const char* kTwoDevices = R"(# libinput record
version: 1
ndevices: 2
libinput:
  version: "1.22.1"
  git: "unknown"
system:
  kernel: "6.1.0"
  dmi: "dmi:unknown"
devices:
- node: /dev/input/event3
  evdev:
    name: "AT Translated Set 2 keyboard"
    id: [17, 1, 1, 43841]
    codes:
      0: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] # EV_SYN
      1: [1, 2, 3, 4, 30] # EV_KEY
      4: [4] # EV_MSC
      17: [0, 1, 2] # EV_LED
    properties: []
  events:
  - evdev:
    - [  1, 200000,   4,   4,      30] # EV_MSC / MSC_SCAN                30 (obfuscated)
    - [  1, 200000,   1,  30,       1] # EV_KEY / KEY_A                    1 (obfuscated)
    - [  1, 200000,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +1200ms
- node: /dev/input/event7
  evdev:
    name: "Test Touch"
    id: [3, 1, 2, 1]
    codes:
      0: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] # EV_SYN
      3: [47, 53, 54, 57] # EV_ABS
    absinfo:
      47: [0, 1, 0, 0, 0]
      53: [0, 1000, 0, 0, 10]
      54: [0, 500, 0, 0, 10]
      57: [0, 65535, 0, 0, 0]
    properties: [1]
  events:
  - evdev:
    - [  2,     10,   3,  57,       5] # EV_ABS / ABS_MT_TRACKING_ID         5
    - [  2,     10,   3,  53,     100] # EV_ABS / ABS_MT_POSITION_X        100 (+100)
    - [  2,     10,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +800ms
  - evdev:
    - [  2,  20010,   3,  57,      -1] # EV_ABS / ABS_MT_TRACKING_ID        -1
    - [  2,  20010,   0,   0,       0] # ------------ SYN_REPORT (0) ---------- +20ms
)";

TEST(ParseLibinputRecording, TakesTheMultitouchDeviceOfSeveralUnlessToldOtherwise) {
  auto r = ParseLibinputRecording(kTwoDevices, "two.yml");
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(r->declared_devices, 2);
  EXPECT_EQ(r->device_count, 2u);
  EXPECT_EQ(r->device_index, 1u);
  EXPECT_EQ(r->node, "/dev/input/event7");
  EXPECT_EQ(r->recording.device.name, "Test Touch");
  ASSERT_EQ(r->recording.events.size(), 5u);
  EXPECT_EQ(r->recording.events[0].time_us, 0);  // 2.000010 becomes 0
  EXPECT_EQ(r->recording.events[3], (EvdevEvent{20000, EV_ABS, ABS_MT_TRACKING_ID, -1}));

  auto keyboard = ParseLibinputRecording(kTwoDevices, "two.yml", 0);
  ASSERT_TRUE(keyboard) << keyboard.error().ToString();
  EXPECT_EQ(keyboard->device_index, 0u);
  EXPECT_EQ(keyboard->node, "/dev/input/event3");
  const EvdevDeviceInfo& k = keyboard->recording.device;
  EXPECT_EQ(k.bus, 17);
  EXPECT_EQ(k.version, 43841);
  EXPECT_TRUE(k.properties.empty());
  EXPECT_TRUE(k.abs.empty());
  EXPECT_EQ(k.codes.at(EV_SYN), (std::vector<uint8_t>{0x13, 0x00, 0x02}));  // 0 1 4 17
  EXPECT_TRUE(k.HasCode(EV_LED, LED_SCROLLL));
  EXPECT_TRUE(k.HasCode(EV_MSC, MSC_SCAN));
  ASSERT_EQ(keyboard->recording.events.size(), 3u);
  EXPECT_EQ(keyboard->recording.events[1], (EvdevEvent{0, EV_KEY, KEY_A, 1}));

  auto past = ParseLibinputRecording(kTwoDevices, "two.yml", 2);
  ASSERT_FALSE(past);
  EXPECT_EQ(past.error().code, ErrorCode::kOutOfRange);
  EXPECT_EQ(past.error().ToString(),
            "two.yml: device 2 asked for, but the recording has 2 (numbered from 0)");

  // Without a multitouch device, the first one; a device that sent nothing
  // has an empty `events:`.
  std::string no_touch = kTwoDevices;
  no_touch.replace(no_touch.find("53, 54, 57] # EV_ABS"), 10, "54, 57, 58");
  no_touch.replace(no_touch.find("      53: [0, 1000, 0, 0, 10]\n"), 30, "      58: [0, 9, 0, 0, 0]\n");
  no_touch.resize(no_touch.rfind("  events:\n") + 10);
  auto first = ParseLibinputRecording(no_touch, "no-touch.yml");
  ASSERT_TRUE(first) << first.error().ToString();
  EXPECT_EQ(first->device_index, 0u);
  auto empty = ParseLibinputRecording(no_touch, "no-touch.yml", 1);
  ASSERT_TRUE(empty) << empty.error().ToString();
  EXPECT_TRUE(empty->recording.events.empty());
  EXPECT_EQ(empty->recording.device.abs.count(ABS_MT_PRESSURE), 1u);
}

// The small recording the error cases edit, one line at a time.
constexpr const char* kSmall =
    "version: 1\n"                       // 1
    "ndevices: 1\n"                      // 2
    "devices:\n"                         // 3
    "- node: /dev/input/event3\n"        // 4
    "  evdev:\n"                         // 5
    "    name: \"T\"\n"                  // 6
    "    id: [3, 1, 2, 1]\n"             // 7
    "    codes:\n"                       // 8
    "      0: [0, 1, 2, 3]\n"            // 9
    "      3: [53, 54]\n"                // 10
    "    absinfo:\n"                     // 11
    "      53: [0, 100, 0, 0, 10]\n"     // 12
    "      54: [0, 50, 0, 0, 10]\n"      // 13
    "    properties: [1]\n"              // 14
    "  events:\n"                        // 15
    "  - evdev:\n"                       // 16
    "    - [1, 0, 3, 53, 5]\n"           // 17
    "    - [1, 0, 0, 0, 0]\n";           // 18

// kSmall with line `line` (1-based) replaced by `text` (no newline: removed).
std::string Edit(int line, const std::string& text) {
  std::istringstream in(kSmall);
  std::string out;
  int n = 0;
  for (std::string l; std::getline(in, l);) {
    ++n;
    if (n != line) {
      out += l + "\n";
    } else if (!text.empty()) {
      out += text + "\n";
    }
  }
  return out;
}

// kSmall's first `lines` lines.
std::string Head(int lines) {
  std::string s = kSmall;
  size_t end = 0;
  for (int i = 0; i < lines; ++i) end = s.find('\n', end) + 1;
  return s.substr(0, end);
}

TEST(ParseLibinputRecording, TheSmallFixtureParses) {
  auto r = ParseLibinputRecording(kSmall, "small.yml");
  ASSERT_TRUE(r) << r.error().ToString();
  EXPECT_EQ(r->recording.events.size(), 2u);
  EXPECT_EQ(r->recording.device.abs.size(), 2u);
}

TEST(ParseLibinputRecording, LocatesEveryError) {
  struct Case {
    std::string text;
    const char* expected;  // Error::ToString()
    ErrorCode code = ErrorCode::kParse;
  } cases[] = {
      {Edit(17, "    - [1, 0, 3, 53]"),
       "bad.yml:17:7: devices[0].events[0].evdev[0]: expected an event [sec, usec, type, code, "
       "value], found 4 fields"},
      {Edit(17, "    - [1, 0, 3, 70000, 5]"),
       "bad.yml:17:17: devices[0].events[0].evdev[0]: code: 70000 is out of range (0..65535)"},
      {Edit(17, "    - [1, 0, -1, 53, 5]"),
       "bad.yml:17:14: devices[0].events[0].evdev[0]: type: -1 is out of range (0..65535)"},
      {Edit(17, "    - [1, 1000000, 3, 53, 5]"),
       "bad.yml:17:11: devices[0].events[0].evdev[0]: usec: 1000000 is out of range (0..999999)"},
      {Edit(17, "    - [1, 0, 3, 53, 2147483648]"),
       "bad.yml:17:21: devices[0].events[0].evdev[0]: value: 2147483648 is out of range "
       "(-2147483648..2147483647)"},
      {Edit(17, "    - [1, 0, 3, 53, x5]"),
       "bad.yml:17:21: devices[0].events[0].evdev[0]: value: 'x5' is not a decimal integer"},
      {Edit(18, "    - [0, 999999, 0, 0, 0]"),
       "bad.yml:18:8: devices[0].events[0].evdev[1]: time 0.999999 goes back in time"},
      {Edit(17, "    - 7"),
       "bad.yml:17:7: devices[0].events[0].evdev[0]: expected an event [sec, usec, type, code, "
       "value], found '7'"},
      {Head(15) + "  - [1, 0, 0, 0, 0]\n",
       "bad.yml:16:5: devices[0].events[0]: expected a mapping like '- evdev: [...]', found a "
       "list"},
      {Edit(7, "    id: [3, 70000, 2, 1]"),
       "bad.yml:7:13: devices[0].evdev.id: vendor: 70000 is out of range (0..65535)"},
      {Edit(7, "    id: [3, 1, 2]"),
       "bad.yml:7:9: devices[0].evdev.id: expected [bus, vendor, product, version], found 3 "
       "numbers"},
      {Edit(7, "    id: 3"), "bad.yml:7:9: devices[0].evdev.id: expected a list, found '3'"},
      {Edit(6, ""), "bad.yml:6:5: devices[0].evdev: missing key 'name'"},
      {Edit(6, "    name:"), "bad.yml:6:5: devices[0].evdev.name: expected the device name, "
                             "found nothing"},
      {Edit(7, "    name: \"U\""), "bad.yml:7:5: devices[0].evdev.name: the key appears twice"},
      {Edit(9, "      40: [0]"),
       "bad.yml:9:7: devices[0].evdev.codes: event type: 40 is out of range (0..31)"},
      {Edit(9, "      3: [0]"),
       "bad.yml:10:7: devices[0].evdev.codes: event type 3 appears twice"},
      {Edit(10, "      3: [53, 54, 768]"),
       "bad.yml:10:19: devices[0].evdev.codes.3[2]: 768 is out of range (0..767)"},
      {Edit(10, "      3: 53"), "bad.yml:10:10: devices[0].evdev.codes.3: expected a list, found "
                               "'53'"},
      {Edit(10, "      3: [53, 54, 57]"),
       "bad.yml:12:7: devices[0].evdev.absinfo: ABS code 57 is in codes but has no [min, max, "
       "fuzz, flat, resolution]"},
      {Edit(12, "      53: [0, 100, 0, 0]"),
       "bad.yml:12:11: devices[0].evdev.absinfo.53: expected [min, max, fuzz, flat, "
       "resolution], found 4 numbers"},
      {Edit(12, "      53: [100, 0, 0, 0, 0]"),
       "bad.yml:12:12: devices[0].evdev.absinfo.53: minimum 100 is above maximum 0"},
      {Edit(12, "      64: [0, 100, 0, 0, 0]"),
       "bad.yml:12:7: devices[0].evdev.absinfo: ABS code: 64 is out of range (0..63)"},
      {Edit(14, "    properties: [1, 32]"),
       "bad.yml:14:21: devices[0].evdev.properties[1]: 32 is out of range (0..31)"},
      {Edit(14, ""), "bad.yml:6:5: devices[0].evdev: missing key 'properties'"},
      {Edit(1, ""), "bad.yml:1:1: missing key 'version'"},
      {Edit(1, "version: 2"),
       "bad.yml:1:10: format version 2 is not supported (posebridge reads version 1; libinput "
       "changes the number only for incompatible formats)",
       ErrorCode::kUnsupported},
      {Edit(1, "version: one"), "bad.yml:1:10: version: 'one' is not a decimal integer"},
      {"version: 1\nndevices: 0\ndevices: []\n",
       "bad.yml:3:10: devices: expected a list of devices, found an empty list"},
      {"", "bad.yml:1:1: expected a libinput record (a YAML mapping with 'version' and "
           "'devices'), found nothing"},
      {"# libinput record\n",
       "bad.yml:1:1: expected a libinput record (a YAML mapping with 'version' and "
       "'devices'), found nothing"},
      {"- version: 1\n",
       "bad.yml:1:1: expected a libinput record (a YAML mapping with 'version' and 'devices'), "
       "found a list"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    auto r = ParseLibinputRecording(c.text, "bad.yml");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, c.code);
    EXPECT_EQ(r.error().file, "bad.yml");
    EXPECT_EQ(r.error().ToString(), c.expected);
    // The byte offset is the same place as line and column.
    int64_t line = 0, column = 0;
    LineColumnAt(c.text, r.error().byte_offset, &line, &column);
    EXPECT_EQ(line, r.error().line);
    EXPECT_EQ(column, r.error().column);
  }
  // yaml-cpp's own syntax errors come out located, not as exceptions.
  auto syntax = ParseLibinputRecording(Edit(7, "    id: [3, 1, 2, 1"), "bad.yml");
  ASSERT_FALSE(syntax);
  EXPECT_EQ(syntax.error().code, ErrorCode::kParse);
  EXPECT_GE(syntax.error().line, 7);
  EXPECT_EQ(syntax.error().message.rfind("YAML: ", 0), 0u) << syntax.error().message;

  auto missing = LoadLibinputRecording("/no/such/recording.yml");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().ToString().find("/no/such/recording.yml"), std::string::npos);
}

TEST(ParseLibinputRecording, RefusesAliasesThatStandForMoreThanTheTextHolds) {
  // The bundled example's device, then a frame anchored once and repeated
  // by alias: each "- *f" is 8 bytes standing for a frame of 40 events.
  auto example = ReadFile(testing::SourcePath("examples/two-finger-pinch.yml"));
  ASSERT_TRUE(example) << example.error().ToString();
  std::string text = *example;
  std::string frame = "  - &f\n    evdev:\n";
  for (int k = 0; k < 40; ++k) frame += "    - [  1,      0,   0,   0,       0]\n";
  text += frame;
  for (int k = 0; k < 2000; ++k) text += "  - *f\n";
  auto r = ParseLibinputRecording(text, "bomb.yml");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("YAML aliases (*name) repeat them"), std::string::npos)
      << r.error().ToString();
  EXPECT_EQ(r.error().file, "bomb.yml");
  EXPECT_GT(r.error().line, 0);
  // The same frames written out parse.
  std::string plain = text.substr(0, text.find("  - &f"));
  for (int k = 0; k < 20; ++k) plain += "  - evdev:\n" + frame.substr(frame.find("    - ["));
  auto ok = ParseLibinputRecording(plain, "plain.yml");
  EXPECT_TRUE(ok) << ok.error().ToString();
}

TEST(ParseLibinputRecording, RejectsTextThatIsNotUtf8AndSkipsAByteOrderMark) {
  std::string latin1 = Edit(6, "    name: \"Caf\xe9\"");
  auto r = ParseLibinputRecording(latin1, "latin1.yml");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().ToString(),
            "latin1.yml:6:15: not UTF-8 text: byte 0xe9 (libinput record writes UTF-8 YAML)");
  EXPECT_EQ(r.error().byte_offset, static_cast<int64_t>(latin1.find('\xe9')));
  auto nul = ParseLibinputRecording(std::string("version: 1\n\0", 12), "nul.yml");
  ASSERT_FALSE(nul);
  EXPECT_EQ(nul.error().ToString(), "nul.yml:2:1: not UTF-8 text: byte 0x00 (libinput record "
                                    "writes UTF-8 YAML)");

  const std::string bom = "\xEF\xBB\xBF" + std::string(kSmall);
  auto with_bom = ParseLibinputRecording(bom, "bom.yml");
  ASSERT_TRUE(with_bom) << with_bom.error().ToString();
  EXPECT_EQ(with_bom->recording.events.size(), 2u);
  auto bad_bom = ParseLibinputRecording("\xEF\xBB\xBF" + Edit(1, "version: 2"), "bom.yml");
  ASSERT_FALSE(bad_bom);
  EXPECT_EQ(bad_bom.error().line, 1);
  EXPECT_EQ(bad_bom.error().column, 10);
  EXPECT_EQ(bad_bom.error().byte_offset, 3 + 9);
}

TEST(ParseLibinputRecording, ReadsCrLfLineEnds) {
  std::string crlf;
  for (char c : std::string(kSmall)) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  auto r = ParseLibinputRecording(crlf, "crlf.yml");
  ASSERT_TRUE(r) << r.error().ToString();
  auto small = ParseLibinputRecording(kSmall, "small.yml");
  ASSERT_TRUE(small);
  EXPECT_EQ(r->recording.device, small->recording.device);
  EXPECT_EQ(r->recording.events, small->recording.events);

  std::string bad = crlf;
  bad.replace(bad.find("[3, 1, 2, 1]"), 12, "[3, 1, 2, x]");
  auto e = ParseLibinputRecording(bad, "crlf.yml");
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().ToString(),
            "crlf.yml:7:19: devices[0].evdev.id: version: 'x' is not a decimal integer");
  EXPECT_EQ(e.error().byte_offset, static_cast<int64_t>(bad.find("x]")));
}

TEST(SerializeLibinputRecording, WritesTheWritersLayoutThatParsesBackEqual) {
  auto r = ParseLibinputRecording(kTouchscreen, "touch.yml");
  ASSERT_TRUE(r) << r.error().ToString();
  const std::string text = SerializeLibinputRecording(r->recording, "/dev/input/event7");
  EXPECT_EQ(text.rfind("# libinput record\n", 0), 0u);
  EXPECT_NE(text.find("\nversion: 1\nndevices: 1\n"), std::string::npos);
  EXPECT_NE(text.find("\n- node: /dev/input/event7\n  evdev:\n    name: \"Test Touch \xC3\x9Cnicode\"\n"
                      "    id: [3, 9589, 516, 273]\n    codes:\n"
                      "      0: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]\n"
                      "      1: [330]\n      3: [0, 1, 47, 53, 54, 57]\n    absinfo:\n"
                      "      0: [0, 32767, 0, 0, 55]\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("    properties: [1]\n  events:\n  - evdev:\n"
                      "    - [  0,      0,   3,  57,       7]\n"),
            std::string::npos)
      << text;
  // A new `- evdev:` after every SYN_REPORT.
  EXPECT_NE(text.find("    - [  0,      0,   0,   0,       0]\n  - evdev:\n"
                      "    - [  0,   6980,   3,  47,       1]\n"),
            std::string::npos)
      << text;
  auto back = ParseLibinputRecording(text, "out.yml");
  ASSERT_TRUE(back) << back.error().ToString() << "\n" << text;
  EXPECT_EQ(back->node, "/dev/input/event7");
  EXPECT_EQ(back->libinput_version, "posebridge");
  EXPECT_EQ(back->recording.device, r->recording.device);
  EXPECT_EQ(back->recording.events, r->recording.events);

  // Names with YAML's special characters, and an odd node, survive.
  EvemuRecording odd = r->recording;
  odd.device.name = "a \"quoted\" \\ name\twith: # and \xE2\x80\xA8 and \xC2\x85 and \x01";
  auto odd_back = ParseLibinputRecording(SerializeLibinputRecording(odd, "/dev/my input: 1"),
                                         "odd.yml");
  ASSERT_TRUE(odd_back) << odd_back.error().ToString();
  EXPECT_EQ(odd_back->recording.device.name, odd.device.name);
  EXPECT_EQ(odd_back->node, "/dev/my input: 1");
  for (const char* node : {"null", "~", "", "1: 2", "- x"}) {
    auto n = ParseLibinputRecording(SerializeLibinputRecording(odd, node), "node.yml");
    ASSERT_TRUE(n) << node << ": " << n.error().ToString();
    EXPECT_EQ(n->node, node);
  }
}

// Every real evemu recording with a description, written out as
// libinput record YAML and read back: the same description (masks in
// canonical form), the same events and the same touch frames.
TEST(ParseLibinputRecording, AgreesWithTheEvemuReaderOnEveryRealRecording) {
  PB_REQUIRE_SHARED_DATA("recordings/evemu/Atmel_maXTouch_Touchscreen.desc");
  struct Case {
    const char* events;
    const char* desc;  // or nullptr: the events file has its description
  } cases[] = {
      {"Atmel_maXTouch_Touchscreen.2-fingers-touch-release.events",
       "Atmel_maXTouch_Touchscreen.desc"},
      {"EP0430M09.2-finger-scroll-down.events", "EP0430M09.desc"},
      {"N-Trig_MultiTouch.2-fingers-touch-release.events", "N-Trig_MultiTouch.desc"},
      {"Wacom_ISDv4_E6_Finger.double-center-circle.events", "Wacom_ISDv4_E6_Finger.desc"},
      {"dell_canvas_touch.evemu", nullptr},
      {"wetab.event", nullptr},
      {"Mad_Catz_Wired_Xbox_360_Controller.events", nullptr},
  };
  const std::string dir = "recordings/evemu/";
  for (const Case& c : cases) {
    SCOPED_TRACE(c.events);
    auto rec = LoadEvemu(testing::SharedDataPath(dir + c.events));
    ASSERT_TRUE(rec) << rec.error().ToString();
    if (c.desc != nullptr) {
      auto desc = LoadEvemu(testing::SharedDataPath(dir + c.desc));
      ASSERT_TRUE(desc) << desc.error().ToString();
      auto merged = MergeEvemu(std::move(*desc), std::move(*rec));
      ASSERT_TRUE(merged) << merged.error().ToString();
      rec = std::move(merged);
    }
    ASSERT_TRUE(rec->has_description);
    ASSERT_FALSE(rec->events.empty());
    const std::string yaml = SerializeLibinputRecording(*rec);
    auto back = ParseLibinputRecording(yaml, std::string(c.events) + ".yml");
    ASSERT_TRUE(back) << back.error().ToString();
    EXPECT_EQ(back->recording.device, CanonicalBitmasks(rec->device));
    EXPECT_EQ(back->recording.events, rec->events);

    MtFrameAssembler from_evemu(rec->device), from_yaml(back->recording.device);
    EXPECT_EQ(from_yaml.is_multitouch(), from_evemu.is_multitouch());
    EXPECT_EQ(from_yaml.protocol_b(), from_evemu.protocol_b());
    EXPECT_EQ(from_yaml.slots(), from_evemu.slots());
    int64_t frames = 0;
    for (size_t i = 0; i < rec->events.size(); ++i) {
      auto a = from_evemu.Feed(rec->events[i]);
      auto b = from_yaml.Feed(back->recording.events[i]);
      ASSERT_EQ(a.has_value(), b.has_value()) << "event " << i;
      if (!a) continue;
      ++frames;
      EXPECT_EQ(a->time_us, b->time_us);
      EXPECT_EQ(a->contacts, b->contacts) << "frame " << a->index;
      EXPECT_EQ(a->began, b->began);
      EXPECT_EQ(a->ended, b->ended);
      EXPECT_EQ(a->btn_touch, b->btn_touch);
      EXPECT_EQ(a->tool_fingers, b->tool_fingers);
    }
    EXPECT_GT(frames, 0);
    EXPECT_EQ(from_yaml.stats().contacts, from_evemu.stats().contacts);
  }
}

}  // namespace
}  // namespace pb
