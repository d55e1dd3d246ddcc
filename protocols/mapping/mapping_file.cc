#include "protocols/mapping/mapping_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <utility>

#include "core/io/file.h"
#include "protocols/hid/report_descriptor.h"

namespace pb {
namespace {

struct NamedUsage {
  const char* name;
  uint16_t id;
};

// Generic Desktop usages a board's sensors are usually declared as
// (HID Usage Tables 1.4, §4).
constexpr NamedUsage kGenericDesktopUsages[] = {
    {"x", 0x30},      {"y", 0x31},    {"z", 0x32},     {"rx", 0x33},
    {"ry", 0x34},     {"rz", 0x35},   {"slider", 0x36}, {"dial", 0x37},
    {"wheel", 0x38},  {"hat-switch", 0x39},
};

struct NamedPage {
  const char* name;
  uint16_t page;
};

constexpr NamedPage kPages[] = {
    {"generic-desktop", hid::kPageGenericDesktop},
    {"simulation", 0x02},
    {"button", hid::kPageButton},
};

struct NamedAction {
  const char* name;
  uint32_t bit;
};

constexpr NamedAction kActions[] = {
    {"capture", puppet::kButtonCapture},
    {"undo", puppet::kButtonUndo},
    {"previous-frame", puppet::kButtonPreviousFrame},
    {"next-frame", puppet::kButtonNextFrame},
};

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

std::string Hex(uint32_t v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%0*x", digits, v);
  return buf;
}

// Integer in decimal or 0x-hex, with an optional sign; the whole text.
std::optional<int64_t> ParseInt(std::string_view s) {
  bool negative = false;
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) {
    negative = s[0] == '-';
    s.remove_prefix(1);
  }
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  }
  if (s.empty()) return std::nullopt;
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, base);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return negative ? -v : v;
}

std::optional<double> ParseFiniteDouble(std::string_view s) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

// A value with its position, as the parser collects them per section.
struct Value {
  std::string text;
  MappingPos key_pos, pos;
};

enum class Section { kTop, kDevice, kAxis, kButton };

const char* SectionName(Section s) {
  switch (s) {
    case Section::kTop: return "the top of the file";
    case Section::kDevice: return "[device]";
    case Section::kAxis: return "[axis]";
    case Section::kButton: return "[button]";
  }
  return "?";
}

std::vector<std::string_view> KeysOf(Section s) {
  switch (s) {
    case Section::kTop: return {"version"};
    case Section::kDevice: return {"name", "vendor", "product"};
    case Section::kAxis:
      return {"usage", "report", "instance", "joint", "dof", "sign",
              "zero",  "offset_deg", "scale", "wrap"};
    case Section::kButton: return {"usage", "report", "instance", "action"};
  }
  return {};
}

std::string JoinKeys(Section s) {
  std::string out;
  for (std::string_view k : KeysOf(s)) out += (out.empty() ? "" : ", ") + std::string(k);
  return out;
}

class Parser {
 public:
  Parser(std::string_view text, std::string file) : text_(text) { m_.file = std::move(file); }

  Result<DeviceMapping> Run() {
    size_t start = 0;
    int64_t line = 0;
    while (start <= text_.size()) {
      size_t end = text_.find('\n', start);
      if (end == std::string_view::npos) end = text_.size();
      std::string_view l = text_.substr(start, end - start);
      if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
      ++line;
      if (auto r = Line(l, line); !r) return Fail(r.error());
      if (end == text_.size()) break;
      start = end + 1;
    }
    if (auto r = EndSection(); !r) return Fail(r.error());
    if (!version_seen_) {
      return Fail(m_.ErrorAt(ErrorCode::kParse, {1, 1},
                             "missing 'version = 1' before the first section"));
    }
    if (m_.axes.empty()) {
      return Fail(m_.ErrorAt(ErrorCode::kParse, {1, 1},
                             "the mapping has no [axis] section, so it maps nothing"));
    }
    return std::move(m_);
  }

