#include "protocols/evdev/libinput_recording.h"

#include <linux/input.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cstdio>
#include <exception>
#include <limits>
#include <set>
#include <utility>

#include "core/io/file.h"

namespace pb {
namespace {

// The only format version there is; the man page promises a new number
// only for incompatible changes.
constexpr int64_t kFormatVersion = 1;
constexpr int64_t kMaxSec = std::numeric_limits<int64_t>::max() / 2000000;

// The first byte of `text` that is not UTF-8, or a NUL, or npos. yaml-cpp
// reads UTF-16 and UTF-32 too (and guesses them from NULs and byte-order
// marks), which would make its positions count other bytes than ours;
// libinput writes UTF-8, so that is all we take.
size_t FirstNonUtf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == 0) return i;
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t n = 0;
    uint32_t cp = 0;
    if (c >= 0xc2 && c <= 0xdf) {
      n = 1;
      cp = c & 0x1fu;
    } else if (c >= 0xe0 && c <= 0xef) {
      n = 2;
      cp = c & 0x0fu;
    } else if (c >= 0xf0 && c <= 0xf4) {
      n = 3;
      cp = c & 0x07u;
    } else {
      return i;
    }
    if (i + n >= s.size()) return i;  // cut off
    for (size_t k = 1; k <= n; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xc0u) != 0x80u) return i;
      cp = (cp << 6) | (cc & 0x3fu);
    }
    const uint32_t min = n == 1 ? 0x80u : n == 2 ? 0x800u : 0x10000u;
    if (cp < min || cp > 0x10ffffu || (cp >= 0xd800u && cp <= 0xdfffu)) return i;
    i += n + 1;
  }
  return std::string_view::npos;
}

// A scalar for a message: at most 40 bytes, cut at a character boundary.
std::string Shown(const std::string& s) {
  if (s.size() <= 40) return s;
  size_t end = 37;
  while (end > 0 && (static_cast<unsigned char>(s[end]) & 0xc0u) == 0x80u) --end;
  return s.substr(0, end) + "...";
}

std::string Kind(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Scalar: return "'" + Shown(n.Scalar()) + "'";
    case YAML::NodeType::Null: return "nothing";
    case YAML::NodeType::Undefined: break;
  }
  return "nothing";
}

class Reader {
 public:
  // `text_bytes`: the size of the text, which bounds the work (see Spend).
  Reader(const std::string& file, int64_t skipped, size_t text_bytes)
      : file_(file), skipped_(skipped), budget_(static_cast<int64_t>(text_bytes)) {}

