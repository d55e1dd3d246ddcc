#include "protocols/tuio/osc_packet.h"

#include <lo/lo.h>

#include <cstring>
#include <memory>

namespace pb {
namespace {

constexpr char kBundleTag[8] = {'#', 'b', 'u', 'n', 'd', 'l', 'e', '\0'};

Error ParseErrorAt(int64_t offset, std::string message) {
  Error e{ErrorCode::kParse, std::move(message), {}, 0, 0, offset, {}};
  return e;
}

const char* LoErrorName(int code) {
  switch (code) {
    case LO_ESIZE: return "its size is not a multiple of 4 or it ends inside a value";
    case LO_EINVALIDPATH: return "its address is not a padded OSC string starting with '/'";
    case LO_ENOTYPE: return "it has no type tag string";
    case LO_EINVALIDTYPE: return "its type tag string is not a padded string starting with ','";
    case LO_EBADTYPE: return "its type tags name an unknown OSC type";
    case LO_EINVALIDARG: return "an argument is malformed (a string or blob runs past the end)";
    case LO_EPAD: return "a string is not padded with zeros to 4 bytes";
    case LO_ETERM: return "a string is not terminated";
    default: return "liblo could not read it";
  }
}

struct MessageDeleter {
  void operator()(lo_message m) const { lo_message_free(m); }
};

Result<OscMessage> ParseMessage(std::span<const uint8_t> bytes, int64_t offset) {
  // liblo wants a mutable buffer; it copies what it keeps, but ours is const.
  std::vector<uint8_t> copy(bytes.begin(), bytes.end());
  int result = 0;
  std::unique_ptr<std::remove_pointer_t<lo_message>, MessageDeleter> msg(
      lo_message_deserialise(copy.data(), copy.size(), &result));
  if (!msg) {
    return Fail(ParseErrorAt(offset, std::string("OSC message of ") +
                                         std::to_string(bytes.size()) + " bytes: " +
                                         LoErrorName(result)));
  }
  OscMessage out;
  out.byte_offset = offset;
  // Deserialising validated the address as a terminated string inside the
  // buffer.
  const char* path = reinterpret_cast<const char*>(copy.data());
  out.path.assign(path, strnlen(path, copy.size()));
  const char* types = lo_message_get_types(msg.get());
  const int argc = lo_message_get_argc(msg.get());
  lo_arg** argv = lo_message_get_argv(msg.get());
  out.args.reserve(static_cast<size_t>(argc));
  for (int k = 0; k < argc; ++k) {
    OscArg a;
    a.type = types[k];
    // liblo's argv points into its packed copy of the message: 4-byte
    // aligned at best, so the values are copied out, never read through
    // lo_arg (an 8-byte aligned union).
    const auto* v = reinterpret_cast<const unsigned char*>(argv[k]);
    const auto load = [v](auto* value) { std::memcpy(value, v, sizeof *value); };
    switch (a.type) {
      case LO_INT32: {
        int32_t i = 0;
        load(&i);
        a.i = i;
        break;
      }
      case LO_INT64: load(&a.i); break;
      case LO_CHAR: a.i = static_cast<int64_t>(v[0]); break;
      case LO_FLOAT: {
        float f = 0.0f;
        load(&f);
        a.d = static_cast<double>(f);
        break;
      }
      case LO_DOUBLE: load(&a.d); break;
      case LO_STRING:
      case LO_SYMBOL: a.s = reinterpret_cast<const char*>(v); break;
      case LO_TRUE: a.i = 1; break;
      case LO_FALSE: a.i = 0; break;
      default: break;  // blob, MIDI, time tag, nil, infinitum: the tag only
    }
    out.args.push_back(std::move(a));
  }
  return out;
}

uint32_t BigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

Result<void> ParseElement(std::span<const uint8_t> bytes, int64_t offset, int depth,
                          std::vector<OscMessage>* out) {
  if (bytes.size() >= sizeof kBundleTag && std::memcmp(bytes.data(), kBundleTag, 8) == 0) {
    if (depth >= kOscMaxBundleDepth) {
      return Fail(ParseErrorAt(offset, "OSC bundles nested deeper than " +
                                           std::to_string(kOscMaxBundleDepth)));
    }
    if (bytes.size() < 16) {
      return Fail(ParseErrorAt(offset, "OSC bundle of " + std::to_string(bytes.size()) +
                                           " bytes ends inside its time tag"));
    }
    size_t at = 16;
    while (at < bytes.size()) {
      const int64_t here = offset + static_cast<int64_t>(at);
      if (bytes.size() - at < 4) {
        return Fail(ParseErrorAt(here, "OSC bundle ends inside an element size"));
      }
      const uint32_t size = BigEndian32(bytes.data() + at);
      at += 4;
      if (size == 0 || size % 4 != 0) {
        return Fail(ParseErrorAt(here, "OSC bundle element size " + std::to_string(size) +
                                           " is not a positive multiple of 4"));
      }
      if (size > bytes.size() - at) {
        return Fail(ParseErrorAt(here, "OSC bundle element of " + std::to_string(size) +
                                           " bytes runs past the end of the packet (" +
                                           std::to_string(bytes.size() - at) + " bytes left)"));
      }
      auto element = ParseElement(bytes.subspan(at, size), offset + static_cast<int64_t>(at),
                                  depth + 1, out);
      if (!element) return element;
      at += size;
    }
    return {};
  }
  if (bytes.empty() || bytes[0] != '/') {
    return Fail(ParseErrorAt(offset, "OSC packet is neither a message (address starting "
                                     "with '/') nor a bundle (\"#bundle\")"));
  }
  auto msg = ParseMessage(bytes, offset);
  if (!msg) return Fail(msg.error());
  out->push_back(std::move(*msg));
  return {};
}

}  // namespace

Result<std::vector<OscMessage>> ParseOscPacket(std::span<const uint8_t> packet) {
  std::vector<OscMessage> out;
  auto parsed = ParseElement(packet, 0, 0, &out);
  if (!parsed) return Fail(parsed.error());
  return out;
}

}  // namespace pb
