#include "protocols/mapping/mapping_file.h"

#include <gtest/gtest.h>

#include <string>

#include "core/skeleton/default_humanoid.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

constexpr const char* kMinimal =
    "version = 1\n"
    "[axis]\n"
    "usage = generic-desktop:rx\n"
    "joint = l_elbow\n"
    "dof = x\n"
    "scale = 360/4096\n";

TEST(MappingFile, TheShippedExampleParses) {
  auto m = LoadMappingFile(testing::SourcePath("examples/as5600-six-axis.map"));
  ASSERT_TRUE(m.has_value()) << m.error().ToString();
  EXPECT_EQ(m->vendor_id, 0x1209);
  EXPECT_EQ(m->product_id, 0x0002);
  EXPECT_EQ(m->name, "posebridge AS5600 arm");
  ASSERT_EQ(m->axes.size(), 6u);
  const uint32_t expected_usages[] = {0x30, 0x31, 0x32, 0x33, 0x34, 0x35};
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(m->axes[i].usage.usage, HidUsage(hid::kPageGenericDesktop,
                                               static_cast<uint16_t>(expected_usages[i])));
    ASSERT_TRUE(m->axes[i].scale_deg_per_unit.has_value());
    EXPECT_DOUBLE_EQ(*m->axes[i].scale_deg_per_unit, 360.0 / 4096.0);
  }
  EXPECT_EQ(m->axes[1].joint, "l_shoulder");
  EXPECT_EQ(m->axes[1].axis, DofAxis::kY);
  EXPECT_EQ(m->axes[1].sign, -1);
  EXPECT_EQ(m->axes[1].zero, 4000);
  EXPECT_EQ(m->axes[1].wrap, MappingWrap::kUnwrap);
  EXPECT_EQ(m->axes[0].wrap, MappingWrap::kFold180);
  EXPECT_DOUBLE_EQ(m->axes[5].offset_deg, 5.0);
  ASSERT_EQ(m->buttons.size(), 2u);
  EXPECT_EQ(m->buttons[0].button_bit, puppet::kButtonCapture);
  EXPECT_EQ(m->buttons[1].button_bit, puppet::kButtonUndo);
  EXPECT_EQ(m->buttons[0].usage.usage, HidUsage(hid::kPageButton, 1));
  EXPECT_TRUE(CheckMappingJoints(*m, DefaultHumanoid()).has_value());
  EXPECT_TRUE(m->MatchesDevice(0x1209, 0x0002, "posebridge AS5600 arm"));
  EXPECT_FALSE(m->MatchesDevice(0x1209, 0x0003, "posebridge AS5600 arm"));
  EXPECT_FALSE(m->MatchesDevice(0x1209, 0x0002, "another board"));
}

TEST(MappingFile, DefaultsAndNumericForms) {
  auto m = ParseMappingFile(
      "; a comment\r\n"
      "version = 1\r\n"
      "[AXIS]\r\n"
      "  usage = 0x01:0x33   # Rx\r\n"
      "  report = 2\r\n"
      "  instance = 1\r\n"
      "  joint = l_elbow\r\n"
      "  dof = X\r\n"
      "  scale = physical\r\n"
      "[axis]\r\n"
      "usage = 0xff00:7\r\n"
      "joint = head\r\n"
      "dof = y\r\n"
      "scale = -0.5\r\n"
      "offset_deg = -12.5\r\n"
      "zero = -0x10\r\n",
      "m.map");
  ASSERT_TRUE(m.has_value()) << m.error().ToString();
  ASSERT_EQ(m->axes.size(), 2u);
  const AxisMapping& a = m->axes[0];
  EXPECT_EQ(a.usage.usage, HidUsage(0x01, 0x33));
  EXPECT_EQ(a.usage.report_id, 2);
  EXPECT_EQ(a.usage.instance, 1);
  EXPECT_EQ(a.sign, 1);
  EXPECT_FALSE(a.zero.has_value());
  EXPECT_EQ(a.offset_deg, 0.0);
  EXPECT_FALSE(a.scale_deg_per_unit.has_value()) << "physical";
  EXPECT_EQ(a.wrap, MappingWrap::kNone);
  EXPECT_EQ(a.usage.pos.line, 4);
  EXPECT_EQ(a.usage.pos.column, 11);
  const AxisMapping& b = m->axes[1];
  EXPECT_EQ(b.usage.usage, HidUsage(0xFF00, 7));
  EXPECT_EQ(b.usage.instance, 0);
  EXPECT_DOUBLE_EQ(*b.scale_deg_per_unit, -0.5);
  EXPECT_DOUBLE_EQ(b.offset_deg, -12.5);
  EXPECT_EQ(b.zero, -16);
  EXPECT_FALSE(m->vendor_id.has_value());
  EXPECT_TRUE(m->MatchesDevice(0x1234, 0x5678, "anything")) << "no [device]: any device";
}

