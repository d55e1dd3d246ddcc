// devices/tuio_listener.h: the TUIO 1.1 backend: a UDP socket that hears
// TUIO trackers and gives their touch frames.
//
//   tuio:udp://HOST:PORT   listen on HOST:PORT (default 127.0.0.1:3333)
//   tuio:                  the default, tuio:udp://127.0.0.1:3333
// It binds the loopback address unless the URI names another (0.0.0.0 for
// every interface): a TUIO tracker on the network can move the skeleton,
// so that is the user's explicit choice. Port 0 asks the system for a free
// port (port() tells which; for tests).
//
// Each datagram is an OSC packet (protocols/tuio/osc_packet.h) for the
// TUIO decoder (protocols/tuio/tuio_decoder.h). A datagram that is not
// valid OSC is counted and described (bad_packets, last_error) and the
// listener carries on. Frames carry the time the datagram arrived, in
// microseconds since Open().
//
// Ownership: the caller owns the listener; it owns its socket. Thread
// safety: one thread calls Poll().
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/result.h"
#include "protocols/tuio/tuio_decoder.h"

namespace pb {

struct TuioEndpoint {
  std::string host = "127.0.0.1";
  uint16_t port = 3333;
};

// True for URIs with the tuio: scheme.
bool IsTuioUri(std::string_view uri);
// Parses "tuio:" and "tuio:udp://HOST:PORT" (HOST an IPv4 address or
// "localhost"; IPv6 is not supported yet and says so).
Result<TuioEndpoint> ParseTuioUri(std::string_view uri);

struct TuioListenerStats {
  int64_t datagrams = 0;
  int64_t bad_packets = 0;  // not OSC; see last_error
  std::string last_error;
};

class TuioListener {
 public:
  // Binds the endpoint. kIo with the reason when the address is in use or
  // cannot be bound. `surface_mm` as for TuioDecoder.
  static Result<std::unique_ptr<TuioListener>> Open(
      const TuioEndpoint& endpoint,
      std::optional<std::pair<double, double>> surface_mm = std::nullopt);
  ~TuioListener();
  TuioListener(const TuioListener&) = delete;
  TuioListener& operator=(const TuioListener&) = delete;

  // "udp://127.0.0.1:3333", with the port actually bound.
  std::string address() const;
  uint16_t port() const { return port_; }

  // Waits up to `timeout` (at most a minute) for a datagram, then reads the
  // datagrams waiting, at most 256; returns the frames they completed
  // (possibly none).
  Result<std::vector<TuioFrame>> Poll(std::chrono::milliseconds timeout);

  const TuioDecoder& decoder() const { return decoder_; }
  const TuioListenerStats& stats() const { return stats_; }

 private:
  TuioListener(int fd, std::string host, uint16_t port,
               std::optional<std::pair<double, double>> surface_mm);

  int fd_ = -1;
  std::string host_;
  uint16_t port_ = 0;
  std::chrono::steady_clock::time_point start_;
  TuioDecoder decoder_;
  TuioListenerStats stats_;
  std::vector<uint8_t> buffer_;
};

}  // namespace pb