  Result<LibinputRecording> Run(const YAML::Node& root, std::optional<size_t> device_index) {
    if (!root.IsMap()) {
      return FailAt(root, "expected a libinput record (a YAML mapping with 'version' and "
                          "'devices'), found " + Kind(root));
    }
    LibinputRecording out;
    auto version = Required(root, "version", "");
    if (!version) return Fail(version.error());
    auto v = Int(*version, "version", 0, std::numeric_limits<int64_t>::max());
    if (!v) return Fail(v.error());
    if (*v != kFormatVersion) {
      Error e = FailAt(*version, "format version " + std::to_string(*v) +
                                     " is not supported (posebridge reads version 1; libinput "
                                     "changes the number only for incompatible formats)")
                    .value();
      e.code = ErrorCode::kUnsupported;
      return Fail(std::move(e));
    }
    out.format_version = *v;
    auto ndevices = Required(root, "ndevices", "");
    if (!ndevices) return Fail(ndevices.error());
    auto nd = Int(*ndevices, "ndevices", 0, std::numeric_limits<int32_t>::max());
    if (!nd) return Fail(nd.error());
    out.declared_devices = *nd;
    auto libinput = Optional(root, "libinput", "");
    if (!libinput) return Fail(libinput.error());
    if (*libinput && (*libinput)->IsMap()) {
      auto lv = Optional(**libinput, "version", "libinput.");
      if (!lv) return Fail(lv.error());
      if (*lv && (*lv)->IsScalar()) out.libinput_version = (*lv)->Scalar();
    }

    auto devices = Required(root, "devices", "");
    if (!devices) return Fail(devices.error());
    if (!devices->IsSequence() || devices->size() == 0) {
      return FailAt(*devices, "devices: expected a list of devices, found " +
                                  (devices->IsSequence() ? std::string("an empty list")
                                                         : Kind(*devices)));
    }
    std::vector<std::pair<std::string, EvemuRecording>> parsed;
    for (size_t i = 0; i < devices->size(); ++i) {
      if (auto ok = Spend((*devices)[i]); !ok) return Fail(ok.error());
      auto d = Device((*devices)[i], "devices[" + std::to_string(i) + "]");
      if (!d) return Fail(d.error());
      parsed.push_back(std::move(*d));
    }
    out.device_count = parsed.size();
    if (device_index) {
      if (*device_index >= parsed.size()) {
        Error e{ErrorCode::kOutOfRange,
                "device " + std::to_string(*device_index) + " asked for, but the recording has " +
                    std::to_string(parsed.size()) + " (numbered from 0)",
                file_, 0, 0, -1, {}};
        return Fail(std::move(e));
      }
      out.device_index = *device_index;
    } else {
      out.device_index = 0;
      for (size_t i = 0; i < parsed.size(); ++i) {
        if (parsed[i].second.device.HasCode(EV_ABS, ABS_MT_POSITION_X)) {
          out.device_index = i;
          break;
        }
      }
    }
    out.node = std::move(parsed[out.device_index].first);
    out.recording = std::move(parsed[out.device_index].second);
    return out;
  }

  // An error at `mark` (0-based in the text yaml-cpp was given). yaml-cpp
  // has no position for an empty document (and for errors not about a
  // place); those point at the start.
  tl::unexpected<Error> FailAtMark(const YAML::Mark& mark, std::string message) const {
    Error e{ErrorCode::kParse, std::move(message), file_, 1, 1, skipped_, {}};
    if (!mark.is_null() && mark.pos >= 0) {
      e.line = mark.line + 1;
      e.column = mark.column + 1;
      e.byte_offset = mark.pos + skipped_;
    }
    return tl::unexpected(std::move(e));
  }

 private:
  // yaml-cpp puts an empty value (`name:`) where the next token starts,
  // often the next line; such errors point at the value's key instead.
  tl::unexpected<Error> FailAt(const YAML::Node& n, std::string message) const {
    if (n.IsNull()) {
      for (const auto& [value, key_mark] : null_values_) {
        if (value.is(n)) return FailAtMark(key_mark, std::move(message));
      }
    }
    return FailAtMark(n.Mark(), std::move(message));
  }

  // `map`'s value for `key`, or nullopt; a key given twice is an error
  // (yaml-cpp keeps both, and which one counts would be a guess).
  Result<std::optional<YAML::Node>> Optional(const YAML::Node& map, const char* key,
                                             const std::string& path) {
    std::optional<YAML::Node> found;
    for (auto it = map.begin(); it != map.end(); ++it) {
      if (!it->first.IsScalar() || it->first.Scalar() != key) continue;
      if (found) return FailAt(it->first, path + key + ": the key appears twice");
      found = it->second;
      if (found->IsNull()) null_values_.emplace_back(*found, it->first.Mark());
    }
    return found;
  }

  Result<YAML::Node> Required(const YAML::Node& map, const char* key,
                              const std::string& path) {
    auto v = Optional(map, key, path);
    if (!v) return Fail(v.error());
    if (!*v) {
      return FailAt(map, (path.empty() ? std::string() : path.substr(0, path.size() - 1) + ": ") +
                             "missing key '" + key + "'");
    }
    return **v;
  }

