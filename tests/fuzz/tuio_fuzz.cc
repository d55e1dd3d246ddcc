// tests/fuzz/tuio_fuzz.cc: libFuzzer target for the OSC packet reader and
// the TUIO decoder behind it.
//
// The input is split into datagrams at every "\n--\n" so one run can carry a
// stream of frames. Any datagram may fail, but never crash or hang; errors
// point into it. Frames from whatever parses keep contacts consistent per
// source: only a contact that is down ends, and the frame's contacts are
// exactly the ones down.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <set>
#include <span>
#include <string>
#include <string_view>

#include "protocols/tuio/osc_packet.h"
#include "protocols/tuio/tuio_decoder.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  pb::TuioDecoder decoder(size % 2 ? std::optional(std::pair{300.0, 200.0}) : std::nullopt);
  std::map<std::string, std::set<int64_t>> down;
  size_t at = 0;
  int64_t t_us = 0;
  while (at <= all.size()) {
    size_t end = all.find("\n--\n", at);
    if (end == std::string_view::npos) end = all.size();
    const auto packet = std::span<const uint8_t>(data + at, end - at);
    auto messages = pb::ParseOscPacket(packet);
    if (!messages) {
      const pb::Error& e = messages.error();
      if (e.byte_offset < 0 || static_cast<size_t>(e.byte_offset) > packet.size()) std::abort();
    } else {
      for (const pb::OscMessage& m : *messages) {
        if (m.byte_offset < 0 || static_cast<size_t>(m.byte_offset) >= packet.size()) std::abort();
      }
      for (const pb::TuioFrame& f : decoder.FeedPacket(*messages, "127.0.0.1:1", t_us)) {
        auto& ids = down[f.source];
        for (int64_t id : f.frame.ended) {
          if (ids.erase(id) != 1) std::abort();
        }
        for (int64_t id : f.frame.began) {
          if (!ids.insert(id).second) std::abort();
        }
        if (ids.size() != f.frame.contacts.size()) std::abort();
        for (const pb::TouchContact& c : f.frame.contacts) {
          if (ids.count(c.id) != 1) std::abort();
          if (c.x < 0 || c.x > decoder.axes().x.maximum || c.y < 0 ||
              c.y > decoder.axes().y.maximum) {
            std::abort();
          }
        }
      }
    }
    t_us += 1000;
    at = end + 4;
  }
  if (decoder.sources().size() > pb::kTuioMaxSources) std::abort();
  return 0;
}
