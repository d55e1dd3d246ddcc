#include "protocols/hid/report_descriptor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "protocols/hid/descriptor_writer.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

std::vector<uint8_t> Hex(const std::string& text) {
  std::vector<uint8_t> out;
  std::istringstream in(text);
  std::string tok;
  while (in >> tok) out.push_back(static_cast<uint8_t>(std::stoul(tok, nullptr, 16)));
  return out;
}

// The report descriptor of the Wacom PenPartner, as its hid-recorder file
// (../shared/data/recordings/hid) gives it: a 3-button relative mouse in
// report 1, and vendor data in reports 2 and 0x63.
const char* kWacomPenPartner =
    "05 01 09 02 a1 01 85 01 09 01 a1 00 05 09 19 01 29 03 15 00 25 01 95 03 75 01 "
    "81 02 95 01 75 05 81 01 05 01 09 30 09 31 09 38 15 81 25 7f 75 08 95 03 81 06 "
    "95 03 81 01 c0 c0 05 0d 09 01 a1 01 85 02 a1 00 06 00 ff 09 01 15 00 26 ff 00 "
    "75 08 95 07 81 02 c0 09 01 85 63 95 07 81 02 09 01 85 02 95 01 b1 02 09 01 85 "
    "03 95 01 b1 02 c0";

TEST(ParseReportDescriptor, LaysOutTheWacomPenPartnerReports) {
  const auto bytes = Hex(kWacomPenPartner);
  ASSERT_EQ(bytes.size(), 110u);
  auto d = ParseReportDescriptor(bytes);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  EXPECT_TRUE(d->uses_report_ids);
  ASSERT_NE(d->FindReport(HidReportType::kInput, 1), nullptr);
  EXPECT_EQ(d->FindReport(HidReportType::kInput, 1)->size_bits, 56u);
  EXPECT_EQ(d->FindReport(HidReportType::kInput, 2)->wire_size(true), 8u);
  EXPECT_EQ(d->FindReport(HidReportType::kInput, 0x63)->wire_size(true), 8u);
  EXPECT_EQ(d->FindReport(HidReportType::kFeature, 2)->size_bits, 8u);
  EXPECT_EQ(d->FindReport(HidReportType::kFeature, 3)->size_bits, 8u);
  EXPECT_EQ(d->FindReport(HidReportType::kOutput, 1), nullptr);

  // Report 1: buttons (3 x 1 bit), 5 bits padding, X/Y/Wheel (3 x 8 bits).
  const HidField& buttons = d->fields[0];
  EXPECT_EQ(buttons.report_id, 1);
  EXPECT_EQ(buttons.bit_offset, 0u);
  EXPECT_EQ(buttons.count, 3u);
  EXPECT_EQ(buttons.usages, (std::vector<uint32_t>{0x90001, 0x90002, 0x90003}));
  EXPECT_TRUE(d->fields[1].is_constant());
  const HidField& xyz = d->fields[2];
  EXPECT_EQ(xyz.bit_offset, 8u);
  EXPECT_EQ(xyz.bit_size, 8u);
  EXPECT_EQ(xyz.count, 3u);
  EXPECT_TRUE(xyz.is_signed());
  EXPECT_EQ(xyz.logical_min, -127);
  EXPECT_EQ(xyz.logical_max, 127);
  EXPECT_TRUE(xyz.flags & hid::kFlagRelative);
  EXPECT_EQ(xyz.usages, (std::vector<uint32_t>{0x10030, 0x10031, 0x10038}));
  EXPECT_EQ(d->collections[static_cast<size_t>(xyz.collection)].type, hid::kCollectionPhysical);

  // Report 2: 7 unsigned vendor bytes, 0..255 (26 ff 00 is 255, not -1).
  const HidField& vendor = d->fields[4];
  EXPECT_EQ(vendor.report_id, 2);
  EXPECT_EQ(vendor.logical_max, 255);
  EXPECT_FALSE(vendor.is_signed());
  EXPECT_EQ(vendor.usages.front(), 0xFF000001u);
}