 private:
  tl::unexpected<Error> Bad(MappingPos pos, std::string message) const {
    return Fail(m_.ErrorAt(ErrorCode::kParse, pos, std::move(message)));
  }

  Result<void> Line(std::string_view l, int64_t line) {
    size_t i = 0;
    while (i < l.size() && IsBlank(l[i])) ++i;
    if (i == l.size() || l[i] == '#' || l[i] == ';') return {};
    const auto col = [&](size_t at) { return MappingPos{line, static_cast<int64_t>(at) + 1}; };
    if (l[i] == '[') {
      const size_t close = l.find(']', i);
      if (close == std::string_view::npos) {
        return Bad(col(i), "a section header needs a closing ']'");
      }
      size_t after = close + 1;
      while (after < l.size() && IsBlank(l[after])) ++after;
      if (after < l.size() && l[after] != '#' && l[after] != ';') {
        return Bad(col(after), "unexpected text after the section header");
      }
      std::string_view name = l.substr(i + 1, close - i - 1);
      while (!name.empty() && IsBlank(name.front())) name.remove_prefix(1);
      while (!name.empty() && IsBlank(name.back())) name.remove_suffix(1);
      if (auto r = EndSection(); !r) return r;
      const std::string n = Lower(name);
      if (n == "device") {
        if (device_seen_) return Bad(col(i), "a second [device] section (one describes the board)");
        device_seen_ = true;
        section_ = Section::kDevice;
      } else if (n == "axis") {
        section_ = Section::kAxis;
      } else if (n == "button") {
        section_ = Section::kButton;
      } else {
        return Bad(col(i + 1), "unknown section [" + std::string(name) +
                                   "] (sections: [device], [axis], [button])");
      }
      section_pos_ = col(i);
      values_.clear();
      return {};
    }
    const size_t eq = l.find('=', i);
    if (eq == std::string_view::npos) {
      return Bad(col(i), "expected 'key = value' or a [section]");
    }
    size_t key_end = eq;
    while (key_end > i && IsBlank(l[key_end - 1])) --key_end;
    const std::string key = Lower(l.substr(i, key_end - i));
    if (key.empty()) return Bad(col(i), "a key is missing before '='");
    size_t v = eq + 1;
    while (v < l.size() && IsBlank(l[v])) ++v;
    // A '#' at the start of the value or after a blank begins a comment.
    size_t v_end = v;
    for (size_t k = v; k < l.size(); ++k) {
      if (l[k] == '#' && (k == v || IsBlank(l[k - 1]))) break;
      v_end = k + 1;
    }
    while (v_end > v && IsBlank(l[v_end - 1])) --v_end;
    if (v_end == v) return Bad(col(v), "'" + key + "' needs a value");
    const auto keys = KeysOf(section_);
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      return Bad(col(i), "unknown key '" + key + "' in " + SectionName(section_) + " (keys: " +
                             JoinKeys(section_) + ")");
    }
    if (values_.count(key)) {
      return Bad(col(i), "'" + key + "' is given twice in this section (first at line " +
                             std::to_string(values_[key].key_pos.line) + ")");
    }
    values_[key] = Value{std::string(l.substr(v, v_end - v)), col(i), col(v)};
    return {};
  }

  const Value* Get(const std::string& key) const {
    auto it = values_.find(key);
    return it == values_.end() ? nullptr : &it->second;
  }

  Result<const Value*> Require(const std::string& key) const {
    const Value* v = Get(key);
    if (!v) {
      return Bad(section_pos_, std::string(SectionName(section_)) + " needs '" + key + " = ...'");
    }
    return v;
  }

  Result<std::optional<int64_t>> IntIn(const std::string& key, int64_t lo, int64_t hi) const {
    const Value* v = Get(key);
    if (!v) return std::optional<int64_t>();
    auto n = ParseInt(v->text);
    if (!n || *n < lo || *n > hi) {
      return Bad(v->pos, "'" + key + "' must be an integer in " + std::to_string(lo) + ".." +
                             std::to_string(hi) + ", not '" + v->text + "'");
    }
    return std::optional<int64_t>(*n);
  }

  Result<MappingUsage> UsageOf() const {
    auto v = Require("usage");
    if (!v) return Fail(v.error());
    const Value& u = **v;
    MappingUsage out;
    out.text = u.text;
    out.pos = u.pos;
    const size_t colon = u.text.find(':');
    if (colon == std::string::npos) {
      return Bad(u.pos, "a usage is PAGE:USAGE, e.g. generic-desktop:x or 0x01:0x30, not '" +
                            u.text + "'");
    }
    const std::string page_text = Lower(u.text.substr(0, colon));
    const std::string id_text = Lower(u.text.substr(colon + 1));
    std::optional<uint16_t> page;
    for (const NamedPage& p : kPages) {
      if (page_text == p.name) page = p.page;
    }
    if (!page) {
      auto n = ParseInt(page_text);
      if (!n || *n < 1 || *n > 0xFFFF) {
        return Bad(u.pos, "unknown usage page '" + page_text +
                              "' (names: generic-desktop, simulation, button; or a number "
                              "such as 0x01)");
      }
      page = static_cast<uint16_t>(*n);
    }
    const MappingPos id_pos{u.pos.line, u.pos.column + static_cast<int64_t>(colon) + 1};
    std::optional<uint16_t> id;
    if (*page == hid::kPageGenericDesktop) {
      for (const NamedUsage& n : kGenericDesktopUsages) {
        if (id_text == n.name) id = n.id;
      }
    }
    if (!id) {
      auto n = ParseInt(id_text);
      if (!n || *n < 0 || *n > 0xFFFF) {
        std::string names;
        for (const NamedUsage& nu : kGenericDesktopUsages) {
          names += (names.empty() ? "" : " ") + std::string(nu.name);
        }
        return Bad(id_pos, "unknown usage '" + id_text + "' (generic-desktop names: " + names +
                               "; any page takes a number such as 0x30)");
      }
      id = static_cast<uint16_t>(*n);
    }
    out.usage = HidUsage(*page, *id);
    auto report = IntIn("report", 1, 255);
    if (!report) return Fail(report.error());
    if (*report) out.report_id = static_cast<uint8_t>(**report);
    auto instance = IntIn("instance", 1, 1 << 20);
    if (!instance) return Fail(instance.error());
    out.instance = static_cast<int>(instance->value_or(0));
    return out;
  }

  Result<void> EndSection() {
    switch (section_) {
      case Section::kTop: {
        if (const Value* v = Get("version")) {
          auto n = ParseInt(v->text);
          if (!n) return Bad(v->pos, "'version' must be an integer, not '" + v->text + "'");
          if (*n != 1) {
            return Bad(v->pos, "mapping file version " + v->text +
                                   " is not supported (this posebridge reads version 1)");
          }
          version_seen_ = true;
        }
        break;
      }
      case Section::kDevice: return EndDevice();
      case Section::kAxis: return EndAxis();
      case Section::kButton: return EndButton();
    }
    return {};
  }

  Result<void> EndDevice() {
    if (const Value* v = Get("name")) m_.name = v->text;
    for (const char* key : {"vendor", "product"}) {
      const Value* v = Get(key);
      if (!v) continue;
      std::string_view t = v->text;
      if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) t.remove_prefix(2);
      uint32_t id = 0;
      const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), id, 16);
      if (t.empty() || t.size() > 4 || ec != std::errc() || end != t.data() + t.size()) {
        return Bad(v->pos, std::string("'") + key + "' is a USB ID of 1-4 hex digits (as lsusb "
                                                    "prints it), not '" + v->text + "'");
      }
      (std::string_view(key) == "vendor" ? m_.vendor_id : m_.product_id) =
          static_cast<uint16_t>(id);
    }
    return {};
  }

  Result<void> CheckUsageIsNew(const MappingUsage& u) const {
    auto same = [&](const MappingUsage& o) {
      return o.usage == u.usage && o.report_id == u.report_id && o.instance == u.instance;
    };
    for (const AxisMapping& a : m_.axes) {
      if (same(a.usage)) {
        return Bad(u.pos, "usage " + u.text + " is already mapped at line " +
                              std::to_string(a.usage.pos.line));
      }
    }
    for (const ButtonMapping& b : m_.buttons) {
      if (same(b.usage)) {
        return Bad(u.pos, "usage " + u.text + " is already mapped at line " +
                              std::to_string(b.usage.pos.line));
      }
    }
    return {};
  }

  Result<void> EndAxis() {
    AxisMapping a;
    a.section_pos = section_pos_;
    auto usage = UsageOf();
    if (!usage) return Fail(usage.error());
    a.usage = std::move(*usage);
    if (auto r = CheckUsageIsNew(a.usage); !r) return r;

    auto joint = Require("joint");
    if (!joint) return Fail(joint.error());
    a.joint = (*joint)->text;
    a.joint_pos = (*joint)->pos;

    auto dof = Require("dof");
    if (!dof) return Fail(dof.error());
    const std::string d = Lower((*dof)->text);
    if (d == "x") {
      a.axis = DofAxis::kX;
    } else if (d == "y") {
      a.axis = DofAxis::kY;
    } else if (d == "z") {
      a.axis = DofAxis::kZ;
    } else {
      return Bad((*dof)->pos, "'dof' is the joint's local axis x, y or z, not '" +
                                  (*dof)->text + "'");
    }
    for (const AxisMapping& o : m_.axes) {
      if (o.joint == a.joint && o.axis == a.axis) {
        return Bad((*dof)->pos, "joint " + a.joint + " DOF " + d +
                                    " is already mapped at line " +
                                    std::to_string(o.section_pos.line));
      }
    }

    if (const Value* v = Get("sign")) {
      if (v->text == "1" || v->text == "+1" || v->text == "+") {
        a.sign = 1;
      } else if (v->text == "-1" || v->text == "-") {
        a.sign = -1;
      } else {
        return Bad(v->pos, "'sign' is +1 or -1, not '" + v->text + "'");
      }
    }
    auto zero = IntIn("zero", -(int64_t{1} << 40), int64_t{1} << 40);
    if (!zero) return Fail(zero.error());
    a.zero = *zero;
    if (const Value* v = Get("offset_deg")) {
      auto o = ParseFiniteDouble(v->text);
      if (!o || std::abs(*o) > 3600.0) {
        return Bad(v->pos, "'offset_deg' must be a number of degrees within +-3600, not '" +
                               v->text + "'");
      }
      a.offset_deg = *o;
    }

    auto scale = Require("scale");
    if (!scale) return Fail(scale.error());
    a.scale_pos = (*scale)->pos;
    const std::string s = Lower((*scale)->text);
    if (s != "physical") {
      // A number, or a ratio such as 360/4096 (a turn over counts per turn).
      std::optional<double> v;
      const size_t slash = s.find('/');
      if (slash == std::string::npos) {
        v = ParseFiniteDouble(s);
      } else {
        auto num = ParseFiniteDouble(s.substr(0, slash));
        auto den = ParseFiniteDouble(s.substr(slash + 1));
        if (num && den && *den != 0.0) v = *num / *den;
      }
      if (!v || *v == 0.0 || !(std::abs(*v) <= 360.0)) {
        return Bad((*scale)->pos, "'scale' is degrees per logical unit, non-zero and at most "
                                  "360 (e.g. 0.087890625 or 360/4096), or 'physical', not '" +
                                      (*scale)->text + "'");
      }
      a.scale_deg_per_unit = *v;
    }

    if (const Value* v = Get("wrap")) {
      a.wrap_pos = v->pos;
      const std::string w = Lower(v->text);
      if (w == "none") {
        a.wrap = MappingWrap::kNone;
      } else if (w == "unwrap") {
        a.wrap = MappingWrap::kUnwrap;
      } else if (w == "fold180") {
        a.wrap = MappingWrap::kFold180;
      } else {
        return Bad(v->pos, "'wrap' is none, unwrap or fold180, not '" + v->text + "'");
      }
    }
    m_.axes.push_back(std::move(a));
    return {};
  }

  Result<void> EndButton() {
    ButtonMapping b;
    b.section_pos = section_pos_;
    auto usage = UsageOf();
    if (!usage) return Fail(usage.error());
    b.usage = std::move(*usage);
    if (auto r = CheckUsageIsNew(b.usage); !r) return r;
    auto action = Require("action");
    if (!action) return Fail(action.error());
    b.action = Lower((*action)->text);
    for (const NamedAction& a : kActions) {
      if (b.action == a.name) b.button_bit = a.bit;
    }
    if (b.button_bit == 0) {
      return Bad((*action)->pos, "unknown action '" + (*action)->text +
                                     "' (actions: capture, undo, previous-frame, next-frame)");
    }
    m_.buttons.push_back(std::move(b));
    return {};
  }

  std::string_view text_;
  DeviceMapping m_;
  Section section_ = Section::kTop;
  MappingPos section_pos_{1, 1};
  std::map<std::string, Value> values_;
  bool version_seen_ = false;
  bool device_seen_ = false;
};

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      cur[j] =
          std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

