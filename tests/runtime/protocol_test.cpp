// tests/runtime/protocol_test.cpp: datagrams are told apart by their first bytes.
#include "prescient/runtime/protocol.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"

namespace prescient::runtime {
namespace {

TEST(Classify, EveryPacketKindByItsMagic) {
  std::array<std::uint8_t, net::kMaxStateBytes> buf{};
  net::Command command;
  command.count = 3;
  std::size_t n = net::encode_command(command, nullptr, buf);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(classify(std::span(buf.data(), n)), DatagramKind::kCommand);
  net::RobotState state;
  state.count = StateLayout{7}.count();
  n = net::encode_state(state, nullptr, buf);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(classify(std::span(buf.data(), n)), DatagramKind::kState);
  n = net::encode_link_report(net::LinkReport{}, nullptr, buf);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(classify(std::span(buf.data(), n)), DatagramKind::kLinkReport);
  net::SteadyClock clock;
  net::ClockSyncClient client(clock, nullptr);
  n = client.make_request(buf);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(classify(std::span(buf.data(), n)), DatagramKind::kSyncRequest);
  std::array<std::uint8_t, net::kMaxSyncBytes> response{};
  const std::size_t r = net::answer_sync_request(std::span(buf.data(), n), clock.now_ns(), clock, nullptr, response);
  ASSERT_GT(r, 0u);
  EXPECT_EQ(classify(std::span(response.data(), r)), DatagramKind::kSyncResponse);
}

TEST(Classify, RtpByVersionBitsAndShortOrForeignDatagramsAsUnknown) {
  std::vector<std::uint8_t> rtp(40, 0);
  rtp[0] = 0x80;  // V=2, no padding, no extension, no CSRC
  rtp[1] = 96;    // dynamic payload type
  EXPECT_EQ(classify(rtp), DatagramKind::kRtp);
  rtp.resize(11);  // shorter than an RTP header
  EXPECT_EQ(classify(rtp), DatagramKind::kUnknown);
  const std::vector<std::uint8_t> foreign = {'H', 'T', 'T', 'P', '/', '1'};
  EXPECT_EQ(classify(foreign), DatagramKind::kUnknown);
  EXPECT_EQ(classify(std::span<const std::uint8_t>{}), DatagramKind::kUnknown);
  EXPECT_STREQ(to_string(DatagramKind::kRtp), "rtp");
  EXPECT_STREQ(to_string(SafetyState::kReturning), "returning");
}

TEST(KeyframeRequest, RoundTripsWithTagAndRefusesForgeriesReplaysAndTruncation) {
  net::HmacKey key(std::string_view("link key")), other(std::string_view("not the key"));
  std::array<std::uint8_t, kMaxKeyframeRequestBytes> buf{};
  const std::size_t n = encode_keyframe_request(7, &key, buf);
  ASSERT_EQ(n, kMaxKeyframeRequestBytes);
  const std::span<const std::uint8_t> d(buf.data(), n);
  EXPECT_EQ(classify(d), DatagramKind::kKeyframeRequest);
  net::ReplayWindow window;
  std::uint64_t seq = 0;
  EXPECT_EQ(decode_keyframe_request(d, &other, &window, seq), net::PacketStatus::kBadHmac);
  EXPECT_EQ(decode_keyframe_request(d, nullptr, &window, seq), net::PacketStatus::kBadHmac);
  EXPECT_EQ(decode_keyframe_request(d.first(n - 1), &key, &window, seq), net::PacketStatus::kTruncated);
  ASSERT_EQ(decode_keyframe_request(d, &key, &window, seq), net::PacketStatus::kOk);
  EXPECT_EQ(seq, 7u);
  EXPECT_EQ(decode_keyframe_request(d, &key, &window, seq), net::PacketStatus::kReplay);
  std::array<std::uint8_t, kMaxKeyframeRequestBytes> plain{};
  EXPECT_EQ(encode_keyframe_request(8, nullptr, plain), kKeyframeRequestBytes);
  EXPECT_EQ(decode_keyframe_request(std::span<const std::uint8_t>(plain.data(), kKeyframeRequestBytes), nullptr, nullptr, seq),
            net::PacketStatus::kOk);
  EXPECT_EQ(seq, 8u);
}

TEST(StateLayout, BlocksFollowEachOtherAndFitAStatePacket) {
  const StateLayout layout{42};
  EXPECT_EQ(layout.reference(), 42);
  EXPECT_EQ(layout.delayed(), 84);
  EXPECT_EQ(layout.meta(), 126);
  EXPECT_EQ(layout.count(), 126 + kMetaCount);
  EXPECT_LE(StateLayout{80}.count(), net::kMaxStateValues);
}

}  // namespace
}  // namespace prescient::runtime
