// TUIO 1.1 decoding: OSC packets serialised by liblo -> touch frames.
#include "protocols/tuio/tuio_decoder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "protocols/tuio/osc_packet.h"
#include "tests/helpers/tuio_packets.h"

namespace pb {
namespace {

using testing::TuioBundle;
using testing::TuioFrameBytes;

std::vector<OscMessage> Parse(const std::vector<uint8_t>& bytes) {
  auto m = ParseOscPacket(bytes);
  EXPECT_TRUE(m.has_value()) << m.error().ToString();
  return m ? *m : std::vector<OscMessage>{};
}

// Feeds one packet; expects it to complete exactly `n` frames.
std::vector<TuioFrame> Feed(TuioDecoder* d, const std::vector<uint8_t>& bytes, int64_t t_us = 0,
                            std::string_view sender = "127.0.0.1:50000") {
  return d->FeedPacket(Parse(bytes), sender, t_us);
}

TuioFrame One(TuioDecoder* d, const std::vector<uint8_t>& bytes, int64_t t_us = 0) {
  auto frames = Feed(d, bytes, t_us);
  EXPECT_EQ(frames.size(), 1u);
  return frames.empty() ? TuioFrame{} : frames[0];
}

std::vector<int64_t> Ids(const TouchFrame& f) {
  std::vector<int64_t> ids;
  for (const TouchContact& c : f.contacts) ids.push_back(c.id);
  return ids;
}

TEST(OscPacket, ReadsTheMessagesOfABundleInOrder) {
  const auto msgs = Parse(TuioFrameBytes({7}, {{7, 0.5f, 0.25f}}, 12, "tracker@10.0.0.2"));
  ASSERT_EQ(msgs.size(), 4u);
  EXPECT_EQ(msgs[0].path, "/tuio/2Dcur");
  ASSERT_EQ(msgs[0].args.size(), 2u);
  EXPECT_EQ(msgs[0].args[1].s, "tracker@10.0.0.2");
  ASSERT_EQ(msgs[2].args.size(), 7u);
  EXPECT_EQ(msgs[2].args[0].s, "set");
  EXPECT_EQ(msgs[2].args[1].type, 'i');
  EXPECT_EQ(msgs[2].args[1].i, 7);
  EXPECT_EQ(msgs[2].args[2].type, 'f');
  EXPECT_DOUBLE_EQ(msgs[2].args[2].d, 0.5);
  EXPECT_EQ(msgs[3].args[1].i, 12);
  // 16 bytes of bundle header, then each element's 4-byte size.
  EXPECT_EQ(msgs[0].byte_offset, 20);
}

TEST(OscPacket, ReadsASingleMessageAndNestedBundles) {
  lo_message m = lo_message_new();
  lo_message_add_string(m, "alive");
  lo_message_add_int64(m, 5);
  lo_message_add_double(m, 0.125);
  size_t size = 0;
  void* raw = lo_message_serialise(m, "/tuio/2Dcur", nullptr, &size);
  std::vector<uint8_t> single(static_cast<uint8_t*>(raw), static_cast<uint8_t*>(raw) + size);
  std::free(raw);
  lo_message_free(m);
  const auto msgs = Parse(single);
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(msgs[0].args[1].type, 'h');
  EXPECT_EQ(msgs[0].args[1].i, 5);
  EXPECT_DOUBLE_EQ(msgs[0].args[2].d, 0.125);

  lo_bundle outer = lo_bundle_new(LO_TT_IMMEDIATE);
  lo_bundle inner = lo_bundle_new(LO_TT_IMMEDIATE);
  lo_message a = lo_message_new();
  lo_message_add_int32(a, 1);
  lo_message b = lo_message_new();
  lo_message_add_int32(b, 2);
  lo_bundle_add_message(inner, "/inner", a);
  lo_bundle_add_bundle(outer, inner);
  lo_bundle_add_message(outer, "/outer", b);
  raw = lo_bundle_serialise(outer, nullptr, &size);
  std::vector<uint8_t> nested(static_cast<uint8_t*>(raw), static_cast<uint8_t*>(raw) + size);
  std::free(raw);
  lo_bundle_free_recursive(outer);
  const auto flat = Parse(nested);
  ASSERT_EQ(flat.size(), 2u);
  EXPECT_EQ(flat[0].path, "/inner");
  EXPECT_EQ(flat[1].path, "/outer");
}

TEST(OscPacket, SaysWhereABrokenPacketBreaks) {
  auto bytes = TuioFrameBytes({1}, {{1, 0.5f, 0.5f}}, 3);
  // Cut the packet inside its last element (the fseq message).
  auto cut = bytes;
  cut.resize(bytes.size() - 4);
  auto r = ParseOscPacket(cut);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kParse);
  EXPECT_NE(r.error().message.find("runs past the end of the packet"), std::string::npos)
      << r.error().message;
  // The fseq element: its 4-byte size, then "/tuio/2Dcur\0" (12 bytes),
  // ",si\0" (4), "fseq\0\0\0\0" (8) and the int32.
  const int64_t fseq_size_at = static_cast<int64_t>(bytes.size()) - 4 - 28;
  EXPECT_EQ(r.error().byte_offset, fseq_size_at);

