// tests/devices/udev_rules_test.cc: udev/70-posebridge.rules.
//
// There is no udevd here, so the file is checked against the rule syntax of
// udev(7) with a small parser (KEY[{arg}] OPERATOR "value", comma-separated;
// match keys take == or !=, assignment keys =, +=, -= or :=), and its USB IDs
// against the ones the code and examples use: the virtual puppet's VID:PID
// (DefaultPuppetSpec(), examples/virtual-puppet-wave.hid) in the active rules,
// and the worked DIY board of docs/devices/mapping-file.md
// (examples/as5600-six-axis.map) in the commented, ready-to-uncomment ones.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "protocols/hid/hid_recording.h"
#include "protocols/mapping/mapping_file.h"
#include "protocols/puppet/puppet_profile.h"
#include "tests/helpers/test_data.h"

namespace pb {
namespace {

const char* const kRulesFile = "udev/70-posebridge.rules";

struct Key {
  std::string name;  // "ATTRS"
  std::string arg;   // "idVendor" ("" without braces)
  std::string op;    // "=="
  std::string value;
};

struct Rule {
  int line = 0;
  bool commented = false;  // a "#KEY..." line, ready to uncomment
  std::vector<Key> keys;

  // The value of the one key `name`{`arg`} with operator `op`, if any.
  std::optional<std::string> Get(const std::string& name, const std::string& arg,
                                 const std::string& op) const {
    for (const Key& k : keys) {
      if (k.name == name && k.arg == arg && k.op == op) return k.value;
    }
    return std::nullopt;
  }
};

// udev(7): keys that only match, only assign, or do both; and which take
// a {argument}.
const std::set<std::string> kMatchOnly = {"ACTION",     "DEVPATH", "KERNEL",  "SUBSYSTEM",
                                          "DRIVER",     "KERNELS", "SUBSYSTEMS", "DRIVERS",
                                          "ATTRS",      "TAGS",    "CONST",   "TEST",
                                          "PROGRAM",    "RESULT"};
const std::set<std::string> kAssignOnly = {"OWNER", "GROUP",  "MODE",  "SECLABEL", "RUN",
                                           "LABEL", "GOTO",   "IMPORT", "OPTIONS"};
const std::set<std::string> kBoth = {"NAME", "SYMLINK", "ATTR", "SYSCTL", "ENV", "TAG"};
const std::set<std::string> kNeedsArg = {"ATTR",  "ATTRS",  "SYSCTL", "ENV",
                                         "CONST", "IMPORT", "SECLABEL"};

// Parses one rule line (without a leading '#'); an error message or "".
std::string ParseRule(const std::string& text, Rule* rule) {
  size_t i = 0;
  auto skip_space = [&] {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
  };
  while (true) {
    skip_space();
    if (i >= text.size()) break;
    Key k;
    while (i < text.size() && ((text[i] >= 'A' && text[i] <= 'Z') || text[i] == '_')) {
      k.name += text[i++];
    }
    if (k.name.empty()) return "expected a key at column " + std::to_string(i + 1);
    if (i < text.size() && text[i] == '{') {
      const size_t close = text.find('}', i);
      if (close == std::string::npos) return "unclosed { after " + k.name;
      k.arg = text.substr(i + 1, close - i - 1);
      if (k.arg.empty()) return "empty {} after " + k.name;
      i = close + 1;
    }
    if (kNeedsArg.count(k.name) != 0 && k.arg.empty()) return k.name + " needs {...}";
    for (const char* op : {"==", "!=", "+=", "-=", ":=", "="}) {
      if (text.compare(i, std::string(op).size(), op) == 0) {
        k.op = op;
        break;
      }
    }
    if (k.op.empty()) return "expected an operator after " + k.name;
    i += k.op.size();
    const bool match = k.op == "==" || k.op == "!=";
    if (kMatchOnly.count(k.name) != 0 && !match) return k.name + " only matches (== or !=)";
    if (kAssignOnly.count(k.name) != 0 && match) return k.name + " only assigns";
    if (kMatchOnly.count(k.name) + kAssignOnly.count(k.name) + kBoth.count(k.name) == 0) {
      return "unknown key " + k.name;
    }
    if (i >= text.size() || text[i] != '"') return k.name + ": the value needs double quotes";
    const size_t end = text.find('"', i + 1);
    if (end == std::string::npos) return k.name + ": unclosed quote";
    k.value = text.substr(i + 1, end - i - 1);
    i = end + 1;
    rule->keys.push_back(std::move(k));
    skip_space();
    if (i >= text.size()) break;
    if (text[i] != ',') return "expected , at column " + std::to_string(i + 1);
    ++i;
  }
  if (rule->keys.empty()) return "no key";
  return "";
}

std::vector<Rule> ReadRules() {
  std::ifstream in(testing::SourcePath(kRulesFile));
  EXPECT_TRUE(in.good()) << testing::SourcePath(kRulesFile);
  std::vector<Rule> rules;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    EXPECT_TRUE(line.empty() || line.back() != '\\') << "line " << n << ": no continuations";
    Rule r;
    r.line = n;
    std::string text = line;
    if (!text.empty() && text[0] == '#') {
      // "#KEY{...}==..." or "#KEY==..." with a known key is a commented
      // rule; anything else after '#' is prose.
      const size_t word_end = text.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZ_", 1);
      const std::string word = text.substr(1, word_end == std::string::npos ? 0 : word_end - 1);
      const bool known = kMatchOnly.count(word) + kAssignOnly.count(word) + kBoth.count(word) != 0;
      if (!known || word_end == std::string::npos ||
          std::string("{=!+-:").find(text[word_end]) == std::string::npos) {
        continue;
      }
      r.commented = true;
      text = text.substr(1);
    }
    if (text.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string error = ParseRule(text, &r);
    EXPECT_EQ(error, "") << "line " << n << ": " << line;
    if (error.empty()) rules.push_back(std::move(r));
  }
  return rules;
}

std::string Hex4(uint16_t id) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", static_cast<unsigned>(id));
  return buf;
}

// Checks that `rules` (active or commented) give vendor:product both
// nodes with group plugdev, mode 0660 and the uaccess tag.
void ExpectAccessRules(const std::vector<Rule>& rules, bool commented, uint16_t vendor,
                       uint16_t product) {
  const std::string v = Hex4(vendor), p = Hex4(product);
  bool hidraw = false, usb = false;
  for (const Rule& r : rules) {
    if (r.commented != commented) continue;
    const bool grants = r.Get("GROUP", "", "=") == "plugdev" && r.Get("MODE", "", "=") == "0660" &&
                        r.Get("TAG", "", "+=") == "uaccess";
    if (r.Get("SUBSYSTEM", "", "==") == "hidraw" && r.Get("ATTRS", "idVendor", "==") == v &&
        r.Get("ATTRS", "idProduct", "==") == p) {
      SCOPED_TRACE("line " + std::to_string(r.line));
      EXPECT_TRUE(grants);
      EXPECT_EQ(r.Get("KERNEL", "", "=="), "hidraw*");
      hidraw = true;
    }
    // The usb_device (not its interfaces) has the node and the idVendor file.
    if (r.Get("SUBSYSTEM", "", "==") == "usb" && r.Get("ENV", "DEVTYPE", "==") == "usb_device" &&
        r.Get("ATTR", "idVendor", "==") == v && r.Get("ATTR", "idProduct", "==") == p) {
      SCOPED_TRACE("line " + std::to_string(r.line));
      EXPECT_TRUE(grants);
      usb = true;
    }
  }
  EXPECT_TRUE(hidraw) << (commented ? "commented " : "") << "hidraw rule for " << v << ":" << p;
  EXPECT_TRUE(usb) << (commented ? "commented " : "") << "usb rule for " << v << ":" << p;
}

TEST(UdevRulesTest, EveryLineIsUdevSyntax) {
  const std::vector<Rule> rules = ReadRules();
  EXPECT_GE(rules.size(), 4u);
  // Every GOTO has its LABEL further down; IDs are 4 lower-case hex digits
  // (sysfs prints them so, and the match is case-sensitive).
  std::map<std::string, int> labels;
  for (const Rule& r : rules) {
    if (auto l = r.Get("LABEL", "", "=")) labels[*l] = r.line;
  }
  for (const Rule& r : rules) {
    SCOPED_TRACE("line " + std::to_string(r.line));
    if (auto g = r.Get("GOTO", "", "=")) {
      ASSERT_EQ(labels.count(*g), 1u) << *g;
      EXPECT_GT(labels[*g], r.line);
    }
    for (const Key& k : r.keys) {
      if (k.arg == "idVendor" || k.arg == "idProduct") {
        EXPECT_EQ(k.value.size(), 4u) << k.value;
        EXPECT_EQ(k.value.find_first_not_of("0123456789abcdef"), std::string::npos) << k.value;
      }
      if (k.name == "MODE") {
        EXPECT_EQ(k.value.find_first_not_of("01234567"), std::string::npos) << k.value;
      }
    }
  }
  // uaccess is applied by 73-seat-late.rules; the tag must be set before.
  EXPECT_LT(std::filesystem::path(kRulesFile).filename().string(), "73-seat-late.rules");
}

TEST(UdevRulesTest, ActiveRulesCoverTheVirtualPuppetsIds) {
  const PuppetSpec spec = DefaultPuppetSpec();
  EXPECT_EQ(spec.vendor_id, 0x1209);
  EXPECT_EQ(spec.product_id, 0x0001);
  // The bundled recording the virtual puppet made carries the same IDs.
  auto wave = LoadHidRecording(testing::SourcePath("examples/virtual-puppet-wave.hid"));
  ASSERT_TRUE(wave.has_value()) << wave.error().ToString();
  ASSERT_FALSE(wave->devices.empty());
  EXPECT_EQ(wave->devices[0].vendor_id, spec.vendor_id);
  EXPECT_EQ(wave->devices[0].product_id, spec.product_id);
  ExpectAccessRules(ReadRules(), false, spec.vendor_id, spec.product_id);
}

TEST(UdevRulesTest, CommentedRulesCoverTheExampleDiyBoard) {
  auto map = LoadMappingFile(testing::SourcePath("examples/as5600-six-axis.map"));
  ASSERT_TRUE(map.has_value()) << map.error().ToString();
  ASSERT_TRUE(map->vendor_id.has_value());
  ASSERT_TRUE(map->product_id.has_value());
  const std::vector<Rule> rules = ReadRules();
  ExpectAccessRules(rules, true, *map->vendor_id, *map->product_id);
  // Commented out by default: only the reference ID is active.
  for (const Rule& r : rules) {
    if (r.commented) continue;
    for (const char* key : {"ATTRS", "ATTR"}) {
      if (auto p = r.Get(key, "idProduct", "==")) {
        EXPECT_NE(*p, Hex4(*map->product_id)) << "line " << r.line;
      }
    }
  }
}

}  // namespace
}  // namespace pb
