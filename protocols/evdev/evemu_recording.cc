#include "protocols/evdev/evemu_recording.h"

#include <charconv>
#include <cstdio>
#include <limits>

#include "core/io/file.h"

namespace pb {
namespace {

struct Field {
  std::string_view text;
  size_t column = 0;  // 0-based, in the line
};

// Splits the part of `line` after its "X:" prefix into whitespace-separated
// fields, stopping at a '#' comment.
std::vector<Field> Fields(std::string_view line) {
  std::vector<Field> out;
  size_t i = 2;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size() || line[i] == '#') break;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    out.push_back({line.substr(start, i - start), start});
  }
  return out;
}

template <typename T>
bool ParseInt(std::string_view s, int base, T* out) {
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, *out, base);
  return ec == std::errc() && ptr == end;
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  Result<EvemuRecording> Run() {
    size_t pos = 0;
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos = 3;  // a UTF-8 byte-order mark
    while (pos < text_.size()) {
      size_t end = text_.find('\n', pos);
      const size_t next = end == std::string_view::npos ? text_.size() : end + 1;
      if (end == std::string_view::npos) end = text_.size();
      std::string_view line = text_.substr(pos, end - pos);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      ++line_no_;
      line_start_ = pos;
      if (auto ok = ParseLine(line); !ok) return tl::unexpected(std::move(ok.error()));
      pos = next;
    }
    return std::move(rec_);
  }

 private:
  tl::unexpected<Error> FailAt(size_t column0, std::string message) const {
    return tl::unexpected(Error{ErrorCode::kParse, std::move(message), file_, line_no_,
                                static_cast<int64_t>(column0) + 1,
                                static_cast<int64_t>(line_start_ + column0), {}});
  }

  Result<void> ParseLine(std::string_view line) {
    size_t first = 0;
    while (first < line.size() && (line[first] == ' ' || line[first] == '\t')) ++first;
    if (first == line.size()) return {};  // blank
    if (line[first] == '#') {
      ParseComment(line.substr(first));
      return {};
    }
    if (first != 0 || line.size() < 2 || line[1] != ':') {
      return FailAt(first, "expected a line like 'E: ...' (N: I: P: B: A: L: S: E:) or a "
                           "'#' comment");
    }
    const std::vector<Field> f = Fields(line);
    switch (line[0]) {
      case 'N': return ParseName(line);
      case 'I': return ParseId(f);
      case 'P': return ParseBytes(f, 0, &rec_.device.properties, "P");
      case 'B': return ParseBits(f);
      case 'A': return ParseAbs(f);
      case 'L':
      case 'S': return {};  // LED and switch states: not needed to replay
      case 'E': return ParseEvent(f);
      default: return FailAt(0, std::string("unknown line type '") + line[0] + ":'");
    }
  }

  void ParseComment(std::string_view c) {
    constexpr std::string_view kTag = "# EVEMU ";
    if (line_no_ <= 2 && c.substr(0, kTag.size()) == kTag) {
      std::string_view v = c.substr(kTag.size());
      while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
      rec_.format_version = std::string(v);
    }
  }

  Result<void> ParseName(std::string_view line) {
    std::string_view name = line.substr(2);
    if (!name.empty() && name.front() == ' ') name.remove_prefix(1);
    rec_.has_description = true;
    rec_.device.name = std::string(name);
    return {};
  }

  Result<void> ParseId(const std::vector<Field>& f) {
    if (f.size() != 4) return FailAt(0, "I: needs 4 hex fields (bus vendor product version)");
    uint16_t* out[] = {&rec_.device.bus, &rec_.device.vendor, &rec_.device.product,
                       &rec_.device.version};
    for (size_t i = 0; i < 4; ++i) {
      if (!ParseInt(f[i].text, 16, out[i])) {
        return FailAt(f[i].column, "'" + std::string(f[i].text) + "' is not a 16-bit hex number");
      }
    }
    rec_.has_description = true;
    return {};
  }

  Result<void> ParseBytes(const std::vector<Field>& f, size_t from, std::vector<uint8_t>* out,
                          const char* what) {
    for (size_t i = from; i < f.size(); ++i) {
      uint8_t b = 0;
      if (f[i].text.size() > 2 || !ParseInt(f[i].text, 16, &b)) {
        return FailAt(f[i].column, std::string(what) + ": '" + std::string(f[i].text) +
                                       "' is not a hex byte");
      }
      out->push_back(b);
    }
    rec_.has_description = true;
    return {};
  }

  Result<void> ParseBits(const std::vector<Field>& f) {
    if (f.empty()) return FailAt(0, "B: needs an event type");
    uint16_t type = 0;
    if (!ParseInt(f[0].text, 16, &type) || type > 0x1f) {
      return FailAt(f[0].column, "B: '" + std::string(f[0].text) + "' is not an event type");
    }
    if (f.size() == 1) {  // a type without bytes: nothing to record
      rec_.has_description = true;
      return {};
    }
    return ParseBytes(f, 1, &rec_.device.codes[type], "B");
  }

  Result<void> ParseAbs(const std::vector<Field>& f) {
    if (f.size() != 5 && f.size() != 6) {
      return FailAt(0, "A: needs a code and 4 or 5 numbers (min max fuzz flat [resolution]), "
                       "not " + std::to_string(f.empty() ? 0 : f.size() - 1));
    }
    uint16_t code = 0;
    if (!ParseInt(f[0].text, 16, &code) || code > 0x3f) {
      return FailAt(f[0].column, "A: '" + std::string(f[0].text) + "' is not an ABS code");
    }
    EvdevAbsInfo info;
    int32_t* out[] = {&info.minimum, &info.maximum, &info.fuzz, &info.flat, &info.resolution};
    for (size_t i = 1; i < f.size(); ++i) {
      if (!ParseInt(f[i].text, 10, out[i - 1])) {
        return FailAt(f[i].column, "A: '" + std::string(f[i].text) + "' is not a 32-bit integer");
      }
    }
    if (info.minimum > info.maximum) {
      return FailAt(f[1].column, "A: minimum " + std::to_string(info.minimum) +
                                     " is above maximum " + std::to_string(info.maximum));
    }
    rec_.device.abs[code] = info;
    rec_.has_description = true;
    return {};
  }

  Result<void> ParseEvent(const std::vector<Field>& f) {
    if (f.size() != 4) return FailAt(0, "E: needs time, type, code and value");
    const std::string_view t = f[0].text;
    const size_t dot = t.find('.');
    int64_t sec = 0, usec = 0;
    const std::string_view frac = dot == std::string_view::npos ? "" : t.substr(dot + 1);
    if (dot == std::string_view::npos || !ParseInt(t.substr(0, dot), 10, &sec) || sec < 0 ||
        frac.empty() || frac.size() > 9 || frac.front() == '-' || frac.front() == '+' ||
        !ParseInt(frac, 10, &usec) || sec > std::numeric_limits<int64_t>::max() / 2000000) {
      return FailAt(f[0].column, "E: '" + std::string(t) + "' is not a time like 12.345678");
    }
    for (size_t i = frac.size(); i < 6; ++i) usec *= 10;
    for (size_t i = 6; i < frac.size(); ++i) usec /= 10;
    const int64_t time_us = sec * 1000000 + usec;
    EvdevEvent e;
    if (!ParseInt(f[1].text, 16, &e.type)) {
      return FailAt(f[1].column, "E: '" + std::string(f[1].text) + "' is not a hex event type");
    }
    if (!ParseInt(f[2].text, 16, &e.code)) {
      return FailAt(f[2].column, "E: '" + std::string(f[2].text) + "' is not a hex event code");
    }
    if (!ParseInt(f[3].text, 10, &e.value)) {
      return FailAt(f[3].column, "E: '" + std::string(f[3].text) + "' is not a 32-bit value");
    }
    if (rec_.events.empty()) first_us_ = time_us;
    if (time_us < last_us_) {
      return FailAt(f[0].column, "E: time " + std::string(t) + " goes back in time");
    }
    last_us_ = time_us;
    e.time_us = time_us - first_us_;
    rec_.events.push_back(e);
    return {};
  }

  std::string_view text_;
  const std::string& file_;
  int64_t line_no_ = 0;
  size_t line_start_ = 0;
  int64_t first_us_ = 0, last_us_ = 0;
  EvemuRecording rec_;
};