  r = ParseOscPacket(std::vector<uint8_t>{'h', 'e', 'l', 'o'});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("neither a message"), std::string::npos);
  EXPECT_EQ(r.error().byte_offset, 0);

  r = ParseOscPacket(std::vector<uint8_t>{'#', 'b', 'u', 'n', 'd', 'l', 'e', 0, 0, 0});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("time tag"), std::string::npos);

  // An element size that is not a multiple of 4, at byte 16.
  auto odd = bytes;
  odd[19] = static_cast<uint8_t>(odd[19] + 1);
  r = ParseOscPacket(odd);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().byte_offset, 16);
  EXPECT_NE(r.error().message.find("not a positive multiple of 4"), std::string::npos);

  // A type tag liblo does not know, inside the first message (byte 20).
  auto badtag = bytes;
  const size_t comma = 20 + 12;  // "/tuio/2Dcur\0" is 12 bytes
  ASSERT_EQ(badtag[comma], ',');
  badtag[comma + 2] = 'Q';
  r = ParseOscPacket(badtag);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().byte_offset, 20);
  EXPECT_NE(r.error().message.find("OSC message of"), std::string::npos) << r.error().message;
}

TEST(OscPacket, RefusesBundlesNestedTooDeep) {
  std::vector<uint8_t> packet;
  // Each level: "#bundle\0", time tag, size of the next level.
  std::vector<uint8_t> inner = {'/', 'a', 0, 0, ',', 0, 0, 0};
  for (int level = 0; level <= kOscMaxBundleDepth; ++level) {
    std::vector<uint8_t> b = {'#', 'b', 'u', 'n', 'd', 'l', 'e', 0, 0, 0, 0, 0, 0, 0, 0, 1};
    const auto n = static_cast<uint32_t>(inner.size());
    b.insert(b.end(), {uint8_t(n >> 24), uint8_t(n >> 16), uint8_t(n >> 8), uint8_t(n)});
    b.insert(b.end(), inner.begin(), inner.end());
    inner = std::move(b);
  }
  auto r = ParseOscPacket(inner);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("nested deeper than 8"), std::string::npos);
}

TEST(TuioDecoder, ContactLifetimesComeFromSuccessiveAliveSets) {
  TuioDecoder d;
  TuioFrame f1 = One(&d, TuioFrameBytes({1}, {{1, 0.25f, 0.5f}}, 1), 1000);
  ASSERT_EQ(f1.frame.contacts.size(), 1u);
  EXPECT_EQ(f1.frame.began, std::vector<int64_t>{0});
  EXPECT_EQ(f1.frame.contacts[0].x, kTuioUnits / 4);
  EXPECT_EQ(f1.frame.contacts[0].y, kTuioUnits / 2);
  EXPECT_EQ(f1.frame.time_us, 1000);
  EXPECT_TRUE(f1.frame.btn_touch);

  // A second cursor; the first did not move, so it has no set.
  TuioFrame f2 = One(&d, TuioFrameBytes({1, 2}, {{2, 0.75f, 0.5f}}, 2));
  EXPECT_EQ(Ids(f2.frame), (std::vector<int64_t>{0, 1}));
  EXPECT_EQ(f2.frame.began, std::vector<int64_t>{1});
  EXPECT_EQ(f2.frame.contacts[0].x, kTuioUnits / 4);

  TuioFrame f3 = One(&d, TuioFrameBytes({2}, {}, 3));
  EXPECT_EQ(Ids(f3.frame), std::vector<int64_t>{1});
  EXPECT_EQ(f3.frame.ended, std::vector<int64_t>{0});

  TuioFrame f4 = One(&d, TuioFrameBytes({}, {}, 4));
  EXPECT_TRUE(f4.frame.contacts.empty());
  EXPECT_EQ(f4.frame.ended, std::vector<int64_t>{1});
  EXPECT_FALSE(f4.frame.btn_touch);
  EXPECT_EQ(f4.frame.index, 3);
  EXPECT_EQ(d.stats().contacts, 2);
  EXPECT_EQ(d.stats().max_concurrent, 2);
}