struct BadCase {
  std::string text;
  int64_t line, column;
  std::string message_part;
};

std::string WithAxis(const std::string& axis_lines) {
  return std::string("version = 1\n[axis]\n") + axis_lines;
}

TEST(MappingFile, ErrorsNameLineAndColumn) {
  const std::string ok_axis = "usage = generic-desktop:x\njoint = l_elbow\ndof = x\nscale = 1\n";
  const std::vector<BadCase> cases = {
      {"[axis]\n" + ok_axis, 1, 1, "missing 'version = 1'"},
      {"version = 2\n[axis]\n" + ok_axis, 1, 11, "version 2 is not supported"},
      {"version = 1\n" + ok_axis, 2, 1, "unknown key 'usage' in the top of the file"},
      {"version = 1\n", 1, 1, "no [axis] section"},
      {"version = 1\n[axes]\n", 2, 2, "unknown section [axes]"},
      {"version = 1\n[axis\n", 2, 1, "closing ']'"},
      {"version = 1\n[axis] x\n", 2, 8, "unexpected text"},
      {"version = 1\njunk\n", 2, 1, "expected 'key = value'"},
      {"version = 1\n = 3\n", 2, 2, "key is missing"},
      {WithAxis("usage =\n"), 3, 8, "'usage' needs a value"},
      {WithAxis("usage = # only a comment\n"), 3, 9, "'usage' needs a value"},
      {WithAxis("colour = red\n"), 3, 1, "unknown key 'colour' in [axis]"},
      {WithAxis(ok_axis + "dof = y\n"), 7, 1, "'dof' is given twice"},
      {WithAxis("joint = l_elbow\ndof = x\nscale = 1\n"), 2, 1, "[axis] needs 'usage = ...'"},
      {WithAxis("usage = generic-desktop:x\ndof = x\nscale = 1\n"), 2, 1, "needs 'joint"},
      {WithAxis("usage = generic-desktop:x\njoint = a\ndof = x\n"), 2, 1, "needs 'scale"},
      {WithAxis("usage = generic-desktop:q\njoint = a\ndof = x\nscale = 1\n"), 3, 25,
       "unknown usage 'q'"},
      {WithAxis("usage = gamepad:x\njoint = a\ndof = x\nscale = 1\n"), 3, 9,
       "unknown usage page 'gamepad'"},
      {WithAxis("usage = x\njoint = a\ndof = x\nscale = 1\n"), 3, 9, "PAGE:USAGE"},
      {WithAxis(ok_axis + "report = 0\n"), 7, 10, "'report' must be an integer in 1..255"},
      {WithAxis(ok_axis + "instance = first\n"), 7, 12, "'instance' must be an integer"},
      {WithAxis("usage = generic-desktop:x\njoint = a\ndof = w\nscale = 1\n"), 5, 7,
       "x, y or z"},
      {WithAxis(ok_axis + "sign = 2\n"), 7, 8, "'sign' is +1 or -1"},
      {WithAxis(ok_axis + "zero = 1.5\n"), 7, 8, "'zero' must be an integer"},
      {WithAxis(ok_axis + "offset_deg = ten\n"), 7, 14, "'offset_deg' must be a number"},
      {WithAxis("usage = generic-desktop:x\njoint = a\ndof = x\nscale = 0\n"), 6, 9,
       "'scale' is degrees per logical unit"},
      {WithAxis("usage = generic-desktop:x\njoint = a\ndof = x\nscale = 360/0\n"), 6, 9,
       "'scale' is degrees"},
      {WithAxis("usage = generic-desktop:x\njoint = a\ndof = x\nscale = 1e300\n"), 6, 9,
       "at most 360"},
      {WithAxis(ok_axis + "offset_deg = 1e9\n"), 7, 14, "within +-3600"},
      {WithAxis(ok_axis + "wrap = around\n"), 7, 8, "none, unwrap or fold180"},
      {WithAxis(ok_axis + "[axis]\nusage = 0x01:0x30\njoint = b\ndof = x\nscale = 1\n"), 8, 9,
       "already mapped at line 3"},
      {WithAxis(ok_axis + "[axis]\nusage = generic-desktop:y\njoint = l_elbow\ndof = x\n"
                          "scale = 1\n"),
       10, 7, "joint l_elbow DOF x is already mapped at line 2"},
      {"version = 1\n[device]\nvendor = 12345\n", 3, 10, "1-4 hex digits"},
      {"version = 1\n[device]\n[device]\n", 3, 1, "a second [device]"},
      {"version = 1\n[button]\nusage = button:1\naction = jump\n", 4, 10,
       "unknown action 'jump'"},
      {"version = 1\n[button]\nusage = button:1\n", 2, 1, "[button] needs 'action"},
  };
  for (const BadCase& c : cases) {
    auto m = ParseMappingFile(c.text, "bad.map");
    ASSERT_FALSE(m.has_value()) << c.text;
    EXPECT_EQ(m.error().code, ErrorCode::kParse) << c.text;
    EXPECT_EQ(m.error().file, "bad.map");
    EXPECT_EQ(m.error().line, c.line) << m.error().ToString() << "\n" << c.text;
    EXPECT_EQ(m.error().column, c.column) << m.error().ToString() << "\n" << c.text;
    EXPECT_NE(m.error().message.find(c.message_part), std::string::npos)
        << m.error().ToString() << "\nwanted: " << c.message_part;
  }
}

