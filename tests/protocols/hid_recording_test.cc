// tests/protocols/hid_recording_test.cc: hid-recorder text files.
#include "protocols/hid/hid_recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core/io/file.h"
#include "protocols/hid/report_descriptor.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr char kWacom[] = "recordings/hid/Wacom_PenPartner.hidrecord.txt";

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    const size_t end = nl == std::string::npos ? text.size() : nl;
    lines.push_back(text.substr(pos, end - pos));
    pos = end + 1;
  }
  return lines;
}

HidRecording MustParse(const std::string& text) {
  auto parsed = ParseHidRecording(text, "mem.txt");
  EXPECT_TRUE(parsed.has_value()) << (parsed ? "" : parsed.error().ToString());
  return parsed ? *parsed : HidRecording{};
}

// The text as a recording built in code (no preserved layout) would write it.
std::string Regenerated(HidRecording recording) {
  recording.source = nullptr;
  return SerializeHidRecording(recording);
}

TEST(HidRecording, WacomPenPartnerParses) {
  PB_REQUIRE_SHARED_DATA(kWacom);
  auto loaded = LoadHidRecording(testing::SharedDataPath(kWacom));
  ASSERT_TRUE(loaded) << loaded.error().ToString();
  ASSERT_EQ(loaded->devices.size(), 1u);
  const HidRecordedDevice& d = loaded->devices[0];
  EXPECT_EQ(d.device_number, 0);
  EXPECT_EQ(d.name, "WACOM FT-0203-UV1.4-2");
  EXPECT_EQ(d.phys, "usb-0000:00:1d.0-1.8/input0");
  EXPECT_EQ(d.bus, 3);
  EXPECT_EQ(d.vendor_id, 0x056a);
  EXPECT_EQ(d.product_id, 0x0061);
  ASSERT_EQ(d.report_descriptor.size(), 110u);
  EXPECT_EQ(d.report_descriptor[0], 0x05);
  EXPECT_EQ(d.report_descriptor[1], 0x01);
  EXPECT_EQ(d.report_descriptor[7], 0x01);  // 85 01: Report ID (1)
  EXPECT_EQ(d.report_descriptor.back(), 0xc0);

  ASSERT_EQ(d.reports.size(), 874u);
  const auto with_id = [&](uint8_t id) {
    return std::count_if(d.reports.begin(), d.reports.end(),
                         [id](const HidRecordedReport& r) { return r.bytes[0] == id; });
  };
  EXPECT_EQ(with_id(0x02), 757);
  EXPECT_EQ(with_id(0x63), 117);
  for (const HidRecordedReport& r : d.reports) ASSERT_EQ(r.bytes.size(), 8u);

  EXPECT_EQ(d.reports.front().time_us, 0);
  EXPECT_EQ(d.reports.front().bytes, (std::vector<uint8_t>{0x63, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(d.reports[1].time_us, 7978);
  EXPECT_EQ(d.reports[8].time_us, 67830);  // E: 0.067830 8 02 90 e0 04 4c 04 00 00
  EXPECT_EQ(d.reports[8].bytes,
            (std::vector<uint8_t>{0x02, 0x90, 0xe0, 0x04, 0x4c, 0x04, 0x00, 0x00}));
  EXPECT_EQ(d.reports.back().time_us, 12'687'850);
  EXPECT_EQ(d.reports.back().bytes, (std::vector<uint8_t>{0x02, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(ValidateHidRecording(*loaded));
}

// Each recorded report decodes against the recording's own descriptor: its
// report ID is declared, its length is what the descriptor lays out, and
// every field extracts within its logical range.
TEST(HidRecording, WacomReportsDecodeAgainstTheirOwnDescriptor) {
  PB_REQUIRE_SHARED_DATA(kWacom);
  auto loaded = LoadHidRecording(testing::SharedDataPath(kWacom));
  ASSERT_TRUE(loaded) << loaded.error().ToString();
  const HidRecordedDevice& d = loaded->devices[0];
  auto desc = ParseReportDescriptor(d.report_descriptor);
  ASSERT_TRUE(desc) << desc.error().ToString();
  ASSERT_TRUE(desc->uses_report_ids);
  std::map<uint8_t, int> decoded;
  for (const HidRecordedReport& r : d.reports) {
    const HidReportInfo* info = desc->FindReport(HidReportType::kInput, r.bytes[0]);
    ASSERT_NE(info, nullptr) << "report ID " << int{r.bytes[0]};
    ASSERT_EQ(info->wire_size(true), r.bytes.size());
    const std::span<const uint8_t> payload(r.bytes.data() + 1, r.bytes.size() - 1);
    int fields = 0;
    for (const HidField& f : desc->fields) {
      if (f.type != HidReportType::kInput || f.report_id != r.bytes[0] || f.is_constant()) {
        continue;
      }
      for (uint32_t i = 0; i < f.count; ++i) {
        const std::optional<int64_t> v = ExtractField(f, payload, i);
        ASSERT_TRUE(v.has_value());
        EXPECT_GE(*v, f.logical_min);
        EXPECT_LE(*v, f.logical_max);
      }
      ++fields;
    }
    EXPECT_GT(fields, 0);
    ++decoded[r.bytes[0]];
  }
  EXPECT_EQ(decoded[0x02], 757);
  EXPECT_EQ(decoded[0x63], 117);
}

TEST(HidRecording, WacomRoundTripsByteForByte) {
  PB_REQUIRE_SHARED_DATA(kWacom);
  auto text = ReadFile(testing::SharedDataPath(kWacom));
  ASSERT_TRUE(text);
  const HidRecording recording = MustParse(*text);
  EXPECT_EQ(SerializeHidRecording(recording), *text);

  // A copy is unchanged too; and the old C recorder's style (D: 0 again
  // before the first event, unpadded seconds, "I: 3 056a 0061") is exactly
  // what the writer regenerates when something changes.
  HidRecording copy = recording;
  EXPECT_EQ(SerializeHidRecording(copy), *text);
  copy.devices[0].reports[100].bytes[3] ^= 0xff;
  const std::vector<std::string> before = SplitLines(*text);
  const std::vector<std::string> after = SplitLines(SerializeHidRecording(copy));
  ASSERT_EQ(after.size(), before.size());
  const size_t changed = 6 + 100;  // D, R, N, P, I, D, then the E: lines
  for (size_t i = 0; i < before.size(); ++i) {
    if (i == changed) {
      EXPECT_NE(after[i], before[i]);
    } else {
      EXPECT_EQ(after[i], before[i]) << "line " << i + 1;
    }
  }
  EXPECT_EQ(MustParse(SerializeHidRecording(copy)), copy);
}

HidRecording TwoDevices() {
  HidRecordedDevice puppet;
  puppet.device_number = 0;
  puppet.name = "posebridge puppet";
  puppet.phys = "usb-0000:00:14.0-1/input0";
  puppet.bus = 3;
  puppet.vendor_id = 0x1209;
  puppet.product_id = 0x0001;
  puppet.report_descriptor = {0x06, 0x00, 0xff, 0x09, 0x01, 0xa1, 0x01, 0x85,
                              0x01, 0x75, 0x08, 0x95, 0x02, 0x81, 0x02, 0xc0};
  puppet.reports = {{0, {0x01, 0x10, 0x20}},
                    {1500, {0x01, 0x11, 0x21}},
                    {2'000'250, {0x01, 0xff, 0x00}}};
  HidRecordedDevice touch;
  touch.device_number = 1;
  touch.name = "touch";
  touch.bus = 0x18;
  touch.vendor_id = 0x04f3;
  touch.product_id = 0x2bb1;
  touch.report_descriptor = {0x05, 0x0d, 0x09, 0x04, 0xa1, 0x01, 0xc0};
  touch.reports = {{1000, {0x02, 0x01}}, {1500, {0x02, 0x00}}};
  return HidRecording{.devices = {puppet, touch}};
}

TEST(HidRecording, BuiltInCodeWritesHidRecorderStyle) {
  const HidRecording recording = TwoDevices();
  ASSERT_TRUE(ValidateHidRecording(recording));
  const std::string text = SerializeHidRecording(recording);
  EXPECT_EQ(text,
            "D: 0\n"
            "R: 16 06 00 ff 09 01 a1 01 85 01 75 08 95 02 81 02 c0\n"
            "N: posebridge puppet\n"
            "P: usb-0000:00:14.0-1/input0\n"
            "I: 3 1209 0001\n"
            "D: 1\n"
            "R: 7 05 0d 09 04 a1 01 c0\n"
            "N: touch\n"
            "P: \n"
            "I: 18 04f3 2bb1\n"
            "D: 0\n"
            "E: 000000.000000 3 01 10 20\n"
            "D: 1\n"
            "E: 000000.001000 2 02 01\n"
            "D: 0\n"
            "E: 000000.001500 3 01 11 21\n"  // a tie goes to the earlier device
            "D: 1\n"
            "E: 000000.001500 2 02 00\n"
            "D: 0\n"
            "E: 000002.000250 3 01 ff 00\n");
  const HidRecording back = MustParse(text);
  EXPECT_EQ(back, recording);
  EXPECT_EQ(SerializeHidRecording(back), text);
}

TEST(HidRecording, SingleDeviceWithoutReports) {
  HidRecordedDevice d;
  d.name = "x";
  d.report_descriptor = {0xc0};
  const HidRecording recording{.devices = {d}};
  EXPECT_EQ(SerializeHidRecording(recording), "D: 0\nR: 1 c0\nN: x\nP: \nI: 3 0000 0000\n");
  EXPECT_EQ(MustParse(SerializeHidRecording(recording)), recording);
}

// What the current hid-recorder (hidutils/hid-recorder) writes: comments,
// zero-padded seconds, a trailing space after the bytes, no P:, unpadded
// I: fields, and HID-BPF "B:" lines that hid-replay skips.
constexpr char kRustStyle[] =
    "# Test Mouse\n"
    "# Report descriptor length: 3 bytes\n"
    "# 0x05, 0x01,                    // Usage Page (Generic Desktop)        0\n"
    "R: 3 05 01 c0\n"
    "N: Test Mouse\n"
    "I: 3 45e 7a5\n"
    "##############################################################################\n"
    "# Recorded events below in format:\n"
    "# E: <seconds>.<microseconds> <length-in-bytes> [bytes ...]\n"
    "#\n"
    "# Current time: 10:00:00\n"
    "E: 000000.000000 4 01 00 00 00 \n"
    "B: 000000.000010 4 01 00 00 00 \n"
    "\n"
    "E: 000001.250000 4 01 02 FE 00 \n";

TEST(HidRecording, ReadsCurrentHidRecorderOutput) {
  const HidRecording recording = MustParse(kRustStyle);
  ASSERT_EQ(recording.devices.size(), 1u);
  const HidRecordedDevice& d = recording.devices[0];
  EXPECT_EQ(d.device_number, 0);
  EXPECT_EQ(d.name, "Test Mouse");
  EXPECT_EQ(d.phys, "");
  EXPECT_EQ(d.vendor_id, 0x045e);
  EXPECT_EQ(d.product_id, 0x07a5);
  ASSERT_EQ(d.reports.size(), 2u);
  EXPECT_EQ(d.reports[1].time_us, 1'250'000);
  EXPECT_EQ(d.reports[1].bytes, (std::vector<uint8_t>{0x01, 0x02, 0xfe, 0x00}));
  EXPECT_EQ(SerializeHidRecording(recording), kRustStyle);
}

TEST(HidRecording, ModifiedRecordingIsRegeneratedInTheSourceStyle) {
  HidRecording recording = MustParse(kRustStyle);
  recording.devices[0].reports.pop_back();
  recording.devices[0].reports.push_back({12'000'001, {0xaa}});
  const std::string text = SerializeHidRecording(recording);
  EXPECT_EQ(text,
            "D: 0\n"
            "R: 3 05 01 c0\n"
            "N: Test Mouse\n"
            "P: \n"
            "I: 3 045e 07a5\n"
            "D: 0\n"
            "E: 000000.000000 4 01 00 00 00\n"
            "E: 000012.000001 1 aa\n");
  EXPECT_EQ(MustParse(text), recording);
}

TEST(HidRecording, SeveralDevicesInOneFile) {
  const std::string text =
      "D: 0\nR: 1 c0\nN: first\nP: p0\nI: 3 1 2\n"
      "D: 1\nR: 2 05 c0\nN: second\nP: p1\nI: 5 3 4\n"
      "D: 1\nE: 0.000001 1 11\nD: 0\nE: 0.000002 1 01\nE: 0.000003 1 02\n"
      "D: 1\nE: 0.000004 1 12\n";
  const HidRecording recording = MustParse(text);
  ASSERT_EQ(recording.devices.size(), 2u);
  EXPECT_EQ(recording.devices[0].name, "first");
  EXPECT_EQ(recording.devices[1].name, "second");
  EXPECT_EQ(recording.devices[1].bus, 5);
  ASSERT_EQ(recording.devices[0].reports.size(), 2u);
  ASSERT_EQ(recording.devices[1].reports.size(), 2u);
  EXPECT_EQ(recording.devices[1].reports[1].time_us, 4);
  EXPECT_EQ(SerializeHidRecording(recording), text);
  EXPECT_EQ(MustParse(Regenerated(recording)), recording);
}

TEST(HidRecording, TimesGoingBackwardsAreKeptAsWritten) {
  const HidRecording recording = MustParse("R: 1 c0\nE: 5.000010 1 01\nE: 5.000005 1 02\n");
  ASSERT_EQ(recording.devices[0].reports.size(), 2u);
  EXPECT_EQ(recording.devices[0].reports[0].time_us, 5'000'010);
  EXPECT_EQ(recording.devices[0].reports[1].time_us, 5'000'005);
  const HidRecording back = MustParse(Regenerated(recording));
  EXPECT_EQ(back, recording);
}

TEST(HidRecording, CrLfLineEndings) {
  const std::string text = "D: 0\r\nR: 1 c0\r\nN: crlf\r\nE: 0.000001 1 01\r\n";
  HidRecording recording = MustParse(text);
  EXPECT_EQ(recording.devices[0].name, "crlf");
  EXPECT_EQ(SerializeHidRecording(recording), text);
  recording.devices[0].name = "changed";
  EXPECT_EQ(SerializeHidRecording(recording),
            "D: 0\r\nR: 1 c0\r\nN: changed\r\nP: \r\nI: 3 0000 0000\r\nD: 0\r\n"
            "E: 0.000001 1 01\r\n");
}

struct ErrorCase {
  const char* text;
  int64_t line;
  int64_t column;
  const char* message;
};

TEST(HidRecording, ErrorsSayWhereAndWhat) {
  const ErrorCase cases[] = {
      {"R: 2 05 zz\n", 1, 9, "bad hex byte 'zz': want two hex digits"},
      {"R: 2 05 1\n", 1, 9, "bad hex byte '1'"},
      {"R: 3 05 01\n", 1, 4,
       "length mismatch: report descriptor declares 3 bytes but 2 follow"},
      {"R: 0\n", 1, 4, "empty report descriptor"},
      {"R: x 05\n", 1, 4, "bad report descriptor length 'x'"},
      {"R:5 05\n", 1, 3, "expected a space after 'R:'"},
      {"D: 0\nE: 0.000000 1 01\n", 2, 1, "E: line for device 0 before its R: line"},
      {"R: 1 c0\nD: 2\nE: 0.000000 1 01\n", 3, 1, "E: line for device 2 before its R: line"},
      {"R: 1 c0\nE: 0.5 1 01\n", 2, 4, "bad timestamp '0.5'"},
      {"R: 1 c0\nE: 1 1 01\n", 2, 4, "bad timestamp '1'"},
      {"R: 1 c0\nE: -1.000000 1 01\n", 2, 4, "bad timestamp '-1.000000'"},
      {"R: 1 c0\nE: 1234567890123.000000 1 01\n", 2, 4, "bad timestamp"},
      {"R: 1 c0\nE: 0.000000 2 01\n", 2, 13,
       "length mismatch: report declares 2 bytes but 1 follow"},
      {"R: 1 c0\nE: 0.000000 0\n", 2, 13, "empty report"},
      {"R: 1 c0\nE: 0.000000\n", 2, 12, "missing report length"},
      {"R: 1 c0\nE: 0.000000 1 01 g0\n", 2, 18, "bad hex byte 'g0'"},
      {"R: 1 c0\nhello world\n", 2, 1, "not a hid-recorder line"},
      {"R: 1 c0\n  E: 0.000000 1 01\n", 2, 1, "line starts with whitespace"},
      {"R: 1 c0\nI: 3 056a\n", 2, 10, "missing product ID"},
      {"R: 1 c0\nI: 3 0x56a 0061\n", 2, 6, "bad vendor ID '0x56a'"},
      {"R: 1 c0\nI: 3 10000 0061\n", 2, 6, "vendor ID '10000' is out of range"},
      {"R: 1 c0\nI: 3 1 2 4\n", 2, 10, "unexpected '4' after the product ID"},
      {"R: 1 c0\nR: 1 c0\n", 2, 1, "second R: line for device 0 (the first is on line 1)"},
      {"R: 1 c0\nN: a\nN: b\n", 3, 1, "second N: line for device 0 (the first is on line 2)"},
      {"R: 1 c0\nN: a\rb\n", 2, 5, "carriage return inside the name"},
      {"D: x\n", 1, 4, "bad device number 'x'"},
      {"D: -1\n", 1, 4, "bad device number '-1'"},
      {"D: 99999999999\n", 1, 4, "bad device number"},
      {"D: 1 2\n", 1, 6, "unexpected '2' after the device number"},
      {"D:\n", 1, 3, "D: needs a device number"},
      {"", 1, 1, "no R: line"},
      {"# only a comment\n\n", 1, 1, "no R: line"},
      {"R: 1 c0\nD: 1\nN: orphan\n", 3, 1, "device 1 has no R: line"},
      {"R: 1 c0\nE: 0.000000 1 \x01\x02\n", 2, 15, "bad hex byte '\\x01\\x02'"},
  };
  for (const ErrorCase& c : cases) {
    SCOPED_TRACE(c.text);
    auto parsed = ParseHidRecording(c.text, "mem.txt");
    ASSERT_FALSE(parsed.has_value());
    const Error& e = parsed.error();
    EXPECT_EQ(e.code, ErrorCode::kParse);
    EXPECT_EQ(e.file, "mem.txt");
    EXPECT_EQ(e.line, c.line);
    EXPECT_EQ(e.column, c.column);
    EXPECT_NE(e.message.find(c.message), std::string::npos) << e.message;
  }
}

TEST(HidRecording, ErrorToStringAndByteOffset) {
  auto parsed = ParseHidRecording("R: 1 c0\nE: 0.5 1 01\n", "session.hid");
  ASSERT_FALSE(parsed);
  EXPECT_EQ(parsed.error().byte_offset, 11);
  EXPECT_EQ(parsed.error().ToString().rfind("session.hid:2:4: bad timestamp '0.5'", 0), 0u)
      << parsed.error().ToString();
}

TEST(HidRecording, ValidateRejectsWhatCannotRoundTrip) {
  const auto invalid = [](auto mutate) {
    HidRecording r = TwoDevices();
    mutate(r);
    auto ok = ValidateHidRecording(r);
    return ok ? std::string("(valid)") : ok.error().message;
  };
  EXPECT_NE(invalid([](HidRecording& r) { r.devices[1].device_number = 0; })
                .find("device number used twice"),
            std::string::npos);
  EXPECT_NE(invalid([](HidRecording& r) { r.devices[0].device_number = -1; }).find("negative"),
            std::string::npos);
  EXPECT_NE(invalid([](HidRecording& r) { r.devices[0].name = "a\nb"; }).find("name contains"),
            std::string::npos);
  EXPECT_NE(invalid([](HidRecording& r) { r.devices[0].phys = "a\r"; }).find("phys contains"),
            std::string::npos);
  EXPECT_NE(invalid([](HidRecording& r) { r.devices[1].report_descriptor.clear(); })
                .find("empty report descriptor"),
            std::string::npos);
  EXPECT_NE(invalid([](HidRecording& r) { r.devices[0].reports[2].bytes.clear(); })
                .find("device 0 (index 0): report 2: empty report"),
            std::string::npos);
  EXPECT_NE(invalid([](HidRecording& r) { r.devices[0].reports[0].time_us = -1; })
                .find("outside"),
            std::string::npos);
}

TEST(HidRecording, SaveAndLoad) {
  const std::string dir = testing::TempDir("hid-save");
  const std::string path = dir + "/session.hid";
  ASSERT_TRUE(SaveHidRecording(path, TwoDevices()));
  auto loaded = LoadHidRecording(path);
  ASSERT_TRUE(loaded) << loaded.error().ToString();
  EXPECT_EQ(*loaded, TwoDevices());
  EXPECT_EQ(*ReadFile(path), SerializeHidRecording(TwoDevices()));

  auto missing = LoadHidRecording(dir + "/nope.hid");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);

  ASSERT_TRUE(WriteFileAtomic(dir + "/bad.hid", "R: 1 c0\nE: x\n"));
  auto bad = LoadHidRecording(dir + "/bad.hid");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().file, dir + "/bad.hid");
  EXPECT_EQ(bad.error().line, 2);
}

TEST(HidRecording, SaveIsAtomic) {
  namespace fs = std::filesystem;
  const std::string dir = testing::TempDir("hid-atomic");
  const std::string path = dir + "/session.hid";
  const std::string old_text = "D: 0\nR: 1 c0\n";
  ASSERT_TRUE(WriteFileAtomic(path, old_text));

  // An invalid recording is refused before anything is written.
  HidRecording invalid = TwoDevices();
  invalid.devices[0].report_descriptor.clear();
  auto refused = SaveHidRecording(path, invalid);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(refused.error().file, path);
  EXPECT_EQ(*ReadFile(path), old_text);

  // A directory that does not exist.
  auto no_dir = SaveHidRecording(dir + "/missing/session.hid", TwoDevices());
  ASSERT_FALSE(no_dir);
  EXPECT_EQ(no_dir.error().code, ErrorCode::kIo);
  EXPECT_FALSE(fs::exists(dir + "/missing"));

  // The destination is a (non-empty) directory: the rename fails, and
  // neither the directory nor the neighbouring file changes.
  fs::create_directories(dir + "/taken");
  ASSERT_TRUE(WriteFileAtomic(dir + "/taken/keep", "keep"));
  auto taken = SaveHidRecording(dir + "/taken", TwoDevices());
  ASSERT_FALSE(taken);
  EXPECT_EQ(*ReadFile(dir + "/taken/keep"), "keep");
  EXPECT_EQ(*ReadFile(path), old_text);
  size_t entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2u) << "a temporary file was left behind";

  // A read-only directory (root may write anyway, so only checked for others).
  if (geteuid() != 0) {
    fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
    auto read_only = SaveHidRecording(path, TwoDevices());
    fs::permissions(dir, fs::perms::owner_all);
    ASSERT_FALSE(read_only);
    EXPECT_EQ(*ReadFile(path), old_text);
  }
}

// The fuzz target's invariants, on deterministic mutations of real files.
TEST(HidRecording, MutatedInputNeverBreaksTheRoundTrip) {
  std::vector<std::string> seeds = {kRustStyle, SerializeHidRecording(TwoDevices())};
  auto wacom = ReadFile(testing::SharedDataPath(kWacom));
  if (wacom) seeds.push_back(wacom->substr(0, 4000));
  std::mt19937 rng(1234);
  const std::string alphabet = "DRNPIEB:#. 0123456789abcdefxz\n\r\t-";
  int parsed_ok = 0;
  for (int iteration = 0; iteration < 3000; ++iteration) {
    std::string text = seeds[static_cast<size_t>(iteration) % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0: text[at] = alphabet[rng() % alphabet.size()]; break;
        case 1: text.erase(at, 1 + rng() % 8); break;
        default: text.insert(at, 1, static_cast<char>(rng() % 256)); break;
      }
    }
    auto parsed = ParseHidRecording(text, "fuzz");
    if (!parsed) {
      EXPECT_GE(parsed.error().line, 1);
      EXPECT_GE(parsed.error().column, 1);
      continue;
    }
    ++parsed_ok;
    ASSERT_TRUE(ValidateHidRecording(*parsed)) << text;
    ASSERT_EQ(SerializeHidRecording(*parsed), text);
    const std::string regenerated = Regenerated(*parsed);
    auto again = ParseHidRecording(regenerated, "regenerated");
    ASSERT_TRUE(again) << again.error().ToString() << "\n" << regenerated;
    ASSERT_EQ(*again, *parsed) << text;
  }
  EXPECT_GT(parsed_ok, 100);  // the mutations do reach the success path
}

}  // namespace
}  // namespace pb