TEST(TuioDecoder, ALostPacketLosesPositionsButNeverALift) {
  TuioDecoder d;
  One(&d, TuioFrameBytes({4}, {{4, 0.1f, 0.1f}}, 1));
  // Lost on the way: {alive 4, set 4 0.2} (fseq 2) and the lift {alive} (3).
  // The tracker's next frame has a new finger and no 4.
  TuioFrame f = One(&d, TuioFrameBytes({5}, {{5, 0.9f, 0.9f}}, 4));
  EXPECT_EQ(f.frame.ended, std::vector<int64_t>{0});
  EXPECT_EQ(f.frame.began, std::vector<int64_t>{1});
  EXPECT_EQ(Ids(f.frame), std::vector<int64_t>{1});
  EXPECT_EQ(d.stats().late_frames, 0);
}

TEST(TuioDecoder, DropsLateFramesAndFollowsARestartedCount) {
  TuioDecoder d;
  One(&d, TuioFrameBytes({1}, {{1, 0.1f, 0.1f}}, 10));
  // Frame 9 arrives after 10: reordered by the network. Its lift of 1 and
  // its new cursor 2 are stale and must not apply.
  EXPECT_TRUE(Feed(&d, TuioFrameBytes({2}, {{2, 0.5f, 0.5f}}, 9)).empty());
  EXPECT_EQ(d.stats().late_frames, 1);
  TuioFrame f = One(&d, TuioFrameBytes({1}, {{1, 0.2f, 0.1f}}, 11));
  EXPECT_EQ(Ids(f.frame), std::vector<int64_t>{0});
  EXPECT_TRUE(f.frame.began.empty());
  // The same frame again (a redundant resend) is not late.
  EXPECT_EQ(Feed(&d, TuioFrameBytes({1}, {{1, 0.2f, 0.1f}}, 11)).size(), 1u);
  // Far behind: the tracker restarted its count; follow it.
  One(&d, TuioFrameBytes({1}, {{1, 0.3f, 0.1f}}, 500));
  TuioFrame restarted = One(&d, TuioFrameBytes({1}, {{1, 0.4f, 0.1f}}, 2));
  EXPECT_EQ(restarted.frame.contacts[0].x, static_cast<int32_t>(std::lround(0.4f * kTuioUnits)));
  // fseq -1 is never late.
  EXPECT_EQ(Feed(&d, TuioFrameBytes({}, {}, -1)).size(), 1u);
  EXPECT_EQ(d.stats().late_frames, 1);
}

TEST(TuioDecoder, EachSourceIsItsOwnStream) {
  TuioDecoder d;
  // Two trackers, both using session id 1 and their own fseq counts.
  TuioFrame a = One(&d, TuioFrameBytes({1}, {{1, 0.1f, 0.1f}}, 100, "left@10.0.0.1"));
  TuioFrame b = One(&d, TuioFrameBytes({1}, {{1, 0.9f, 0.9f}}, 3, "right@10.0.0.2"));
  EXPECT_EQ(a.source, "left@10.0.0.1");
  EXPECT_EQ(b.source, "right@10.0.0.2");
  EXPECT_NE(a.frame.contacts[0].id, b.frame.contacts[0].id);
  EXPECT_EQ(b.frame.index, 0);
  // right's fseq 4 is not late for right although left is at 100.
  TuioFrame b2 = One(&d, TuioFrameBytes({}, {}, 4, "right@10.0.0.2"));
  EXPECT_EQ(b2.frame.ended, std::vector<int64_t>{b.frame.contacts[0].id});
  // left still holds its cursor.
  TuioFrame a2 = One(&d, TuioFrameBytes({1}, {}, 101, "left@10.0.0.1"));
  EXPECT_EQ(Ids(a2.frame), std::vector<int64_t>{a.frame.contacts[0].id});
  // Without a source message, the sender's address names the source.
  auto anon = Feed(&d, TuioFrameBytes({3}, {{3, 0.5f, 0.5f}}, 1), 0, "192.168.1.9:3333");
  ASSERT_EQ(anon.size(), 1u);
  EXPECT_EQ(anon[0].source, "192.168.1.9:3333");
  EXPECT_EQ(d.sources(), (std::vector<std::string>{"left@10.0.0.1", "right@10.0.0.2",
                                                    "192.168.1.9:3333"}));
}

