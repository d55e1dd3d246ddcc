// The TUIO backend over real loopback UDP: packets sent by liblo's
// lo_send_bundle, heard by TuioListener.
#include "devices/tuio_listener.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <thread>

#include "tests/helpers/tuio_packets.h"

namespace pb {
namespace {

using testing::TuioBundle;

TEST(TuioUri, ParsesTheDefaultAndExplicitEndpoints) {
  auto d = ParseTuioUri("tuio:");
  ASSERT_TRUE(d) << d.error().ToString();
  EXPECT_EQ(d->host, "127.0.0.1");  // loopback unless told otherwise
  EXPECT_EQ(d->port, 3333);
  auto e = ParseTuioUri("tuio:udp://0.0.0.0:3334/");
  ASSERT_TRUE(e) << e.error().ToString();
  EXPECT_EQ(e->host, "0.0.0.0");
  EXPECT_EQ(e->port, 3334);
  auto l = ParseTuioUri("tuio:udp://localhost");
  ASSERT_TRUE(l);
  EXPECT_EQ(l->host, "127.0.0.1");
  EXPECT_EQ(l->port, 3333);
  EXPECT_TRUE(IsTuioUri("tuio:udp://127.0.0.1:1"));
  EXPECT_FALSE(IsTuioUri("hid:1209:0001"));
}

TEST(TuioUri, SaysWhatIsWrongWithABadOne) {
  auto r = ParseTuioUri("tuio:udp://127.0.0.1:99999");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("port '99999' is not a number from 0 to 65535"),
            std::string::npos);
  r = ParseTuioUri("tuio:tcp://127.0.0.1:3333");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("TCP is not supported"), std::string::npos);
  r = ParseTuioUri("tuio:udp://[::1]:3333");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("IPv6"), std::string::npos);
  r = ParseTuioUri("tuio:udp://table.local:3333");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not an IPv4 address"), std::string::npos);
}

// Polls until `n` frames came or two seconds passed.
std::vector<TuioFrame> PollFor(TuioListener* l, size_t n) {
  std::vector<TuioFrame> all;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (all.size() < n && std::chrono::steady_clock::now() < deadline) {
    auto got = l->Poll(std::chrono::milliseconds(50));
    EXPECT_TRUE(got) << got.error().ToString();
    if (!got) break;
    for (auto& f : *got) all.push_back(std::move(f));
  }
  return all;
}

TEST(TuioListener, HearsRealOscPacketsOnLoopback) {
  auto listener = TuioListener::Open(TuioEndpoint{"127.0.0.1", 0}, std::pair{300.0, 200.0});
  ASSERT_TRUE(listener) << listener.error().ToString();
  TuioListener& l = **listener;
  ASSERT_NE(l.port(), 0);
  EXPECT_EQ(l.address(), "udp://127.0.0.1:" + std::to_string(l.port()));

  lo_address to = lo_address_new("127.0.0.1", std::to_string(l.port()).c_str());
  ASSERT_NE(to, nullptr);
  // A finger drags from the left third to the middle, then lifts.
  for (int32_t k = 0; k <= 10; ++k) {
    TuioBundle b;
    b.Source("test@127.0.0.1").Alive({42}).Set({42, 0.3f + 0.02f * static_cast<float>(k), 0.5f});
    b.Fseq(k + 1);
    ASSERT_GT(lo_send_bundle(to, b.get()), 0) << lo_address_errstr(to);
  }
  TuioBundle lift;
  lift.Source("test@127.0.0.1").Alive({}).Fseq(12);
  ASSERT_GT(lo_send_bundle(to, lift.get()), 0);
  // Not OSC at all: counted, described, and the listener carries on.
  ASSERT_GT(lo_send(to, "/ping", "i", 1), 0);
  lo_address_free(to);

  auto frames = PollFor(&l, 12);
  ASSERT_EQ(frames.size(), 12u);
  EXPECT_EQ(frames[0].source, "test@127.0.0.1");
  ASSERT_EQ(frames[0].frame.began.size(), 1u);
  const int64_t id = frames[0].frame.began[0];
  EXPECT_NEAR(l.decoder().axes().XMm(frames[0].frame.contacts[0].x), 90.0, 0.01);
  EXPECT_NEAR(l.decoder().axes().XMm(frames[10].frame.contacts[0].x), 150.0, 0.01);
  EXPECT_NEAR(l.decoder().axes().YMm(frames[10].frame.contacts[0].y), 100.0, 0.01);
  EXPECT_EQ(frames[11].frame.ended, std::vector<int64_t>{id});
  for (size_t k = 1; k < frames.size(); ++k) {
    EXPECT_GE(frames[k].frame.time_us, frames[k - 1].frame.time_us);
  }
  // The lone /ping message is another profile, not a broken packet.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (l.decoder().stats().other_messages == 0 && std::chrono::steady_clock::now() < deadline) {
    ASSERT_TRUE(l.Poll(std::chrono::milliseconds(50)));
  }
  EXPECT_EQ(l.decoder().stats().other_messages, 1);
  EXPECT_EQ(l.stats().bad_packets, 0);
}

TEST(TuioListener, CountsAndDescribesDatagramsThatAreNotOsc) {
  auto listener = TuioListener::Open(TuioEndpoint{"127.0.0.1", 0});
  ASSERT_TRUE(listener) << listener.error().ToString();
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons((*listener)->port());
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const char junk[] = "GET / HTTP/1.0\r\n\r\n";
  ASSERT_EQ(sendto(fd, junk, sizeof junk - 1, 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
            static_cast<ssize_t>(sizeof junk - 1));
  close(fd);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while ((*listener)->stats().datagrams == 0 && std::chrono::steady_clock::now() < deadline) {
    ASSERT_TRUE((*listener)->Poll(std::chrono::milliseconds(50)));
  }
  EXPECT_EQ((*listener)->stats().bad_packets, 1);
  EXPECT_NE((*listener)->stats().last_error.find("datagram from 127.0.0.1:"), std::string::npos);
  EXPECT_NE((*listener)->stats().last_error.find("neither a message"), std::string::npos)
      << (*listener)->stats().last_error;
}

TEST(TuioListener, SaysWhenThePortIsTaken) {
  auto first = TuioListener::Open(TuioEndpoint{"127.0.0.1", 0});
  ASSERT_TRUE(first);
  auto second = TuioListener::Open(TuioEndpoint{"127.0.0.1", (*first)->port()});
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, ErrorCode::kIo);
  EXPECT_NE(second.error().message.find("cannot listen on udp://127.0.0.1:"), std::string::npos);
  EXPECT_NE(second.error().message.find("in use"), std::string::npos) << second.error().message;
}

}  // namespace
}  // namespace pb