TEST(ExtractField, ReadsSignedAndUnsignedValuesAtBitOffsets) {
  auto d = ParseReportDescriptor(Hex(kWacomPenPartner));
  ASSERT_TRUE(d.has_value());
  // Buttons 1 and 3 down, X = -2, Y = 5, wheel = -127.
  const std::vector<uint8_t> payload = {0x05, 0xFE, 0x05, 0x81, 0, 0, 0};
  EXPECT_EQ(ExtractField(d->fields[0], payload, 0), 1);
  EXPECT_EQ(ExtractField(d->fields[0], payload, 1), 0);
  EXPECT_EQ(ExtractField(d->fields[0], payload, 2), 1);
  EXPECT_EQ(ExtractField(d->fields[2], payload, 0), -2);
  EXPECT_EQ(ExtractField(d->fields[2], payload, 1), 5);
  EXPECT_EQ(ExtractField(d->fields[2], payload, 2), -127);
  EXPECT_EQ(ExtractField(d->fields[2], payload, 3), std::nullopt);
  EXPECT_EQ(ExtractField(d->fields[2], std::span(payload).first(2), 1), std::nullopt);
}

TEST(InsertField, IsTheInverseOfExtractFieldAcrossByteBoundaries) {
  DescriptorWriter w;
  w.UsagePage(1).Usage(0x30).LogicalMinimum(-2000).LogicalMaximum(2000)
      .ReportSize(13).ReportCount(5).Input(hid::kFlagVariable);
  auto d = ParseReportDescriptor(w.bytes());
  ASSERT_TRUE(d.has_value());
  std::vector<uint8_t> payload(9, 0xAA);
  const int64_t values[] = {-2000, 1999, 0, -1, 1234};
  for (uint32_t i = 0; i < 5; ++i) ASSERT_TRUE(InsertField(d->fields[0], payload, i, values[i]));
  for (uint32_t i = 0; i < 5; ++i) EXPECT_EQ(ExtractField(d->fields[0], payload, i), values[i]);
  EXPECT_EQ(payload[8] & 0xFE, 0xAA & 0xFE) << "bits past the field are untouched";
}

TEST(ParseReportDescriptor, AppliesPushPopUnitsAndUnitExponents) {
  DescriptorWriter w;
  w.UsagePage(1).Usage(0x33).Unit(0x14).UnitExponent(-2).PhysicalMinimum(-18000)
      .PhysicalMaximum(18000).LogicalMinimum(-32767).LogicalMaximum(32767)
      .ReportSize(16).ReportCount(1).Push().Input(hid::kFlagVariable)
      .Unit(0x12).UnitExponent(0).Usage(0x34).Input(hid::kFlagVariable)
      .Pop().Usage(0x35).Input(hid::kFlagVariable);
  auto d = ParseReportDescriptor(w.bytes());
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  ASSERT_EQ(d->fields.size(), 3u);
  EXPECT_EQ(d->fields[0].unit_exponent, -2);
  EXPECT_EQ(d->fields[1].unit, 0x12u);
  EXPECT_EQ(d->fields[2].unit, 0x14u) << "Pop restores the pushed globals";
  EXPECT_EQ(d->fields[2].unit_exponent, -2);
  EXPECT_EQ(d->fields[2].bit_offset, 32u);
  EXPECT_NEAR(ToPhysical(d->fields[0], 32767), 180.0, 1e-9);
  EXPECT_NEAR(ToPhysical(d->fields[0], 0), 0.0, 1e-9);
  EXPECT_NEAR(*RotationToRadians(0x14, 90.0), std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(*RotationToRadians(0x12, 1.5), 1.5, 0.0);
  EXPECT_EQ(RotationToRadians(0x11, 1.0), std::nullopt) << "SI length is no angle";
}

TEST(ParseReportDescriptor, AcceptsAWholeByteUnitExponent) {
  // 0x55 0xFE: some firmware writes -2 as a signed byte, not a nibble.
  const std::vector<uint8_t> bytes = {0x05, 0x01, 0x09, 0x30, 0x55, 0xFE, 0x75, 0x08,
                                      0x95, 0x01, 0x81, 0x02};
  auto d = ParseReportDescriptor(bytes);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->fields[0].unit_exponent, -2);
}

TEST(ParseReportDescriptor, KeepsUnsigned32BitMaximumsPositive) {
  // Logical Minimum 0, Logical Maximum 0xFFFFFFFF: 4 billion, not -1.
  const std::vector<uint8_t> bytes = {0x05, 0x01, 0x09, 0x30, 0x15, 0x00, 0x27, 0xFF, 0xFF,
                                      0xFF, 0xFF, 0x75, 0x20, 0x95, 0x01, 0x81, 0x02};
  auto d = ParseReportDescriptor(bytes);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->fields[0].logical_max, 4294967295);
  EXPECT_FALSE(d->fields[0].is_signed());
  const std::vector<uint8_t> payload = {0xFF, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(ExtractField(d->fields[0], payload), 4294967295);
}

