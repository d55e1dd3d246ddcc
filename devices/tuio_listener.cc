#include "devices/tuio_listener.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>

namespace pb {
namespace {

constexpr std::string_view kScheme = "tuio:";
// The largest UDP payload; TUIO bundles are far smaller.
constexpr size_t kMaxDatagram = 65536;
constexpr int kMaxDatagramsPerPoll = 256;

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

bool IsTuioUri(std::string_view uri) { return uri.substr(0, kScheme.size()) == kScheme; }

Result<TuioEndpoint> ParseTuioUri(std::string_view uri) {
  if (!IsTuioUri(uri)) return Fail(ErrorCode::kInvalidArgument, std::string(uri) + ": not a tuio: URI");
  std::string_view rest = uri.substr(kScheme.size());
  TuioEndpoint e;
  if (rest.empty()) return e;
  const auto bad = [&](const std::string& why) {
    return Fail(ErrorCode::kInvalidArgument,
                std::string(uri) + ": " + why + " (expected tuio:udp://HOST:PORT, e.g. tuio:udp://127.0.0.1:3333)");
  };
  if (rest.substr(0, 6) == "tcp://") return bad("TUIO over TCP is not supported; use udp://");
  if (rest.substr(0, 6) != "udp://") return bad("unknown transport");
  rest.remove_prefix(6);
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  if (!rest.empty() && rest.front() == '[') return bad("IPv6 addresses are not supported yet");
  const size_t colon = rest.rfind(':');
  std::string_view host = colon == std::string_view::npos ? rest : rest.substr(0, colon);
  if (colon != std::string_view::npos) {
    std::string_view port = rest.substr(colon + 1);
    unsigned value = 0;
    auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value > 65535) {
      return bad("port '" + std::string(port) + "' is not a number from 0 to 65535");
    }
    e.port = static_cast<uint16_t>(value);
  }
  if (host.empty()) return bad("no host");
  e.host = host == "localhost" ? "127.0.0.1" : std::string(host);
  in_addr addr{};
  if (inet_pton(AF_INET, e.host.c_str(), &addr) != 1) {
    return bad("host '" + std::string(host) + "' is not an IPv4 address");
  }
  return e;
}

TuioListener::TuioListener(int fd, std::string host, uint16_t port,
                           std::optional<std::pair<double, double>> surface_mm)
    : fd_(fd),
      host_(std::move(host)),
      port_(port),
      start_(std::chrono::steady_clock::now()),
      decoder_(surface_mm),
      buffer_(kMaxDatagram) {}

TuioListener::~TuioListener() {
  if (fd_ >= 0) close(fd_);
}

Result<std::unique_ptr<TuioListener>> TuioListener::Open(
    const TuioEndpoint& endpoint, std::optional<std::pair<double, double>> surface_mm) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(endpoint.port);
  if (inet_pton(AF_INET, endpoint.host.c_str(), &addr.sin_addr) != 1) {
    return Fail(ErrorCode::kInvalidArgument, "TUIO: '" + endpoint.host + "' is not an IPv4 address");
  }
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return Fail(ErrorCode::kIo, Errno("TUIO: socket"));
  const std::string where = "udp://" + endpoint.host + ":" + std::to_string(endpoint.port);
  if (bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const std::string why = Errno(("TUIO: cannot listen on " + where).c_str());
    close(fd);
    return Fail(ErrorCode::kIo, why);
  }
  socklen_t len = sizeof addr;
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    const std::string why = Errno("TUIO: getsockname");
    close(fd);
    return Fail(ErrorCode::kIo, why);
  }
  return std::unique_ptr<TuioListener>(
      new TuioListener(fd, endpoint.host, ntohs(addr.sin_port), surface_mm));
}

std::string TuioListener::address() const {
  return "udp://" + host_ + ":" + std::to_string(port_);
}

Result<std::vector<TuioFrame>> TuioListener::Poll(std::chrono::milliseconds timeout) {
  std::vector<TuioFrame> frames;
  pollfd p{fd_, POLLIN, 0};
  const int ready = poll(&p, 1, static_cast<int>(std::clamp<int64_t>(timeout.count(), 0, 60000)));
  if (ready < 0) {
    if (errno == EINTR) return frames;
    return Fail(ErrorCode::kIo, Errno("TUIO: poll"));
  }
  if (ready == 0) return frames;
  // At most kMaxDatagramsPerPoll, so a flood cannot keep the caller from
  // its deadline or Ctrl-C; the rest waits for the next call.
  for (int k = 0; k < kMaxDatagramsPerPoll; ++k) {
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    const ssize_t n = recvfrom(fd_, buffer_.data(), buffer_.size(), 0,
                               reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
      return Fail(ErrorCode::kIo, Errno("TUIO: recvfrom"));
    }
    const int64_t t_us = std::chrono::duration_cast<std::chrono::microseconds>(
                             std::chrono::steady_clock::now() - start_)
                             .count();
    ++stats_.datagrams;
    char host[INET_ADDRSTRLEN] = "?";
    inet_ntop(AF_INET, &from.sin_addr, host, sizeof host);
    const std::string sender = std::string(host) + ":" + std::to_string(ntohs(from.sin_port));
    auto messages = ParseOscPacket(std::span<const uint8_t>(buffer_.data(), static_cast<size_t>(n)));
    if (!messages) {
      ++stats_.bad_packets;
      stats_.last_error = "datagram from " + sender + ": " + messages.error().ToString();
      continue;
    }
    auto completed = decoder_.FeedPacket(*messages, sender, t_us);
    for (TuioFrame& f : completed) frames.push_back(std::move(f));
  }
  return frames;
}

}  // namespace pb