void AppendBytes(std::string* out, const char* prefix, const std::vector<uint8_t>& bytes,
                 size_t per_line, int type) {
  char buf[16];
  for (size_t i = 0; i < bytes.size(); i += per_line) {
    *out += prefix;
    if (type >= 0) {
      std::snprintf(buf, sizeof buf, " %02x", type);
      *out += buf;
    }
    for (size_t j = i; j < i + per_line && j < bytes.size(); ++j) {
      std::snprintf(buf, sizeof buf, " %02x", bytes[j]);
      *out += buf;
    }
    *out += '\n';
  }
}

}  // namespace

Result<EvemuRecording> ParseEvemu(std::string_view text, const std::string& file_for_errors) {
  return Parser(text, file_for_errors).Run();
}

Result<EvemuRecording> LoadEvemu(const std::string& path) {
  Result<std::string> text = ReadFile(path);
  if (!text) return Fail(text.error());
  return ParseEvemu(*text, path);
}

Result<EvemuRecording> MergeEvemu(EvemuRecording description, EvemuRecording events) {
  if (!description.has_description) {
    return Fail(ErrorCode::kInvalidArgument, "the description file has no N:/I:/B:/A: lines");
  }
  description.events = std::move(events.events);
  return description;
}

std::string SerializeEvemu(const EvemuRecording& rec) {
  const EvdevDeviceInfo& d = rec.device;
  std::string out = "# EVEMU 1.3\n# Written by posebridge\n";
  char buf[96];
  out += "N: " + d.name + "\n";
  std::snprintf(buf, sizeof buf, "I: %04x %04x %04x %04x\n", d.bus, d.vendor, d.product,
                d.version);
  out += buf;
  // 8 bytes a line, as evemu writes them (the kernel's bitmasks are whole
  // longs); a shorter mask keeps its length, so it parses back equal.
  AppendBytes(&out, "P:", d.properties, 8, -1);
  for (const auto& [type, bits] : d.codes) AppendBytes(&out, "B:", bits, 8, type);
  for (const auto& [code, a] : d.abs) {
    std::snprintf(buf, sizeof buf, "A: %02x %d %d %d %d %d\n", code, a.minimum, a.maximum,
                  a.fuzz, a.flat, a.resolution);
    out += buf;
  }
  for (const EvdevEvent& e : rec.events) {
    std::snprintf(buf, sizeof buf, "E: %lld.%06lld %04x %04x %d\n",
                  static_cast<long long>(e.time_us / 1000000),
                  static_cast<long long>(e.time_us % 1000000), e.type, e.code, e.value);
    out += buf;
  }
  return out;
}

Result<void> SaveEvemu(const std::string& path, const EvemuRecording& recording) {
  return WriteFileAtomic(path, SerializeEvemu(recording));
}

}  // namespace pb