  Result<int64_t> Int(const YAML::Node& n, const std::string& what, int64_t lo,
                      int64_t hi) const {
    if (!n.IsScalar()) return FailAt(n, what + ": expected an integer, found " + Kind(n));
    std::string_view s = n.Scalar();
    const std::string shown = Shown(n.Scalar());
    if (s.size() > 1 && s.front() == '+' && s[1] != '-') s.remove_prefix(1);
    int64_t v = 0;
    const char* end = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(s.data(), end, v);
    if (s.empty() || ptr != end || (ec != std::errc() && ec != std::errc::result_out_of_range)) {
      return FailAt(n, what + ": '" + shown + "' is not a decimal integer");
    }
    if (ec == std::errc::result_out_of_range || v < lo || v > hi) {
      return FailAt(n, what + ": " + shown + " is out of range (" + std::to_string(lo) + ".." +
                           std::to_string(hi) + ")");
    }
    return v;
  }

  Result<YAML::Node> List(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence()) return FailAt(n, what + ": expected a list, found " + Kind(n));
    return n;
  }

  static void SetBit(std::vector<uint8_t>* bits, int64_t bit) {
    const auto byte = static_cast<size_t>(bit / 8);
    if (bits->size() <= byte) bits->resize(byte + 1, 0);
    (*bits)[byte] = static_cast<uint8_t>((*bits)[byte] | (1u << (bit % 8)));
  }

  Result<std::pair<std::string, EvemuRecording>> Device(const YAML::Node& dev,
                                                        const std::string& path) {
    if (!dev.IsMap()) {
      return FailAt(dev, path + ": expected a device (a mapping with 'evdev' and 'events'), "
                                "found " + Kind(dev));
    }
    std::string node;
    auto n = Optional(dev, "node", path + ".");
    if (!n) return Fail(n.error());
    if (*n) {
      if (!(*n)->IsScalar()) {
        return FailAt(**n, path + ".node: expected a device node path, found " + Kind(**n));
      }
      node = (*n)->Scalar();
    }
    EvemuRecording rec;
    rec.has_description = true;
    auto evdev = Required(dev, "evdev", path + ".");
    if (!evdev) return Fail(evdev.error());
    if (auto ok = Description(*evdev, path + ".evdev", &rec.device); !ok) {
      return Fail(ok.error());
    }
    auto events = Required(dev, "events", path + ".");
    if (!events) return Fail(events.error());
    if (auto ok = Events(*events, path + ".events", &rec.events); !ok) return Fail(ok.error());
    return std::make_pair(std::move(node), std::move(rec));
  }

  Result<void> Description(const YAML::Node& ev, const std::string& path, EvdevDeviceInfo* d) {
    if (!ev.IsMap()) return FailAt(ev, path + ": expected a mapping, found " + Kind(ev));
    const std::string p = path + ".";

    auto name = Required(ev, "name", p);
    if (!name) return Fail(name.error());
    if (!name->IsScalar()) {
      return FailAt(*name, p + "name: expected the device name, found " + Kind(*name));
    }
    d->name = name->Scalar();
    if (FirstNonUtf8(d->name) != std::string_view::npos) {
      return FailAt(*name, p + "name: not UTF-8 text once its escapes are read");
    }

    auto id = Required(ev, "id", p);
    if (!id) return Fail(id.error());
    if (auto l = List(*id, p + "id"); !l) return Fail(l.error());
    if (id->size() != 4) {
      return FailAt(*id, p + "id: expected [bus, vendor, product, version], found " +
                             std::to_string(id->size()) + " numbers");
    }
    uint16_t* ids[] = {&d->bus, &d->vendor, &d->product, &d->version};
    const char* id_names[] = {"bus", "vendor", "product", "version"};
    for (size_t i = 0; i < 4; ++i) {
      auto v = Int((*id)[i], p + "id: " + id_names[i], 0, 0xffff);
      if (!v) return Fail(v.error());
      *ids[i] = static_cast<uint16_t>(*v);
    }

    auto codes = Required(ev, "codes", p);
    if (!codes) return Fail(codes.error());
    if (!codes->IsMap()) {
      return FailAt(*codes, p + "codes: expected a mapping of event types to code lists, "
                                "found " + Kind(*codes));
    }
    std::vector<uint8_t> types;
    std::set<int64_t> seen_types;
    for (auto it = codes->begin(); it != codes->end(); ++it) {
      auto type = Int(it->first, p + "codes: event type", 0, EV_MAX);
      if (!type) return Fail(type.error());
      if (!seen_types.insert(*type).second) {
        return FailAt(it->first, p + "codes: event type " + std::to_string(*type) +
                                     " appears twice");
      }
      const std::string cp = p + "codes." + std::to_string(*type);
      if (auto l = List(it->second, cp); !l) return Fail(l.error());
      SetBit(&types, *type);
      std::vector<uint8_t> bits;
      for (size_t i = 0; i < it->second.size(); ++i) {
        auto code = Int(it->second[i], cp + "[" + std::to_string(i) + "]", 0, KEY_MAX);
        if (!code) return Fail(code.error());
        SetBit(&bits, *code);
      }
      // EV_SYN's list is its codes (libevdev reports all of 0..SYN_MAX);
      // type 0 of the description holds the supported types instead.
      if (*type != EV_SYN && !bits.empty()) d->codes[static_cast<uint16_t>(*type)] = bits;
    }
    if (!types.empty()) d->codes[EV_SYN] = types;

    auto absinfo = Optional(ev, "absinfo", p);
    if (!absinfo) return Fail(absinfo.error());
    if (*absinfo) {
      const YAML::Node& a = **absinfo;
      if (!a.IsMap()) {
        return FailAt(a, p + "absinfo: expected a mapping of ABS codes to [min, max, fuzz, "
                             "flat, resolution], found " + Kind(a));
      }
      for (auto it = a.begin(); it != a.end(); ++it) {
        auto code = Int(it->first, p + "absinfo: ABS code", 0, ABS_MAX);
        if (!code) return Fail(code.error());
        const auto c = static_cast<uint16_t>(*code);
        if (d->abs.count(c) != 0) {
          return FailAt(it->first, p + "absinfo: ABS code " + std::to_string(c) +
                                       " appears twice");
        }
        const std::string ap = p + "absinfo." + std::to_string(c);
        if (auto l = List(it->second, ap); !l) return Fail(l.error());
        if (it->second.size() != 5) {
          return FailAt(it->second, ap + ": expected [min, max, fuzz, flat, resolution], found " +
                                        std::to_string(it->second.size()) + " numbers");
        }
        EvdevAbsInfo info;
        int32_t* fields[] = {&info.minimum, &info.maximum, &info.fuzz, &info.flat,
                             &info.resolution};
        const char* field_names[] = {"min", "max", "fuzz", "flat", "resolution"};
        for (size_t i = 0; i < 5; ++i) {
          auto v = Int(it->second[i], ap + ": " + field_names[i],
                       std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max());
          if (!v) return Fail(v.error());
          *fields[i] = static_cast<int32_t>(*v);
        }
        if (info.minimum > info.maximum) {
          return FailAt(it->second[0], ap + ": minimum " + std::to_string(info.minimum) +
                                           " is above maximum " + std::to_string(info.maximum));
        }
        d->abs[c] = info;
      }
    }
    // libinput replay needs an absinfo for every axis it enables; so do we.
    for (unsigned code = 0; code <= ABS_MAX; ++code) {
      const auto c = static_cast<uint16_t>(code);
      if (!d->HasCode(EV_ABS, c) || d->abs.count(c) != 0) continue;
      if (!*absinfo) {
        return FailAt(ev, path + ": missing key 'absinfo' (codes has EV_ABS code " +
                              std::to_string(code) + ")");
      }
      return FailAt(**absinfo, p + "absinfo: ABS code " + std::to_string(code) +
                                   " is in codes but has no [min, max, fuzz, flat, resolution]");
    }

    auto props = Required(ev, "properties", p);
    if (!props) return Fail(props.error());
    if (auto l = List(*props, p + "properties"); !l) return Fail(l.error());
    for (size_t i = 0; i < props->size(); ++i) {
      auto v = Int((*props)[i], p + "properties[" + std::to_string(i) + "]", 0, INPUT_PROP_MAX);
      if (!v) return Fail(v.error());
      SetBit(&d->properties, *v);
    }
    return {};
  }

  Result<void> Events(const YAML::Node& events, const std::string& path,
                      std::vector<EvdevEvent>* out) {
    if (events.IsNull()) return {};  // a device that sent nothing
    if (auto l = List(events, path); !l) return Fail(l.error());
    int64_t first_us = 0, last_us = 0;
    for (size_t i = 0; i < events.size(); ++i) {
      const YAML::Node item = events[i];
      if (auto ok = Spend(item); !ok) return Fail(ok.error());
      const std::string ip = path + "[" + std::to_string(i) + "]";
      if (!item.IsMap()) {
        return FailAt(item, ip + ": expected a mapping like '- evdev: [...]', found " +
                                Kind(item));
      }
      auto frame = Optional(item, "evdev", ip + ".");
      if (!frame) return Fail(frame.error());
      if (!*frame || (*frame)->IsNull()) continue;  // libinput: or hid: events
      const YAML::Node& f = **frame;
      const std::string fp = ip + ".evdev";
      if (auto l = List(f, fp); !l) return Fail(l.error());
      for (size_t k = 0; k < f.size(); ++k) {
        const YAML::Node e = f[k];
        if (auto ok = Spend(e); !ok) return Fail(ok.error());
        const std::string ep = fp + "[" + std::to_string(k) + "]";
        if (!e.IsSequence() || e.size() != 5) {
          return FailAt(e, ep + ": expected an event [sec, usec, type, code, value], found " +
                               (e.IsSequence() ? std::to_string(e.size()) + " fields"
                                               : Kind(e)));
        }
        auto sec = Int(e[0], ep + ": sec", 0, kMaxSec);
        if (!sec) return Fail(sec.error());
        auto usec = Int(e[1], ep + ": usec", 0, 999999);
        if (!usec) return Fail(usec.error());
        auto type = Int(e[2], ep + ": type", 0, 0xffff);
        if (!type) return Fail(type.error());
        auto code = Int(e[3], ep + ": code", 0, 0xffff);
        if (!code) return Fail(code.error());
        auto value = Int(e[4], ep + ": value", std::numeric_limits<int32_t>::min(),
                         std::numeric_limits<int32_t>::max());
        if (!value) return Fail(value.error());
        const int64_t t = *sec * 1000000 + *usec;
        if (out->empty()) first_us = t;
        if (t < last_us) {
          char when[48];
          std::snprintf(when, sizeof when, "%lld.%06lld", static_cast<long long>(*sec),
                        static_cast<long long>(*usec));
          return FailAt(e[0], ep + ": time " + when + " goes back in time");
        }
        last_us = t;
        out->push_back(EvdevEvent{t - first_us, static_cast<uint16_t>(*type),
                                  static_cast<uint16_t>(*code), static_cast<int32_t>(*value)});
      }
    }
    return {};
  }

  // Every device, frame and event read costs one unit of a budget of one
  // per byte of text. Written out, each takes more than a byte, so only
  // YAML aliases (*name, a node repeated without being written again) can
  // exhaust it: 1 MB of nested aliases would otherwise stand for 10^10
  // events.
  Result<void> Spend(const YAML::Node& n) {
    if (--budget_ >= 0) return {};
    return FailAt(n, "more devices, frames and events than the text can hold: YAML aliases "
                     "(*name) repeat them; a libinput recording writes each one out");
  }

  const std::string& file_;
  int64_t skipped_ = 0;  // bytes before what yaml-cpp saw (a byte-order mark)
  int64_t budget_ = 0;
  std::vector<std::pair<YAML::Node, YAML::Mark>> null_values_;  // looked-up empty values
};

