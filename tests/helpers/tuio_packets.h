// tests/helpers/tuio_packets.h: real TUIO 1.1 packets, serialised by liblo
// (an OSC implementation that is not ours), for the decoder, listener and
// CLI tests.
#pragma once

#include <lo/lo.h>

#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

namespace pb::testing {

struct TuioCursorSet {
  int32_t session_id;
  float x, y;  // 0..1, y down
};

// A bundle as liblo builds it, message by message. A TUIO frame is
// [Source], Alive, Set..., Fseq; TuioFrameBytes() builds exactly that.
class TuioBundle {
 public:
  TuioBundle() : bundle_(lo_bundle_new(LO_TT_IMMEDIATE)) {}
  TuioBundle& Source(const std::string& name) {
    lo_message m = lo_message_new();
    lo_message_add_string(m, "source");
    lo_message_add_string(m, name.c_str());
    return Add("/tuio/2Dcur", m);
  }
  TuioBundle& Alive(const std::vector<int32_t>& ids) {
    lo_message m = lo_message_new();
    lo_message_add_string(m, "alive");
    for (int32_t id : ids) lo_message_add_int32(m, id);
    return Add("/tuio/2Dcur", m);
  }
  TuioBundle& Set(const TuioCursorSet& s) {
    lo_message m = lo_message_new();
    lo_message_add_string(m, "set");
    lo_message_add_int32(m, s.session_id);
    lo_message_add_float(m, s.x);
    lo_message_add_float(m, s.y);
    lo_message_add_float(m, 0.0f);  // X, Y: velocity
    lo_message_add_float(m, 0.0f);
    lo_message_add_float(m, 0.0f);  // m: acceleration
    return Add("/tuio/2Dcur", m);
  }
  TuioBundle& Fseq(int32_t fseq) {
    lo_message m = lo_message_new();
    lo_message_add_string(m, "fseq");
    lo_message_add_int32(m, fseq);
    return Add("/tuio/2Dcur", m);
  }
  // Any message: other profiles, broken ones. The bundle takes `m`.
  TuioBundle& Add(const char* path, lo_message m) {
    lo_bundle_add_message(bundle_, path, m);
    return *this;
  }
  ~TuioBundle() { lo_bundle_free_recursive(bundle_); }
  TuioBundle(const TuioBundle&) = delete;
  TuioBundle& operator=(const TuioBundle&) = delete;

  lo_bundle get() const { return bundle_; }

  std::vector<uint8_t> Bytes() const {
    size_t size = 0;
    void* data = lo_bundle_serialise(bundle_, nullptr, &size);
    std::vector<uint8_t> out(static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
    std::free(data);
    return out;
  }

 private:
  lo_bundle bundle_;
};

inline std::vector<uint8_t> TuioFrameBytes(const std::vector<int32_t>& alive,
                                           const std::vector<TuioCursorSet>& sets, int32_t fseq,
                                           std::optional<std::string> source = std::nullopt) {
  TuioBundle b;
  if (source) b.Source(*source);
  b.Alive(alive);
  for (const TuioCursorSet& s : sets) b.Set(s);
  b.Fseq(fseq);
  return b.Bytes();
}

}  // namespace pb::testing