bool DeviceMapping::MatchesDevice(uint16_t vendor, uint16_t product,
                                  std::string_view device_name) const {
  return (!vendor_id || *vendor_id == vendor) && (!product_id || *product_id == product) &&
         (!name || *name == device_name);
}

std::string DeviceMapping::DescribeDevice() const {
  if (!vendor_id && !product_id && !name) return "any device";
  std::string out = (vendor_id ? Hex(*vendor_id, 4) : "*") + ":" +
                    (product_id ? Hex(*product_id, 4) : "*");
  if (name) out += " '" + *name + "'";
  return out;
}

Error DeviceMapping::ErrorAt(ErrorCode code, const MappingPos& pos, std::string message) const {
  return Error{code, std::move(message), file, pos.line, pos.column, -1, {}};
}

Result<DeviceMapping> ParseMappingFile(std::string_view text, const std::string& file_for_errors) {
  return Parser(text, file_for_errors).Run();
}

Result<DeviceMapping> LoadMappingFile(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return Fail(text.error());
  return ParseMappingFile(*text, path);
}

Result<void> CheckMappingJoints(const DeviceMapping& mapping, const Skeleton& skeleton) {
  for (const AxisMapping& a : mapping.axes) {
    if (skeleton.FindJoint(a.joint)) continue;
    std::string best;
    size_t best_distance = 3;  // suggest only near misses
    for (const std::string& n : skeleton.names()) {
      const size_t d = EditDistance(a.joint, n);
      if (d < best_distance) {
        best_distance = d;
        best = n;
      }
    }
    return Fail(mapping.ErrorAt(
        ErrorCode::kNotFound, a.joint_pos,
        "unknown joint '" + a.joint + "': the skeleton has no joint of that name" +
            (best.empty() ? std::string(" (see: posebridge skeleton default)")
                          : " (did you mean '" + best + "'?)")));
  }
  return {};
}

std::string DescribeUsage(uint32_t usage) {
  const auto page = static_cast<uint16_t>(usage >> 16);
  const auto id = static_cast<uint16_t>(usage & 0xFFFF);
  const std::string numeric = "0x" + Hex(page, 2) + ":0x" + Hex(id, 2);
  for (const NamedPage& p : kPages) {
    if (p.page != page) continue;
    if (page == hid::kPageButton) return std::string(p.name) + ":" + std::to_string(id);
    if (page == hid::kPageGenericDesktop) {
      for (const NamedUsage& n : kGenericDesktopUsages) {
        if (n.id == id) return std::string(p.name) + ":" + n.name + " (" + numeric + ")";
      }
    }
  }
  return numeric;
}

}  // namespace pb