// YAML double-quoted scalar text for `s` (valid UTF-8): quotes, backslashes,
// control characters and the characters YAML counts as line breaks are
// escaped, everything else is written as it is.
std::string Quoted(std::string_view s) {
  std::string out = "\"";
  char buf[16];
  for (size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else if (c == 0xc2 && i + 1 < s.size() &&
               static_cast<unsigned char>(s[i + 1]) >= 0x80 &&
               static_cast<unsigned char>(s[i + 1]) <= 0x9f) {  // C1 controls, NEL
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(s[i + 1]));
      out += buf;
      ++i;
    } else if (c == 0xe2 && i + 2 < s.size() && static_cast<unsigned char>(s[i + 1]) == 0x80 &&
               (static_cast<unsigned char>(s[i + 2]) == 0xa8 ||
                static_cast<unsigned char>(s[i + 2]) == 0xa9)) {  // U+2028, U+2029
      out += static_cast<unsigned char>(s[i + 2]) == 0xa8 ? "\\L" : "\\P";
      i += 2;
    } else if (c == 0xef && i + 2 < s.size() && static_cast<unsigned char>(s[i + 1]) == 0xbb &&
               static_cast<unsigned char>(s[i + 2]) == 0xbf) {  // U+FEFF
      out += "\\uFEFF";
      i += 2;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += '"';
  return out;
}

// A device node as libinput writes it (plain, /dev/input/event5); anything
// that is not such a path is quoted, so YAML reads back the same string
// (a plain `null` would read as nothing, `1:` as a mapping).
std::string NodeScalar(std::string_view node) {
  bool plain = !node.empty() && node.front() == '/';
  for (char c : node) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '/' || c == '_' || c == '.' || c == '-';
    plain = plain && ok;
  }
  return plain ? std::string(node) : Quoted(node);
}