TEST(MappingFile, ErrorsRenderAsFileLineColumn) {
  auto m = ParseMappingFile(WithAxis("usage = generic-desktop:q\n"), "arm.map");
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().ToString().rfind("arm.map:3:25: unknown usage 'q'", 0), 0u)
      << m.error().ToString();
}

TEST(MappingFile, UnknownJointsAreReportedWhereTheFileNamesThem) {
  const Skeleton skel = DefaultHumanoid();
  auto m = ParseMappingFile(std::string(kMinimal) +
                                "[axis]\nusage = generic-desktop:ry\njoint = l_wirst\ndof = y\n"
                                "scale = 1\n",
                            "arm.map");
  ASSERT_TRUE(m.has_value()) << m.error().ToString();
  auto r = CheckMappingJoints(*m, skel);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(r.error().line, 9);
  EXPECT_EQ(r.error().column, 9);
  EXPECT_NE(r.error().message.find("unknown joint 'l_wirst'"), std::string::npos);
  EXPECT_NE(r.error().message.find("did you mean 'l_wrist'"), std::string::npos)
      << r.error().message;

  auto far = ParseMappingFile(WithAxis("usage = generic-desktop:x\njoint = tail\ndof = x\n"
                                       "scale = 1\n"),
                              "arm.map");
  ASSERT_TRUE(far.has_value());
  auto r2 = CheckMappingJoints(*far, skel);
  ASSERT_FALSE(r2.has_value());
  EXPECT_EQ(r2.error().message.find("did you mean"), std::string::npos) << r2.error().message;
}

TEST(MappingFile, LoadReportsAMissingFile) {
  auto m = LoadMappingFile("/no/such/board.map");
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(m.error().ToString(), "/no/such/board.map: no such file");
}

TEST(MappingFile, DescribesUsagesByNameAndNumber) {
  EXPECT_EQ(DescribeUsage(HidUsage(0x01, 0x35)), "generic-desktop:rz (0x01:0x35)");
  EXPECT_EQ(DescribeUsage(HidUsage(0x09, 3)), "button:3");
  EXPECT_EQ(DescribeUsage(HidUsage(0xFF00, 0x01)), "0xff00:0x01");
}

}  // namespace
}  // namespace pb
