// protocols/tuio/osc_packet.h: OSC 1.0 packets (UDP datagrams) -> messages.
//
// An OSC packet is one message, or a bundle: "#bundle\0", an 8-byte time
// tag, then elements, each a big-endian int32 size followed by that many
// bytes of a message or a nested bundle. TUIO 1.1 sends one bundle per
// frame (docs/protocols/tuio.md). This reader splits bundles itself, so it
// can say where a broken one breaks, and hands each message to liblo's
// lo_message_deserialise(), which knows every OSC type tag.
//
// Errors are kParse with the byte offset in the packet of the element that
// is wrong. Thread safety: plain values and pure functions.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/result.h"

namespace pb {

// One argument. Integers ('i', 'h', 'c') land in `i`, reals ('f', 'd') in
// `d`, strings and symbols ('s', 'S') in `s`; T/F set `i` to 1/0. Other
// types (blobs, MIDI, time tags, nil, infinitum) keep only their tag.
struct OscArg {
  char type = 0;
  int64_t i = 0;
  double d = 0.0;
  std::string s;

  bool is_int() const { return type == 'i' || type == 'h' || type == 'c'; }
  bool is_real() const { return type == 'f' || type == 'd'; }
  bool is_number() const { return is_int() || is_real(); }
  bool is_string() const { return type == 's' || type == 'S'; }
  double number() const { return is_int() ? static_cast<double>(i) : d; }

  friend bool operator==(const OscArg&, const OscArg&) = default;
};

struct OscMessage {
  std::string path;  // "/tuio/2Dcur"
  std::vector<OscArg> args;
  int64_t byte_offset = 0;  // where the message starts in its packet

  friend bool operator==(const OscMessage&, const OscMessage&) = default;
};

// Deepest bundle nesting accepted (real senders nest none).
inline constexpr int kOscMaxBundleDepth = 8;

// The messages of one packet, in order (nested bundles flattened).
Result<std::vector<OscMessage>> ParseOscPacket(std::span<const uint8_t> packet);

}  // namespace pb