void AppendCodes(std::string* out, const std::vector<uint8_t>& bits, size_t limit) {
  const char* sep = "";
  for (size_t bit = 0; bit < bits.size() * 8 && bit <= limit; ++bit) {
    if (((static_cast<unsigned>(bits[bit / 8]) >> (bit % 8)) & 1u) == 0) continue;
    *out += sep;
    *out += std::to_string(bit);
    sep = ", ";
  }
}

}  // namespace

Result<LibinputRecording> ParseLibinputRecording(std::string_view text,
                                                 const std::string& file_for_errors,
                                                 std::optional<size_t> device_index) {
  int64_t skipped = 0;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") {  // a UTF-8 byte-order mark
    text.remove_prefix(3);
    skipped = 3;
  }
  Reader reader(file_for_errors, skipped, text.size());
  if (const size_t bad = FirstNonUtf8(text); bad != std::string_view::npos) {
    Error e{ErrorCode::kParse, "", file_for_errors, 0, 0, -1, {}};
    char buf[8];
    std::snprintf(buf, sizeof buf, "%02x", static_cast<unsigned char>(text[bad]));
    e.message = std::string("not UTF-8 text: byte 0x") + buf +
                " (libinput record writes UTF-8 YAML)";
    LineColumnAt(text, static_cast<int64_t>(bad), &e.line, &e.column);
    e.byte_offset = static_cast<int64_t>(bad) + skipped;
    return Fail(std::move(e));
  }
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    return reader.Run(root, device_index);
  } catch (const YAML::Exception& e) {
    return reader.FailAtMark(e.mark, "YAML: " + e.msg);
  } catch (const std::exception& e) {
    return reader.FailAtMark(YAML::Mark::null_mark(), std::string("YAML: ") + e.what());
  }
}

