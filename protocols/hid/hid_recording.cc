#include "protocols/hid/hid_recording.h"

#include <algorithm>
#include <charconv>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/io/file.h"

namespace pb {

// The parsed text, and what it parsed to: SerializeHidRecording returns `text`
// as long as the recording's devices still equal `parsed`.
struct HidRecordingSource {
  std::string text;
  std::vector<HidRecordedDevice> parsed;
  int seconds_width = 6;      // minimum digits of E: seconds (1 = unpadded)
  std::string newline = "\n";  // "\r\n" when the first line ended so
};

namespace {

constexpr int kMaxSecondsDigits = 12;
constexpr int64_t kMaxTimeUs = 1'000'000'000'000'000'000;  // 10^12 s
constexpr std::string_view kKnownPrefixes = "D:, R:, N:, P:, I:, E:";

bool IsBlank(char c) { return c == ' ' || c == '\t'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// A token for messages: at most 24 bytes, non-printable bytes as \xNN.
std::string Quote(std::string_view token) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "'";
  const size_t n = std::min<size_t>(token.size(), 24);
  for (size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    }
  }
  if (token.size() > n) out += "...";
  return out + "'";
}

struct Token {
  std::string_view text;
  size_t column = 0;  // 0-based, in the line
};

// Splits line[from..] at runs of spaces and tabs.
std::vector<Token> Tokenize(std::string_view line, size_t from) {
  std::vector<Token> tokens;
  size_t i = from;
  while (i < line.size()) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    if (i > start) tokens.push_back({line.substr(start, i - start), start});
  }
  return tokens;
}

// Decimal digits only, no sign; false on anything else or overflow.
template <typename Int>
bool ParseDecimal(std::string_view s, Int* value) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!IsDigit(c)) return false;
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  return ec == std::errc() && end == s.data() + s.size();
}