TEST(ParseReportDescriptor, SkipsLongItemsWithANote) {
  const std::vector<uint8_t> bytes = {0xFE, 0x02, 0x10, 0xAA, 0xBB, 0x05, 0x01, 0x75,
                                      0x08, 0x95, 0x01, 0x81, 0x02};
  auto d = ParseReportDescriptor(bytes);
  ASSERT_TRUE(d.has_value());
  ASSERT_EQ(d->notes.size(), 1u);
  EXPECT_NE(d->notes[0].find("long item"), std::string::npos);
  EXPECT_EQ(d->fields.size(), 1u);
}

TEST(ParseReportDescriptor, ReportsMalformedDescriptorsWithTheirOffset) {
  struct Case {
    std::vector<uint8_t> bytes;
    int64_t offset;
    const char* words;
  } cases[] = {
      {{0x05, 0x01, 0x26, 0xFF}, 2, "ends first"},
      {{0x05, 0x01, 0xC0}, 2, "End Collection without"},
      {{0xB4}, 0, "Pop without Push"},
      {{0xA1, 0x01, 0x05, 0x01}, 4, "not closed"},
      {{0x85, 0x00}, 0, "Report ID 0"},
      {{0x75, 0x40, 0x95, 0x01, 0x81, 0x02}, 4, "over 32"},
      {{0x29, 0x05}, 0, "Usage Maximum without"},
      {{0xFE, 0x05, 0x00, 0x01}, 0, "truncated long item"},
      // Hostile sizes stop at the kernel's limits instead of allocating:
      // a Report Count of 2^32 - 1 once took the fuzzer out of memory.
      {{0x09, 0x30, 0x75, 0x08, 0x97, 0xFF, 0xFF, 0xFF, 0xFF, 0x81, 0x02}, 4, "Report Count"},
      {{0x75, 0x20, 0x96, 0x00, 0x08, 0x81, 0x02, 0x81, 0x02}, 7, "grows past"},
      {{0x19, 0x00, 0x2A, 0xFF, 0xFF}, 2, "usages before one main item"},
      {{0x29, 0x01, 0x19, 0x05, 0x29, 0x01}, 0, "Usage Maximum without"},
      {{0x19, 0x05, 0x29, 0x01}, 2, "below Usage Minimum"},
      {{0xA4, 0xA4, 0xA4, 0xA4, 0xA4}, 4, "Push nests deeper"},
  };
  for (const Case& c : cases) {
    auto d = ParseReportDescriptor(c.bytes);
    ASSERT_FALSE(d.has_value()) << c.words;
    EXPECT_EQ(d.error().code, ErrorCode::kParse);
    EXPECT_EQ(d.error().byte_offset, c.offset) << c.words;
    EXPECT_NE(d.error().message.find(c.words), std::string::npos) << d.error().message;
  }
}

// Every real multitouch descriptor in ../shared/data parses, with report
// sizes that fit a byte count and a touch (digitizer) collection.
TEST(ParseReportDescriptor, ParsesEveryRealDescriptorInSharedData) {
  PB_REQUIRE_SHARED_DATA("recordings/hid-descriptors");
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(
           testing::SharedDataPath("recordings/hid-descriptors"))) {
    if (entry.path().extension() != ".hex") continue;
    ++files;
    std::ifstream in(entry.path());
    std::stringstream ss;
    ss << in.rdbuf();
    const auto bytes = Hex(ss.str());
    SCOPED_TRACE(entry.path().filename().string());
    auto d = ParseReportDescriptor(bytes);
    ASSERT_TRUE(d.has_value()) << d.error().ToString();
    EXPECT_FALSE(d->reports.empty());
    bool digitizer = false;
    for (const HidCollection& c : d->collections) {
      if ((c.usage >> 16) == hid::kPageDigitizer) digitizer = true;
    }
    EXPECT_TRUE(digitizer);
    for (const HidField& f : d->fields) EXPECT_LE(f.bit_size, 32u);
  }
  EXPECT_EQ(files, 7);
}

}  // namespace
}  // namespace pb