Result<LibinputRecording> LoadLibinputRecording(const std::string& path,
                                                std::optional<size_t> device_index) {
  Result<std::string> text = ReadFile(path);
  if (!text) return Fail(text.error());
  return ParseLibinputRecording(*text, path, device_index);
}

std::string SerializeLibinputRecording(const EvemuRecording& rec, std::string_view node) {
  const EvdevDeviceInfo& d = rec.device;
  std::string out =
      "# libinput record\n"
      "# Written by posebridge in the layout of libinput's tools/libinput-record.c\n"
      "version: 1\n"
      "ndevices: 1\n"
      "libinput:\n"
      "  version: \"posebridge\"\n"
      "  git: \"unknown\"\n"
      "system:\n"
      "  kernel: \"unknown\"\n"
      "  dmi: \"unknown\"\n"
      "devices:\n";
  out += "- node: " + NodeScalar(node) + "\n";
  out += "  evdev:\n";
  out += "    name: " + Quoted(d.name) + "\n";
  out += "    id: [" + std::to_string(d.bus) + ", " + std::to_string(d.vendor) + ", " +
         std::to_string(d.product) + ", " + std::to_string(d.version) + "]\n";
  // Every type the type mask names, and any other type with codes.
  std::set<uint16_t> types;
  if (auto it = d.codes.find(EV_SYN); it != d.codes.end()) {
    for (size_t bit = 0; bit < it->second.size() * 8 && bit <= EV_MAX; ++bit) {
      if (((static_cast<unsigned>(it->second[bit / 8]) >> (bit % 8)) & 1u) != 0) {
        types.insert(static_cast<uint16_t>(bit));
      }
    }
  }
  for (const auto& [type, bits] : d.codes) {
    if (type == EV_SYN || type > EV_MAX) continue;
    for (uint8_t b : bits) {
      if (b != 0) {
        types.insert(type);
        break;
      }
    }
  }
  out += "    codes:\n";
  for (uint16_t type : types) {
    out += "      " + std::to_string(type) + ": [";
    if (type == EV_SYN) {
      std::vector<uint8_t> all_syn{0xff, 0xff};  // libevdev reports 0..SYN_MAX
      AppendCodes(&out, all_syn, SYN_MAX);
    } else if (auto it = d.codes.find(type); it != d.codes.end()) {
      AppendCodes(&out, it->second, KEY_MAX);
    }
    out += "]\n";
  }
  if (types.count(EV_ABS) != 0 || !d.abs.empty()) {
    out += "    absinfo:\n";
    for (const auto& [code, a] : d.abs) {
      out += "      " + std::to_string(code) + ": [" + std::to_string(a.minimum) + ", " +
             std::to_string(a.maximum) + ", " + std::to_string(a.fuzz) + ", " +
             std::to_string(a.flat) + ", " + std::to_string(a.resolution) + "]\n";
    }
  }
  out += "    properties: [";
  AppendCodes(&out, d.properties, INPUT_PROP_MAX);
  out += "]\n";
  out += "  events:\n";
  // One `- evdev:` list per kernel frame, each ending with its SYN_REPORT.
  bool open = false;
  char buf[96];
  for (const EvdevEvent& e : rec.events) {
    if (!open) {
      out += "  - evdev:\n";
      open = true;
    }
    std::snprintf(buf, sizeof buf, "    - [%3lld, %6lld, %3u, %3u, %7d]\n",
                  static_cast<long long>(e.time_us / 1000000),
                  static_cast<long long>(e.time_us % 1000000), unsigned{e.type},
                  unsigned{e.code}, e.value);
    out += buf;
    if (e.type == EV_SYN && e.code == SYN_REPORT) open = false;
  }
  return out;
}

}  // namespace pb
