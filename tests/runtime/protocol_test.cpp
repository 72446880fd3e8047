// tests/runtime/protocol_test.cpp: datagrams are told apart by their first bytes.
#include "prescient/runtime/protocol.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"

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
