#include "protocols/mapping/mapped_hid_decoder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "protocols/hid/descriptor_writer.h"
#include "protocols/mapping/hid_frame_decoder.h"
#include "tests/helpers/as5600_board.h"

namespace pb {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
using testing::kAs5600StepRad;

DeviceMapping Parse(const std::string& text) {
  auto m = ParseMappingFile(text, "test.map");
  EXPECT_TRUE(m.has_value()) << m.error().ToString();
  return m.value_or(DeviceMapping{});
}

// One 12-bit axis (Dial, logical 0..4095), no report IDs: 2-byte reports.
std::vector<uint8_t> OneDialDescriptor(int32_t logical_max = 4095) {
  DescriptorWriter w;
  w.UsagePage(hid::kPageGenericDesktop).Usage(0x04).Collection(hid::kCollectionApplication);
  w.Usage(0x37).LogicalMinimum(0).LogicalMaximum(logical_max).ReportSize(12).ReportCount(1);
  w.Input(hid::kFlagVariable);
  w.ReportSize(4).ReportCount(1).Input(hid::kFlagConstant);
  w.EndCollection();
  return w.bytes();
}

std::vector<uint8_t> DialReport(int v) {
  return {static_cast<uint8_t>(v & 0xFF), static_cast<uint8_t>((v >> 8) & 0x0F)};
}

std::string DialMapping(const std::string& extra) {
  return "version = 1\n[axis]\nusage = generic-desktop:dial\njoint = l_elbow\ndof = x\n" + extra;
}

double FeedDial(MappedHidDecoder& d, int v) {
  auto f = d.Feed(DialReport(v));
  EXPECT_TRUE(f.has_value()) << f.error().ToString();
  EXPECT_TRUE(f->has_value());
  return (*f)->dof_angles_rad.at(0);
}

TEST(MappedHidDecoder, AppliesSignZeroOffsetAndScale) {
  const DeviceMapping m =
      Parse(DialMapping("scale = 0.1\nsign = -1\nzero = 1000\noffset_deg = 7\n"));
  auto d = MappedHidDecoder::Create(OneDialDescriptor(), m);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  for (int v : {0, 999, 1000, 1001, 2500, 4095}) {
    const double expected_deg = -1.0 * (v - 1000) * 0.1 + 7.0;
    EXPECT_NEAR(FeedDial(*d, v), expected_deg * kDeg, 1e-12) << "value " << v;
  }
  EXPECT_EQ(d->stats().frames, 6u);
  EXPECT_EQ(d->stats().reports, 6u);
}

TEST(MappedHidDecoder, LayoutNamesJointsInFileOrderWithTheirDofsGrouped) {
  const DeviceMapping m = Parse(
      "version = 1\n"
      "[axis]\nusage = generic-desktop:x\njoint = l_shoulder\ndof = z\nscale = 1\n"
      "[axis]\nusage = generic-desktop:y\njoint = l_elbow\ndof = x\nscale = 1\n"
      "[axis]\nusage = generic-desktop:z\njoint = l_shoulder\ndof = x\nscale = 1\n");
  auto d = MappedHidDecoder::Create(testing::As5600Descriptor(), m);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  const PuppetLayout& l = d->layout();
  ASSERT_EQ(l.joints.size(), 2u);
  EXPECT_EQ(l.joints[0].name, "l_shoulder");
  EXPECT_EQ(l.joints[1].name, "l_elbow");
  EXPECT_EQ(l.joints[0].parent, -1);
  ASSERT_EQ(l.dofs.size(), 3u);
  EXPECT_EQ(l.joints[0].dofs, (std::vector<int>{0, 1}));
  EXPECT_EQ(l.joints[1].dofs, (std::vector<int>{2}));
  EXPECT_EQ(l.dofs[0].axis, DofAxis::kZ);
  EXPECT_EQ(l.dofs[1].axis, DofAxis::kX);
  EXPECT_EQ(l.dofs[2].axis, DofAxis::kX);
  EXPECT_TRUE(l.parts.empty());
  // X, Y, Z read 10, 20, 30 counts (1 degree each): DOFs in layout order.
  auto f = d->Feed(testing::As5600Report({10, 20, 30, 0, 0, 0}, 0));
  ASSERT_TRUE(f.has_value() && f->has_value());
  EXPECT_NEAR((*f)->dof_angles_rad[0], 10 * kDeg, 1e-12);
  EXPECT_NEAR((*f)->dof_angles_rad[1], 30 * kDeg, 1e-12);
  EXPECT_NEAR((*f)->dof_angles_rad[2], 20 * kDeg, 1e-12);
}

TEST(MappedHidDecoder, UnwrapFollowsMultipleTurnsAcrossTheBoundary) {
  const DeviceMapping m = Parse(DialMapping("scale = 360/4096\nwrap = unwrap\n"));
  auto d = MappedHidDecoder::Create(OneDialDescriptor(), m);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  // Forward three and a half turns in steps of 1000 counts (< half a turn).
  int count = 0;
  for (int64_t total = 0; total <= 3 * 4096 + 2048; total += 1000) {
    count = static_cast<int>(total % 4096);
    EXPECT_NEAR(FeedDial(*d, count), static_cast<double>(total) * kAs5600StepRad, 1e-9)
        << "total " << total;
  }
  // And back across 0 into negative turns.
  auto back = MappedHidDecoder::Create(OneDialDescriptor(), m);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR(FeedDial(*back, 10), 10 * kAs5600StepRad, 1e-12);
  EXPECT_NEAR(FeedDial(*back, 4090), -6 * kAs5600StepRad, 1e-12) << "10 -> 4090 is -16 counts";
  EXPECT_NEAR(FeedDial(*back, 2100), -1996 * kAs5600StepRad, 1e-12);
  EXPECT_NEAR(FeedDial(*back, 50), 50 * kAs5600StepRad, 1e-12)
      << "2100 -> 50 is -2050 counts, which folds to +2046";
}

TEST(MappedHidDecoder, UnwrapStartsWithinHalfATurnOfZero) {
  const DeviceMapping m = Parse(DialMapping("scale = 360/4096\nwrap = unwrap\nzero = 100\n"));
  auto d = MappedHidDecoder::Create(OneDialDescriptor(), m);
  ASSERT_TRUE(d.has_value());
  // 4000 is 196 counts below the zero across the boundary, not 3900 above.
  EXPECT_NEAR(FeedDial(*d, 4000), -196 * kAs5600StepRad, 1e-12);
  d->Reset();
  EXPECT_NEAR(FeedDial(*d, 200), 100 * kAs5600StepRad, 1e-12);
}

TEST(MappedHidDecoder, Fold180KeepsAnglesInAHalfOpenTurn) {
  const DeviceMapping m = Parse(DialMapping("scale = 360/4096\nwrap = fold180\nzero = 4000\n"));
  auto d = MappedHidDecoder::Create(OneDialDescriptor(), m);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(FeedDial(*d, 4000), 0.0, 1e-12);
  EXPECT_NEAR(FeedDial(*d, 100), 196 * kAs5600StepRad, 1e-12) << "across 4095 -> 0";
  EXPECT_NEAR(FeedDial(*d, 3900), -100 * kAs5600StepRad, 1e-12);
  // Exactly half a turn away is -180, never +180.
  EXPECT_NEAR(FeedDial(*d, (4000 + 2048) % 4096), -std::numbers::pi, 1e-12);
  for (int v = 0; v < 4096; v += 7) {
    const double a = FeedDial(*d, v);
    EXPECT_GE(a, -std::numbers::pi - 1e-12);
    EXPECT_LT(a, std::numbers::pi);
  }
  EXPECT_DOUBLE_EQ(d->layout().dofs[0].min_rad, -std::numbers::pi);
}

TEST(MappedHidDecoder, NoWrapIsLinearAndDeclaresItsRange) {
  const DeviceMapping m = Parse(DialMapping("scale = 0.05\nsign = -1\n"));
  auto d = MappedHidDecoder::Create(OneDialDescriptor(), m);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(FeedDial(*d, 4095), -4095 * 0.05 * kDeg, 1e-12);
  EXPECT_NEAR(FeedDial(*d, 0), 0.0, 1e-12) << "no unwrapping: 4095 -> 0 is a jump";
  EXPECT_NEAR(d->layout().dofs[0].min_rad, -4095 * 0.05 * kDeg, 1e-12);
  EXPECT_NEAR(d->layout().dofs[0].max_rad, 0.0, 1e-12);
}

TEST(MappedHidDecoder, PhysicalScaleUsesTheDescriptorsRotationUnit) {
  // Logical 0..4095 <-> physical -180..180 degrees (English rotation).
  DescriptorWriter w;
  w.UsagePage(hid::kPageGenericDesktop).Usage(0x04).Collection(hid::kCollectionApplication);
  w.Usage(0x37).LogicalMinimum(0).LogicalMaximum(4095);
  w.PhysicalMinimum(-180).PhysicalMaximum(180).Unit(0x14).UnitExponent(0);
  w.ReportSize(16).ReportCount(1).Input(hid::kFlagVariable);
  w.EndCollection();
  const DeviceMapping m = Parse(DialMapping("scale = physical\n"));
  auto d = MappedHidDecoder::Create(w.bytes(), m);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  auto angle = [&](int v) {
    auto f = d->Feed(std::vector<uint8_t>{static_cast<uint8_t>(v & 0xFF),
                                          static_cast<uint8_t>(v >> 8)});
    EXPECT_TRUE(f.has_value() && f->has_value());
    return (*f)->dof_angles_rad[0];
  };
  EXPECT_NEAR(angle(0), -180 * kDeg, 1e-12);
  EXPECT_NEAR(angle(4095), 180 * kDeg, 1e-12);
  EXPECT_NEAR(angle(1000), (-180 + 1000 * 360.0 / 4095) * kDeg, 1e-12);

  // Without a unit, "physical" has no meaning: an error at the scale value.
  auto no_unit = MappedHidDecoder::Create(OneDialDescriptor(), m);
  ASSERT_FALSE(no_unit.has_value());
  EXPECT_EQ(no_unit.error().line, 6);
  EXPECT_EQ(no_unit.error().column, 9);
  EXPECT_NE(no_unit.error().message.find("needs a rotation unit"), std::string::npos);
}

TEST(MappedHidDecoder, BindErrorsPointIntoTheMappingFile) {
  auto d = MappedHidDecoder::Create(
      testing::As5600Descriptor(),
      Parse(
          "version = 1\n[axis]\nusage = generic-desktop:slider\njoint = a\ndof = x\nscale = 1\n"));
  ASSERT_FALSE(d.has_value());
  EXPECT_EQ(d.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(d.error().file, "test.map");
  EXPECT_EQ(d.error().line, 3);
  EXPECT_EQ(d.error().column, 9);
  EXPECT_NE(d.error().message.find("generic-desktop:slider (0x01:0x36) is not an input"),
            std::string::npos)
      << d.error().message;
  EXPECT_NE(d.error().message.find("generic-desktop:rz (0x01:0x35) in report 1"),
            std::string::npos)
      << "lists what the device has: " << d.error().message;

  auto wrong_report = MappedHidDecoder::Create(
      testing::As5600Descriptor(),
      Parse("version = 1\n[axis]\nusage = generic-desktop:x\nreport = 2\njoint = a\ndof = x\n"
            "scale = 1\n"));
  ASSERT_FALSE(wrong_report.has_value());
  EXPECT_NE(wrong_report.error().message.find("in report 2 is not an input"), std::string::npos);

  auto no_button = MappedHidDecoder::Create(
      OneDialDescriptor(),
      Parse("version = 1\n[button]\nusage = button:1\naction = capture\n"
            "[axis]\nusage = generic-desktop:dial\njoint = a\ndof = x\nscale = 1\n"));
  ASSERT_FALSE(no_button.has_value());
  EXPECT_EQ(no_button.error().line, 3) << "the button section, not the axis";
}

TEST(MappedHidDecoder, RepeatedUsagesNeedAnInstanceOrAReport) {
  // Two sliders (usage 0x36 twice), as many joysticks have.
  DescriptorWriter w;
  w.UsagePage(hid::kPageGenericDesktop).Usage(0x04).Collection(hid::kCollectionApplication);
  w.Usage(0x36).Usage(0x36).LogicalMinimum(0).LogicalMaximum(255).ReportSize(8).ReportCount(2);
  w.Input(hid::kFlagVariable);
  w.EndCollection();
  const std::string axis = "joint = a\ndof = x\nscale = 1\n";
  auto ambiguous = MappedHidDecoder::Create(
      w.bytes(), Parse("version = 1\n[axis]\nusage = generic-desktop:slider\n" + axis));
  ASSERT_FALSE(ambiguous.has_value());
  EXPECT_EQ(ambiguous.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(ambiguous.error().message.find("occurs 2 times"), std::string::npos);
  EXPECT_NE(ambiguous.error().message.find("'instance = N'"), std::string::npos);

  auto second = MappedHidDecoder::Create(
      w.bytes(),
      Parse("version = 1\n[axis]\nusage = generic-desktop:slider\ninstance = 2\n" + axis));
  ASSERT_TRUE(second.has_value()) << second.error().ToString();
  auto f = second->Feed(std::vector<uint8_t>{11, 22});
  ASSERT_TRUE(f.has_value() && f->has_value());
  EXPECT_NEAR((*f)->dof_angles_rad[0], 22 * kDeg, 1e-12);

  auto third = MappedHidDecoder::Create(
      w.bytes(),
      Parse("version = 1\n[axis]\nusage = generic-desktop:slider\ninstance = 3\n" + axis));
  ASSERT_FALSE(third.has_value());
  EXPECT_NE(third.error().message.find("no instance 3"), std::string::npos);
}

TEST(MappedHidDecoder, BadReportsAreCountedAndChangeNothing) {
  const DeviceMapping m = Parse(DialMapping("scale = 360/4096\nwrap = unwrap\n"));
  auto d = MappedHidDecoder::Create(OneDialDescriptor(4000), m);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(FeedDial(*d, 3990), 3990 * kAs5600StepRad, 1e-12);
  // Out of the logical range 0..4000: rejected, and the unwrap state stays.
  auto bad = d->Feed(DialReport(4050));
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().code, ErrorCode::kCorrupt);
  EXPECT_EQ(d->stats().out_of_range, 1u);
  // Too short.
  EXPECT_FALSE(d->Feed(std::vector<uint8_t>{0x12}).has_value());
  EXPECT_FALSE(d->Feed(std::vector<uint8_t>{}).has_value());
  EXPECT_EQ(d->stats().malformed_reports, 2u);
  EXPECT_NEAR(FeedDial(*d, 3995), 3995 * kAs5600StepRad, 1e-12);
  EXPECT_EQ(d->stats().frames, 2u);
  EXPECT_EQ(d->stats().reports, 5u);
}

TEST(MappedHidDecoder, UnknownReportIdsAreCorrupt) {
  const DeviceMapping m = Parse(
      "version = 1\n[axis]\nusage = generic-desktop:x\njoint = a\ndof = x\nscale = 1\n");
  auto d = MappedHidDecoder::Create(testing::As5600Descriptor(), m);
  ASSERT_TRUE(d.has_value());
  std::vector<uint8_t> r = testing::As5600Report({1, 2, 3, 4, 5, 6}, 0);
  r[0] = 7;
  auto f = d->Feed(r);
  ASSERT_FALSE(f.has_value());
  EXPECT_EQ(d->stats().unknown_reports, 1u);
  // Longer than declared is accepted (some boards pad their reports).
  r = testing::As5600Report({1, 2, 3, 4, 5, 6}, 0);
  r.push_back(0);
  auto padded = d->Feed(r);
  ASSERT_TRUE(padded.has_value() && padded->has_value());
  EXPECT_NEAR((*padded)->dof_angles_rad[0], 1 * kDeg, 1e-12);
}

TEST(MappedHidDecoder, AFrameWaitsUntilEveryMappedReportWasSeen) {
  // X in report 1, Y in report 2.
  DescriptorWriter w;
  w.UsagePage(hid::kPageGenericDesktop).Usage(0x04).Collection(hid::kCollectionApplication);
  w.ReportId(1).Usage(0x30).LogicalMinimum(0).LogicalMaximum(255).ReportSize(8).ReportCount(1);
  w.Input(hid::kFlagVariable);
  w.ReportId(2).Usage(0x31).Input(hid::kFlagVariable);
  w.ReportId(3).Usage(0x32).Input(hid::kFlagVariable);
  w.EndCollection();
  const DeviceMapping m = Parse(
      "version = 1\n"
      "[axis]\nusage = generic-desktop:x\njoint = a\ndof = x\nscale = 1\n"
      "[axis]\nusage = generic-desktop:y\njoint = a\ndof = y\nscale = 1\n");
  auto d = MappedHidDecoder::Create(w.bytes(), m);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  auto f1 = d->Feed(std::vector<uint8_t>{1, 10});
  ASSERT_TRUE(f1.has_value());
  EXPECT_FALSE(f1->has_value()) << "report 2 not seen yet";
  auto f3 = d->Feed(std::vector<uint8_t>{3, 99});
  ASSERT_TRUE(f3.has_value());
  EXPECT_FALSE(f3->has_value()) << "report 3 carries nothing mapped";
  auto f2 = d->Feed(std::vector<uint8_t>{2, 20});
  ASSERT_TRUE(f2.has_value() && f2->has_value());
  EXPECT_NEAR((*f2)->dof_angles_rad[0], 10 * kDeg, 1e-12);
  EXPECT_NEAR((*f2)->dof_angles_rad[1], 20 * kDeg, 1e-12);
  auto again = d->Feed(std::vector<uint8_t>{1, 30});
  ASSERT_TRUE(again.has_value() && again->has_value());
  EXPECT_NEAR((*again)->dof_angles_rad[0], 30 * kDeg, 1e-12);
  EXPECT_NEAR((*again)->dof_angles_rad[1], 20 * kDeg, 1e-12) << "Y keeps its last value";
  EXPECT_EQ((*again)->frame_counter, 1u);
}

TEST(MappedHidDecoder, ButtonsBecomePuppetButtons) {
  const DeviceMapping m = Parse(
      "version = 1\n"
      "[axis]\nusage = generic-desktop:x\njoint = a\ndof = x\nscale = 1\n"
      "[button]\nusage = button:2\naction = capture\n"
      "[button]\nusage = button:1\naction = next-frame\n");
  auto d = MappedHidDecoder::Create(testing::As5600Descriptor(), m);
  ASSERT_TRUE(d.has_value()) << d.error().ToString();
  auto buttons = [&](uint32_t held) {
    auto f = d->Feed(testing::As5600Report({0, 0, 0, 0, 0, 0}, held));
    EXPECT_TRUE(f.has_value() && f->has_value());
    return (*f)->buttons;
  };
  EXPECT_EQ(buttons(0), 0u);
  EXPECT_EQ(buttons(2), puppet::kButtonCapture);
  EXPECT_EQ(buttons(1), puppet::kButtonNextFrame);
  EXPECT_EQ(buttons(3), puppet::kButtonCapture | puppet::kButtonNextFrame);
}

TEST(HidFrameDecoder, PicksTheProfileOrTheMapping) {
  auto profile = HidFrameDecoder::Create(testing::As5600Descriptor(), nullptr);
  ASSERT_FALSE(profile.has_value());
  EXPECT_EQ(profile.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(profile.error().message.find("not a posebridge puppet"), std::string::npos);

  auto mapping = LoadMappingFile(std::string(PB_SOURCE_DIR) + "/examples/as5600-six-axis.map");
  ASSERT_TRUE(mapping.has_value()) << mapping.error().ToString();
  auto mapped = HidFrameDecoder::Create(testing::As5600Descriptor(), &*mapping);
  ASSERT_TRUE(mapped.has_value()) << mapped.error().ToString();
  EXPECT_TRUE(mapped->is_mapped());
  EXPECT_TRUE(mapped->directory_complete());
  EXPECT_EQ(mapped->directory_generation(), 1u);
  EXPECT_EQ(mapped->layout().joints.size(), 3u);
  EXPECT_EQ(mapped->layout().dofs.size(), 6u);
  auto f = mapped->Feed(testing::As5600Report({1024, 4000, 2048, 300, 3500, 2048}, 1));
  ASSERT_TRUE(f.has_value() && f->has_value());
  const std::vector<double> rest = {0, 0, 0, 0, 0, 5 * kDeg};
  for (size_t i = 0; i < rest.size(); ++i) {
    EXPECT_NEAR((*f)->dof_angles_rad[i], rest[i], 1e-12) << "DOF " << i;
  }
  EXPECT_EQ((*f)->buttons, puppet::kButtonCapture);
  EXPECT_EQ(mapped->stats().frames, 1u);
}

}  // namespace
}  // namespace pb