TEST(TuioDecoder, ACursorAliveBeforeItsFirstSetStartsThere) {
  TuioDecoder d;
  TuioFrame f1 = One(&d, TuioFrameBytes({8}, {}, 1));
  EXPECT_TRUE(f1.frame.contacts.empty());
  EXPECT_TRUE(f1.frame.began.empty());
  TuioFrame f2 = One(&d, TuioFrameBytes({8}, {{8, 0.5f, 0.5f}}, 2));
  EXPECT_EQ(f2.frame.began.size(), 1u);
}

TEST(TuioDecoder, GivesMillimetresWhenTheSurfaceSizeIsKnown) {
  TuioDecoder d(std::pair{400.0, 300.0});
  ASSERT_TRUE(d.axes().has_mm());
  TuioFrame f = One(&d, TuioFrameBytes({1}, {{1, 0.25f, 0.5f}}, 1));
  EXPECT_NEAR(d.axes().XMm(f.frame.contacts[0].x), 100.0, 0.01);
  EXPECT_NEAR(d.axes().YMm(f.frame.contacts[0].y), 150.0, 0.01);
  TuioDecoder unsized;
  EXPECT_FALSE(unsized.axes().has_mm());
  EXPECT_DOUBLE_EQ(unsized.axes().XNorm(kTuioUnits / 4), 0.25);
}

TEST(TuioDecoder, SkipsOtherProfilesAndDescribesBadMessages) {
  TuioDecoder d;
  TuioBundle b;
  lo_message obj = lo_message_new();
  lo_message_add_string(obj, "alive");
  lo_message_add_int32(obj, 9);
  b.Add("/tuio/2Dobj", obj);
  b.Alive({1, 2});
  b.Set({1, 0.5f, 0.5f});
  lo_message bad = lo_message_new();  // x as a string
  lo_message_add_string(bad, "set");
  lo_message_add_int32(bad, 2);
  lo_message_add_string(bad, "0.5");
  lo_message_add_float(bad, 0.5f);
  b.Add("/tuio/2Dcur", bad);
  b.Fseq(1);
  auto frames = Feed(&d, b.Bytes());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(Ids(frames[0].frame), std::vector<int64_t>{0});  // 2 never got a position
  EXPECT_EQ(d.stats().other_messages, 1);
  EXPECT_EQ(d.stats().bad_messages, 1);
  EXPECT_NE(d.stats().last_error.find("/tuio/2Dcur set (packet byte "), std::string::npos)
      << d.stats().last_error;
  EXPECT_NE(d.stats().last_error.find("argument 3 (x) is type 's', not a float"),
            std::string::npos)
      << d.stats().last_error;

  TuioBundle nan;
  nan.Alive({1}).Set({1, std::numeric_limits<float>::quiet_NaN(), 0.5f}).Fseq(2);
  frames = Feed(&d, nan.Bytes());
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].frame.contacts[0].x, kTuioUnits / 2);  // kept from frame 1
  EXPECT_NE(d.stats().last_error.find("argument 3 (x) is not finite"), std::string::npos);

  TuioBundle nocmd;
  lo_message empty = lo_message_new();
  lo_message_add_int32(empty, 3);
  nocmd.Add("/tuio/2Dcur", empty);
  Feed(&d, nocmd.Bytes());
  EXPECT_NE(d.stats().last_error.find("must be the command string"), std::string::npos);
}

TEST(TuioDecoder, BoundsWhatAHostileSenderCanMakeItHold) {
  TuioDecoder d;
  for (size_t k = 0; k < kTuioMaxSources + 5; ++k) {
    Feed(&d, TuioFrameBytes({1}, {{1, 0.5f, 0.5f}}, 1, "s" + std::to_string(k)));
  }
  EXPECT_EQ(d.sources().size(), kTuioMaxSources);
  EXPECT_NE(d.stats().last_error.find("more than 64 TUIO sources"), std::string::npos);

  TuioDecoder crowd;
  std::vector<int32_t> many(kTuioMaxCursors + 1);
  for (size_t k = 0; k < many.size(); ++k) many[k] = static_cast<int32_t>(k);
  auto frames = Feed(&crowd, TuioFrameBytes(many, {}, 1));
  EXPECT_EQ(crowd.stats().bad_messages, 1);
  EXPECT_NE(crowd.stats().last_error.find("257 cursors alive"), std::string::npos);
}