class Parser {
 public:
  Parser(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  Result<HidRecording> Run() {
    size_t pos = 0;
    while (pos < text_.size()) {
      size_t end = text_.find('\n', pos);
      const size_t next = end == std::string_view::npos ? text_.size() : end + 1;
      if (end == std::string_view::npos) end = text_.size();
      std::string_view line = text_.substr(pos, end - pos);
      if (!line.empty() && line.back() == '\r') {
        line.remove_suffix(1);
        if (line_no_ == 0) newline_ = "\r\n";
      }
      ++line_no_;
      line_start_ = pos;
      line_ = line;
      if (auto ok = ParseLine(); !ok) return tl::unexpected(std::move(ok.error()));
      pos = next;
    }
    return Finish();
  }

 private:
  struct DeviceLines {  // where each header line of one device was, 0 = none
    int64_t first = 0, r = 0, n = 0, p = 0, i = 0;
  };

  tl::unexpected<Error> FailAt(size_t column0, std::string message) const {
    return tl::unexpected(Error{ErrorCode::kParse, std::move(message), file_, line_no_,
                                static_cast<int64_t>(column0) + 1,
                                static_cast<int64_t>(line_start_ + column0), {}});
  }
  tl::unexpected<Error> FailAt(const Token& token, std::string message) const {
    return FailAt(token.column, std::move(message));
  }
  // An error about a whole line (column 1), found after that line was read.
  tl::unexpected<Error> FailAtLine(int64_t line_no, std::string message) const {
    size_t offset = 0;
    for (int64_t l = 1; l < line_no; ++l) {
      const size_t nl = text_.find('\n', offset);
      if (nl == std::string_view::npos) break;
      offset = nl + 1;
    }
    return tl::unexpected(Error{ErrorCode::kParse, std::move(message), file_, line_no, 1,
                                static_cast<int64_t>(offset), {}});
  }

  Result<void> ParseLine() {
    size_t first = 0;
    while (first < line_.size() && IsBlank(line_[first])) ++first;
    if (first == line_.size()) return {};  // blank
    if (line_[first] == '#') return {};    // comment
    if (first > 0) {
      return FailAt(0, "line starts with whitespace; hid-replay reads D:, R:, ... only at the "
                       "start of a line");
    }
    const char letter = line_[0];
    if (line_.size() < 2 || line_[1] != ':' || letter < 'A' || letter > 'Z') {
      return FailAt(0, std::string("not a hid-recorder line: expected a '#' comment or one of ") +
                           std::string(kKnownPrefixes));
    }
    if (kKnownPrefixes.find(std::string_view(line_.data(), 2)) == std::string_view::npos) {
      return {};  // unknown prefix (e.g. hid-recorder's "B:" HID-BPF lines): skipped
    }
    if (line_.size() > 2 && line_[2] != ' ') {
      return FailAt(2, std::string("expected a space after '") + letter + ":'");
    }
    switch (letter) {
      case 'D': return ParseD();
      case 'R': return ParseR();
      case 'N': return ParseText(&DeviceLines::n, &HidRecordedDevice::name, "N:", "name");
      case 'P': return ParseText(&DeviceLines::p, &HidRecordedDevice::phys, "P:", "phys");
      case 'I': return ParseI();
      case 'E': return ParseE();
      default: return {};
    }
  }

  Result<void> ParseD() {
    const auto tokens = Tokenize(line_, 2);
    if (tokens.empty()) return FailAt(line_.size(), "D: needs a device number");
    int number = 0;
    if (!ParseDecimal(tokens[0].text, &number)) {
      return FailAt(tokens[0], "bad device number " + Quote(tokens[0].text) +
                                   ": want a decimal number");
    }
    if (tokens.size() > 1) {
      return FailAt(tokens[1], "unexpected " + Quote(tokens[1].text) + " after the device number");
    }
    current_ = number;
    return {};
  }

  // The device that header lines and E: lines of the current D: go to.
  size_t CurrentDevice() {
    const auto [it, inserted] = index_of_.try_emplace(current_, devices_.size());
    if (inserted) {
      devices_.emplace_back();
      devices_.back().device_number = current_;
      lines_.push_back({line_no_, 0, 0, 0, 0});
    }
    return it->second;
  }

  Result<void> CheckFirst(int64_t DeviceLines::*field, std::string_view prefix) {
    const size_t index = CurrentDevice();
    int64_t& seen = lines_[index].*field;
    if (seen != 0) {
      return FailAt(0, "second " + std::string(prefix) + " line for device " +
                           std::to_string(current_) + " (the first is on line " +
                           std::to_string(seen) + ")");
    }
    seen = line_no_;
    return {};
  }

  // <len> <hex byte>...: what R: and E: share after their first fields.
  Result<std::vector<uint8_t>> ParseBytes(const std::vector<Token>& tokens, size_t len_index,
                                          std::string_view what) {
    if (tokens.size() <= len_index) {
      return FailAt(line_.size(), "missing " + std::string(what) + " length");
    }
    const Token& len_token = tokens[len_index];
    uint64_t declared = 0;
    if (!ParseDecimal(len_token.text, &declared)) {
      return FailAt(len_token, "bad " + std::string(what) + " length " + Quote(len_token.text) +
                                   ": want a decimal byte count");
    }
    std::vector<uint8_t> bytes;
    bytes.reserve(tokens.size() - len_index - 1);
    for (size_t i = len_index + 1; i < tokens.size(); ++i) {
      const std::string_view t = tokens[i].text;
      const int hi = t.size() == 2 ? HexValue(t[0]) : -1;
      const int lo = t.size() == 2 ? HexValue(t[1]) : -1;
      if (hi < 0 || lo < 0) {
        return FailAt(tokens[i], "bad hex byte " + Quote(t) + ": want two hex digits");
      }
      bytes.push_back(static_cast<uint8_t>(hi * 16 + lo));
    }
    if (declared == 0) {
      return FailAt(len_token, "empty " + std::string(what) + ": the length must be at least 1");
    }
    if (declared != bytes.size()) {
      return FailAt(len_token, "length mismatch: " + std::string(what) + " declares " +
                                   std::string(len_token.text) + " bytes but " +
                                   std::to_string(bytes.size()) + " follow");
    }
    return bytes;
  }

  Result<void> ParseR() {
    if (auto ok = CheckFirst(&DeviceLines::r, "R:"); !ok) return ok;
    auto bytes = ParseBytes(Tokenize(line_, 2), 0, "report descriptor");
    if (!bytes) return tl::unexpected(std::move(bytes.error()));
    devices_[index_of_.at(current_)].report_descriptor = std::move(*bytes);
    return {};
  }

  Result<void> ParseText(int64_t DeviceLines::*field, std::string HidRecordedDevice::*member,
                         std::string_view prefix, std::string_view what) {
    if (auto ok = CheckFirst(field, prefix); !ok) return ok;
    const std::string_view value = line_.size() > 3 ? line_.substr(3) : std::string_view();
    if (const size_t cr = value.find('\r'); cr != std::string_view::npos) {
      return FailAt(3 + cr, "carriage return inside the " + std::string(what));
    }
    devices_[index_of_.at(current_)].*member = std::string(value);
    return {};
  }

  Result<void> ParseI() {
    if (auto ok = CheckFirst(&DeviceLines::i, "I:"); !ok) return ok;
    const auto tokens = Tokenize(line_, 2);
    static constexpr const char* kNames[] = {"bus", "vendor ID", "product ID"};
    uint16_t values[3] = {0, 0, 0};
    for (size_t k = 0; k < 3; ++k) {
      if (k >= tokens.size()) {
        return FailAt(line_.size(), std::string("missing ") + kNames[k] +
                                        ": I: needs <bus> <vendor> <product> in hex");
      }
      const std::string_view t = tokens[k].text;
      uint32_t v = 0;
      bool ok = !t.empty() && t.size() <= 8;
      for (char c : t) {
        const int h = HexValue(c);
        if (h < 0) ok = false;
        v = v * 16 + static_cast<uint32_t>(h < 0 ? 0 : h);
      }
      if (!ok) {
        return FailAt(tokens[k], std::string("bad ") + kNames[k] + " " + Quote(t) +
                                     ": want hex digits without 0x");
      }
      if (v > 0xffff) {
        return FailAt(tokens[k], std::string(kNames[k]) + " " + Quote(t) +
                                     " is out of range (at most ffff)");
      }
      values[k] = static_cast<uint16_t>(v);
    }
    if (tokens.size() > 3) {
      return FailAt(tokens[3], "unexpected " + Quote(tokens[3].text) + " after the product ID");
    }
    HidRecordedDevice& device = devices_[index_of_.at(current_)];
    device.bus = values[0];
    device.vendor_id = values[1];
    device.product_id = values[2];
    return {};
  }

  Result<void> ParseE() {
    const auto found = index_of_.find(current_);
    if (found == index_of_.end() || lines_[found->second].r == 0) {
      return FailAt(0, "E: line for device " + std::to_string(current_) +
                           " before its R: line (the report descriptor comes first)");
    }
    const auto tokens = Tokenize(line_, 2);
    if (tokens.empty()) return FailAt(line_.size(), "missing timestamp");
    const Token& stamp = tokens[0];
    const size_t dot = stamp.text.find('.');
    const std::string_view sec_text = stamp.text.substr(0, dot);
    const std::string_view usec_text =
        dot == std::string_view::npos ? std::string_view() : stamp.text.substr(dot + 1);
    int64_t sec = 0, usec = 0;
    if (dot == std::string_view::npos || usec_text.size() != 6 ||
        sec_text.size() > kMaxSecondsDigits || !ParseDecimal(sec_text, &sec) ||
        !ParseDecimal(usec_text, &usec)) {
      return FailAt(stamp, "bad timestamp " + Quote(stamp.text) +
                               ": want <seconds>.<microseconds> with 6 microsecond digits, "
                               "at most 12 seconds digits");
    }
    auto bytes = ParseBytes(tokens, 1, "report");
    if (!bytes) return tl::unexpected(std::move(bytes.error()));
    if (seconds_width_ == 0) {
      seconds_width_ =
          sec_text.size() > 1 && sec_text[0] == '0' ? static_cast<int>(sec_text.size()) : 1;
    }
    devices_[found->second].reports.push_back({sec * 1'000'000 + usec, std::move(*bytes)});
    return {};
  }

  Result<HidRecording> Finish() {
    if (devices_.empty()) {
      return FailAtLine(1, std::string("no R: line: not a hid-recorder recording (expected ") +
                               std::string(kKnownPrefixes) + " lines)");
    }
    for (size_t i = 0; i < devices_.size(); ++i) {
      if (lines_[i].r == 0) {
        return FailAtLine(lines_[i].first, "device " + std::to_string(devices_[i].device_number) +
                                               " has no R: line (report descriptor)");
      }
    }
    auto source = std::make_shared<HidRecordingSource>();
    source->text = std::string(text_);
    source->parsed = devices_;
    source->seconds_width = seconds_width_ == 0 ? 6 : seconds_width_;
    source->newline = newline_;
    HidRecording recording;
    recording.devices = std::move(devices_);
    recording.source = std::move(source);
    return recording;
  }

  std::string_view text_;
  const std::string& file_;
  int64_t line_no_ = 0;
  size_t line_start_ = 0;
  std::string_view line_;
  std::string newline_ = "\n";
  int seconds_width_ = 0;  // 0 until the first E: line
  int current_ = 0;        // from the last D: line; 0 before any
  std::map<int, size_t> index_of_;
  std::vector<HidRecordedDevice> devices_;
  std::vector<DeviceLines> lines_;
};

// Writing.

void AppendInt(std::string* out, int64_t value, int min_width = 1) {
  char buf[24];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  (void)ec;
  const auto digits = static_cast<int>(end - buf);
  if (digits < min_width) out->append(static_cast<size_t>(min_width - digits), '0');
  out->append(buf, end);
}

void AppendHex(std::string* out, uint32_t value, int width) {
  static constexpr char kHex[] = "0123456789abcdef";
  char buf[8];
  int n = 0;
  do {
    buf[n++] = kHex[value & 0xf];
    value >>= 4;
  } while (value != 0 && n < 8);
  for (int i = n; i < width; ++i) out->push_back('0');
  while (n > 0) out->push_back(buf[--n]);
}

void AppendBytes(std::string* out, const std::vector<uint8_t>& bytes) {
  AppendInt(out, static_cast<int64_t>(bytes.size()));
  for (uint8_t b : bytes) {
    out->push_back(' ');
    AppendHex(out, b, 2);
  }
}

std::string Generate(const std::vector<HidRecordedDevice>& devices, int seconds_width,
                     std::string_view newline) {
  std::string out;
  for (const HidRecordedDevice& d : devices) {
    out += "D: ";
    AppendInt(&out, d.device_number);
    out += newline;
    out += "R: ";
    AppendBytes(&out, d.report_descriptor);
    out += newline;
    out += "N: " + d.name;
    out += newline;
    out += "P: " + d.phys;
    out += newline;
    out += "I: ";
    AppendHex(&out, d.bus, 1);
    out += ' ';
    AppendHex(&out, d.vendor_id, 4);
    out += ' ';
    AppendHex(&out, d.product_id, 4);
    out += newline;
  }
  // Merge the devices' reports by time; only each device's next report
  // competes, so every device keeps its own order.
  using Head = std::pair<int64_t, size_t>;  // time, device index
  std::priority_queue<Head, std::vector<Head>, std::greater<Head>> heads;
  std::vector<size_t> next(devices.size(), 0);
  for (size_t i = 0; i < devices.size(); ++i) {
    if (!devices[i].reports.empty()) heads.push({devices[i].reports[0].time_us, i});
  }
  size_t last = std::numeric_limits<size_t>::max();
  while (!heads.empty()) {
    const size_t i = heads.top().second;
    heads.pop();
    const HidRecordedReport& report = devices[i].reports[next[i]++];
    if (next[i] < devices[i].reports.size()) heads.push({devices[i].reports[next[i]].time_us, i});
    if (i != last) {
      out += "D: ";
      AppendInt(&out, devices[i].device_number);
      out += newline;
      last = i;
    }
    out += "E: ";
    AppendInt(&out, report.time_us / 1'000'000, seconds_width);
    out += '.';
    AppendInt(&out, report.time_us % 1'000'000, 6);
    out += ' ';
    AppendBytes(&out, report.bytes);
    out += newline;
  }
  return out;
}

}  // namespace

