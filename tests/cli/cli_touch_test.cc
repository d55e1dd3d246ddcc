// `posebridge replay` of evemu touch recordings.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "tests/helpers/run_cli.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

using testing::RunCli;
using testing::RunResult;

// Two fingers on a protocol B screen with 10 units per mm: one taps, one
// stays; written for this test.
constexpr const char* kTwoFingers =
    "# EVEMU 1.3\n"
    "N: Test Touch\n"
    "I: 0003 0001 0002 0001\n"
    "P: 02 00 00 00 00 00 00 00\n"
    "A: 2f 0 1 0 0 0\n"
    "A: 35 0 1000 0 0 10\n"
    "A: 36 0 500 0 0 10\n"
    "A: 39 0 65535 0 0 0\n"
    "E: 100.000000 0003 0039 5\n"
    "E: 100.000000 0003 0035 100\n"
    "E: 100.000000 0003 0036 200\n"
    "E: 100.000000 0001 014a 1\n"
    "E: 100.000000 0000 0000 0\n"
    "E: 100.010000 0003 002f 1\n"
    "E: 100.010000 0003 0039 6\n"
    "E: 100.010000 0003 0035 700\n"
    "E: 100.010000 0000 0000 0\n"
    "E: 100.020000 0003 0039 -1\n"
    "E: 100.020000 0000 0000 0\n";

std::string WriteFixture(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir("cli-touch") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(CliTouch, PrintsOneJsonLinePerFrame) {
  const std::string path = WriteFixture("two.evemu", kTwoFingers);
  const RunResult r = RunCli({"replay", path, "--fast", "--jsonl"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out);
  std::vector<nlohmann::json> frames;
  for (std::string line; std::getline(lines, line);) frames.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_DOUBLE_EQ(frames[0]["t"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(frames[1]["t"].get<double>(), 0.01);
  ASSERT_EQ(frames[0]["contacts"].size(), 1u);
  EXPECT_EQ(frames[0]["contacts"][0]["x"], 100);
  EXPECT_DOUBLE_EQ(frames[0]["contacts"][0]["x_mm"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(frames[0]["contacts"][0]["y_mm"].get<double>(), 20.0);
  EXPECT_TRUE(frames[0]["btn_touch"].get<bool>());
  ASSERT_EQ(frames[1]["contacts"].size(), 2u);
  EXPECT_EQ(frames[1]["contacts"][1]["slot"], 1);
  EXPECT_EQ(frames[1]["began"].size(), 1u);
  ASSERT_EQ(frames[2]["contacts"].size(), 1u);
  EXPECT_EQ(frames[2]["ended"], frames[1]["began"]);
}

TEST(CliTouch, SummarizesAndReportsBadInput) {
  const std::string path = WriteFixture("two.events", kTwoFingers);
  const RunResult r = RunCli({"replay", path, "--fast"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Test Touch (" + path + "): 3 frames over 0.02 s, 2 contacts, at most 2 "
                       "at once, protocol B with 2 slots, touchscreen"),
            std::string::npos)
      << r.out;

  const std::string bad = WriteFixture("bad.evemu", "N: x\nE: 0.1 0003 zz 1\n");
  const RunResult b = RunCli({"replay", bad, "--fast"});
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.err.find(bad + ":2:13: E: 'zz' is not a hex event code"), std::string::npos)
      << b.err;
  EXPECT_EQ(std::count(b.err.begin(), b.err.end(), '\n'), 1);

  const std::string events = WriteFixture("only.events", "E: 5.0 0000 0000 0\n");
  const RunResult e = RunCli({"replay", events, "--fast"});
  EXPECT_EQ(e.code, 1);
  EXPECT_NE(e.err.find("holds events only; give its description with --desc"), std::string::npos);

  const RunResult s = RunCli({"replay", path, "--skeleton", "default"});
  EXPECT_EQ(s.code, 2);
  EXPECT_NE(s.err.find("--skeleton is for puppet recordings"), std::string::npos) << s.err;
  const RunResult f = RunCli({"replay", path, "--fast", "--speed", "2"});
  EXPECT_EQ(f.code, 2);
  EXPECT_NE(f.err.find("exclude each other"), std::string::npos) << f.err;
}

TEST(CliTouch, ReplaysARealProtocolARecordingWithItsDescription) {
  PB_REQUIRE_SHARED_DATA("recordings/evemu/N-Trig_MultiTouch.desc");
  const std::string dir = testing::SharedDataPath("recordings/evemu/");
  const RunResult r = RunCli({"replay", dir + "N-Trig_MultiTouch.2-fingers-touch-release.events",
                              "--desc", dir + "N-Trig_MultiTouch.desc", "--fast"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("N-Trig MultiTouch"), std::string::npos);
  EXPECT_NE(r.out.find(": 219 frames over 2.99382 s, 2 contacts, at most 2 at once, protocol A"),
            std::string::npos)
      << r.out;
}

}  // namespace
}  // namespace pb