TEST(TuioDecoder, BoundsCursorsEvenWithoutAliveMessages) {
  TuioDecoder d;
  for (int32_t packet = 0; packet < 3; ++packet) {
    TuioBundle b;
    for (int32_t k = 0; k < 200; ++k) b.Set({packet * 1000 + k, 0.5f, 0.5f});
    b.Fseq(packet + 1);
    auto frames = Feed(&d, b.Bytes());
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_LE(frames[0].frame.contacts.size(), kTuioMaxCursors);
  }
  EXPECT_EQ(d.stats().max_concurrent, static_cast<int>(kTuioMaxCursors));
  EXPECT_NE(d.stats().last_error.find("more than 256 cursors down"), std::string::npos)
      << d.stats().last_error;
}

TEST(TuioDecoder, AnIdleSourceGivesWayAndItsCursorsEnd) {
  TuioDecoder d;
  int64_t first_id = -1;
  for (size_t k = 0; k < kTuioMaxSources; ++k) {
    auto f = Feed(&d, TuioFrameBytes({1}, {{1, 0.5f, 0.5f}}, 1, "s" + std::to_string(k)),
                  static_cast<int64_t>(k) * 1000);
    ASSERT_EQ(f.size(), 1u);
    if (k == 0) first_id = f[0].frame.began[0];
  }
  // Within 5 s of them, a new source is refused, and so is the rest of its
  // bundle (not charged to the sender).
  EXPECT_TRUE(Feed(&d, TuioFrameBytes({1}, {{1, 0.5f, 0.5f}}, 1, "late"), 1'000'000).empty());
  EXPECT_EQ(d.sources().size(), kTuioMaxSources);
  // Six seconds on, the longest-idle source (s0) gives way: its cursor ends
  // in a last frame, then the new source's frame follows.
  // Everyone else spoke at 5.5 s.
  for (size_t k = 1; k < kTuioMaxSources; ++k) {
    Feed(&d, TuioFrameBytes({1}, {}, 2, "s" + std::to_string(k)), 5'500'000);
  }
  auto frames = Feed(&d, TuioFrameBytes({1}, {{1, 0.5f, 0.5f}}, 1, "new"), 6'000'000);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].source, "s0");
  EXPECT_EQ(frames[0].frame.ended, std::vector<int64_t>{first_id});
  EXPECT_EQ(frames[1].source, "new");
  EXPECT_EQ(d.stats().sources_dropped, 1);
  EXPECT_EQ(d.sources().back(), "new");
}

TEST(TuioDecoder, MergedFramesHoldTheCursorsOfEverySource) {
  TuioDecoder d;
  auto a = One(&d, TuioFrameBytes({1}, {{1, 0.1f, 0.1f}}, 1, "a@1"));
  auto b = One(&d, TuioFrameBytes({1}, {{1, 0.9f, 0.9f}}, 1, "b@2"));
  const TouchFrame& m = b.merged;
  ASSERT_EQ(m.contacts.size(), 2u);
  EXPECT_EQ(m.contacts[0].id, a.frame.contacts[0].id);
  EXPECT_EQ(m.contacts[1].id, b.frame.contacts[0].id);
  EXPECT_EQ(m.began, b.frame.began);
  EXPECT_EQ(m.index, 1);  // a's frame was merged frame 0
  auto a2 = One(&d, TuioFrameBytes({}, {}, 2, "a@1"));
  const TouchFrame& m2 = a2.merged;
  ASSERT_EQ(m2.contacts.size(), 1u);  // b's finger is still down
  EXPECT_EQ(m2.contacts[0].id, b.frame.contacts[0].id);
  EXPECT_EQ(m2.ended, a2.frame.ended);
  EXPECT_EQ(m2.index, 2);
  // Each merged frame is the moment it was made: a's first still shows
  // only a's finger, b's not yet down.
  EXPECT_EQ(a.merged.contacts.size(), 1u);
}

}  // namespace
}  // namespace pb