Result<HidRecording> ParseHidRecording(std::string_view text, const std::string& file_for_errors) {
  return Parser(text, file_for_errors).Run();
}

Result<HidRecording> LoadHidRecording(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return tl::unexpected(std::move(text.error()));
  return ParseHidRecording(*text, path);
}

Result<void> ValidateHidRecording(const HidRecording& recording) {
  std::set<int> numbers;
  for (size_t i = 0; i < recording.devices.size(); ++i) {
    const HidRecordedDevice& d = recording.devices[i];
    const std::string which = "device " + std::to_string(d.device_number) + " (index " +
                              std::to_string(i) + "): ";
    if (d.device_number < 0) return Fail(ErrorCode::kInvalidArgument, which + "negative number");
    if (!numbers.insert(d.device_number).second) {
      return Fail(ErrorCode::kInvalidArgument, which + "device number used twice");
    }
    if (d.name.find_first_of("\r\n") != std::string::npos) {
      return Fail(ErrorCode::kInvalidArgument, which + "name contains CR or LF");
    }
    if (d.phys.find_first_of("\r\n") != std::string::npos) {
      return Fail(ErrorCode::kInvalidArgument, which + "phys contains CR or LF");
    }
    if (d.report_descriptor.empty()) {
      return Fail(ErrorCode::kInvalidArgument, which + "empty report descriptor");
    }
    for (size_t k = 0; k < d.reports.size(); ++k) {
      const HidRecordedReport& r = d.reports[k];
      const std::string report = which + "report " + std::to_string(k) + ": ";
      if (r.bytes.empty()) return Fail(ErrorCode::kInvalidArgument, report + "empty report");
      if (r.time_us < 0 || r.time_us >= kMaxTimeUs) {
        return Fail(ErrorCode::kInvalidArgument,
                    report + "time_us " + std::to_string(r.time_us) + " outside [0, 10^18)");
      }
    }
  }
  return {};
}

std::string SerializeHidRecording(const HidRecording& recording) {
  if (recording.source == nullptr) return Generate(recording.devices, 6, "\n");
  if (recording.source->parsed == recording.devices) return recording.source->text;
  return Generate(recording.devices, recording.source->seconds_width, recording.source->newline);
}

Result<void> SaveHidRecording(const std::string& path, const HidRecording& recording) {
  if (auto ok = ValidateHidRecording(recording); !ok) {
    return tl::unexpected(ok.error().InFile(path));
  }
  return WriteFileAtomic(path, SerializeHidRecording(recording));
}

}  // namespace pb
