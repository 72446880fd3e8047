// net/command_packet_test.cpp: round trips, every rejection status, HMAC and the replay window of the link packets.
#include "prescient/net/command_packet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace prescient::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

Command sample_command(std::uint64_t sequence, int count = 7) {
  Command c;
  c.sequence = sequence;
  c.operator_stamp_ns = 1'700'000'000'123'456'789LL + static_cast<std::int64_t>(sequence) * 10'000'000;
  c.count = count;
  for (int i = 0; i < count; ++i) c.reference[static_cast<std::size_t>(i)] = 0.1 * i - 0.35 + 1e-3 * double(sequence);
  return c;
}

Bytes encoded(const Command& c, HmacKey* key = nullptr) {
  Bytes out(kMaxCommandBytes);
  out.resize(encode_command(c, key, out));
  return out;
}

TEST(CommandPacket, RoundTripKeepsEveryField) {
  const Command sent = sample_command(42);
  const Bytes bytes = encoded(sent);
  EXPECT_EQ(bytes.size(), kCommandFixedBytes + 8 * 7);
  Command got;
  ASSERT_EQ(decode_command(bytes, nullptr, nullptr, got), PacketStatus::kOk);
  EXPECT_EQ(got.sequence, 42u);
  EXPECT_EQ(got.operator_stamp_ns, sent.operator_stamp_ns);
  ASSERT_EQ(got.count, 7);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(got.reference[std::size_t(i)], sent.reference[std::size_t(i)]);
}

TEST(CommandPacket, WireLayoutIsLittleEndianWithMagicFirst) {
  Command c;
  c.sequence = 0x0102030405060708ULL;
  c.operator_stamp_ns = -2;
  c.count = 1;
  c.reference[0] = 1.0;  // 0x3ff0000000000000
  const Bytes b = encoded(c);
  ASSERT_EQ(b.size(), 32u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "PCMD");
  EXPECT_EQ(b[4], kPacketVersion);
  EXPECT_EQ(b[5], 0);
  EXPECT_EQ(b[6], 1);
  EXPECT_EQ(b[7], 0);
  EXPECT_EQ(b[8], 0x08);
  EXPECT_EQ(b[15], 0x01);
  EXPECT_EQ(b[16], 0xfe);
  EXPECT_EQ(b[23], 0xff);
  EXPECT_EQ(b[30], 0xf0);
  EXPECT_EQ(b[31], 0x3f);
}

TEST(CommandPacket, EveryMalformationHasItsStatus) {
  const Bytes good = encoded(sample_command(1));
  Command got;
  got.sequence = 999;
  const auto status = [&](const Bytes& b) { return decode_command(b, nullptr, nullptr, got); };
  EXPECT_EQ(status(Bytes{}), PacketStatus::kTruncated);
  EXPECT_EQ(status(Bytes(good.begin(), good.begin() + 6)), PacketStatus::kTruncated);
  EXPECT_EQ(status(Bytes(good.begin(), good.end() - 1)), PacketStatus::kTruncated);
  Bytes longer = good;
  longer.push_back(0);
  EXPECT_EQ(status(longer), PacketStatus::kBadLength);
  Bytes magic = good;
  magic[0] = 'X';
  EXPECT_EQ(status(magic), PacketStatus::kBadMagic);
  Bytes version = good;
  version[4] = 2;
  EXPECT_EQ(status(version), PacketStatus::kUnknownVersion);
  Bytes flags = good;
  flags[5] = 0x80;
  EXPECT_EQ(status(flags), PacketStatus::kBadHeader);
  Bytes count = good;
  wire::put_u16(count, 6, kMaxCommandValues + 1);
  EXPECT_EQ(status(count), PacketStatus::kBadHeader);
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    Bytes nonfinite = good;
    wire::put_f64(nonfinite, kCommandFixedBytes + 8 * 3, bad);
    EXPECT_EQ(status(nonfinite), PacketStatus::kNonFinite);
  }
  // a state packet is not a command
  RobotState s;
  s.count = 2;
  Bytes state(kMaxStateBytes);
  state.resize(encode_state(s, nullptr, state));
  EXPECT_EQ(status(state), PacketStatus::kBadMagic);
  EXPECT_EQ(got.sequence, 999u) << "a rejected packet leaves the output as it was";
}

TEST(CommandPacket, EncodeRefusesOversizedCommandsAndSmallBuffers) {
  Command c = sample_command(1, kMaxCommandValues);
  Bytes out(kMaxCommandBytes);
  PacketStatus status = PacketStatus::kOk;
  EXPECT_EQ(encode_command(c, nullptr, out, &status), kCommandFixedBytes + 8 * kMaxCommandValues);
  EXPECT_EQ(status, PacketStatus::kOk);
  c.count = kMaxCommandValues + 1;
  EXPECT_EQ(encode_command(c, nullptr, out, &status), 0u);
  EXPECT_EQ(status, PacketStatus::kTooLarge);
  c.count = 3;
  Bytes small(kCommandFixedBytes + 8 * 3 - 1);
  EXPECT_EQ(encode_command(c, nullptr, small, &status), 0u);
  EXPECT_EQ(status, PacketStatus::kTooLarge);
}

TEST(CommandPacket, HmacAuthenticatesAndRejectsForgeriesAndMismatchedConfigurations) {
  HmacKey key("operator and robot share this");
  HmacKey other("an attacker's guess");
  const Bytes tagged = encoded(sample_command(5), &key);
  EXPECT_EQ(tagged.size(), kCommandFixedBytes + 8 * 7 + kHmacBytes);
  EXPECT_EQ(tagged[5], kFlagHmac);
  Command got;
  EXPECT_EQ(decode_command(tagged, &key, nullptr, got), PacketStatus::kOk);
  EXPECT_EQ(got.sequence, 5u);
  EXPECT_EQ(decode_command(tagged, &other, nullptr, got), PacketStatus::kBadHmac);
  EXPECT_EQ(decode_command(tagged, nullptr, nullptr, got), PacketStatus::kBadHmac);
  EXPECT_EQ(decode_command(encoded(sample_command(5)), &key, nullptr, got), PacketStatus::kBadHmac);
  // any single bit flipped anywhere in an authenticated packet is caught
  for (std::size_t i = 8; i < tagged.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes flipped = tagged;
      flipped[i] = static_cast<std::uint8_t>(flipped[i] ^ (1u << bit));
      EXPECT_EQ(decode_command(flipped, &key, nullptr, got), PacketStatus::kBadHmac) << i << ":" << bit;
    }
  }
}

TEST(HmacKey, MatchesRfc4231TestCase2) {
  HmacKey key("Jefe");
  const std::string message = "what do ya want for nothing?";
  std::array<std::uint8_t, kHmacBytes> tag{};
  key.compute(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(message.data()), message.size()),
              tag);
  const std::array<std::uint8_t, kHmacBytes> expected = {
      0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24, 0x26, 0x08, 0x95, 0x75, 0xc7,
      0x5a, 0x00, 0x3f, 0x08, 0x9d, 0x27, 0x39, 0x83, 0x9d, 0xec, 0x58, 0xb9, 0x64, 0xec, 0x38, 0x43};
  EXPECT_EQ(tag, expected);
  // the context is re-initialised per message: the same tag again
  key.compute(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(message.data()), message.size()),
              tag);
  EXPECT_EQ(tag, expected);
  EXPECT_THROW(HmacKey(std::string_view{}), std::invalid_argument);
}

TEST(ReplayWindow, RejectsRepeatsAndTooOldButAcceptsReordering) {
  ReplayWindow window;
  Command got;
  const auto decode = [&](std::uint64_t sequence) {
    return decode_command(encoded(sample_command(sequence)), nullptr, &window, got);
  };
  EXPECT_EQ(decode(100), PacketStatus::kOk);
  EXPECT_EQ(decode(100), PacketStatus::kReplay);
  EXPECT_EQ(decode(103), PacketStatus::kOk);
  EXPECT_EQ(decode(101), PacketStatus::kOk) << "late but new: reordering is the compensator's to handle";
  EXPECT_EQ(decode(101), PacketStatus::kReplay);
  EXPECT_EQ(decode(102), PacketStatus::kOk);
  EXPECT_EQ(decode(103), PacketStatus::kReplay);
  EXPECT_EQ(decode(99), PacketStatus::kOk);
  // a jump of more than 64 (a word of the bitmap) and beyond the window
  EXPECT_EQ(decode(100 + 200), PacketStatus::kOk);
  EXPECT_EQ(decode(103), PacketStatus::kReplay);
  EXPECT_EQ(decode(104), PacketStatus::kOk);
  EXPECT_EQ(decode(300 + ReplayWindow::kWindow), PacketStatus::kOk);
  EXPECT_EQ(decode(300), PacketStatus::kReplay) << "older than the window";
  EXPECT_EQ(decode(301), PacketStatus::kOk) << "the oldest sequence inside the window, never seen";
  EXPECT_EQ(decode(301 + ReplayWindow::kWindow), PacketStatus::kOk);
  EXPECT_EQ(decode(301), PacketStatus::kReplay) << "now older than the window";
  // a forged packet does not advance the window
  HmacKey key("k");
  HmacKey wrong("w");
  ReplayWindow keyed;
  Bytes forged(kMaxCommandBytes);
  forged.resize(encode_command(sample_command(1'000'000), &wrong, forged));
  EXPECT_EQ(decode_command(forged, &key, &keyed, got), PacketStatus::kBadHmac);
  Bytes real(kMaxCommandBytes);
  real.resize(encode_command(sample_command(10), &key, real));
  EXPECT_EQ(decode_command(real, &key, &keyed, got), PacketStatus::kOk);
}

TEST(ReplayWindow, MatchesAReferenceSetOnARandomWalk) {
  ReplayWindow window;
  std::vector<std::uint64_t> accepted;
  std::uint64_t newest = 0;
  std::mt19937_64 rng(7);
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t base = newest + 10;
    const std::uint64_t s = base - std::min<std::uint64_t>(base, rng() % 1200);
    const bool seen = std::find(accepted.begin(), accepted.end(), s) != accepted.end();
    const bool too_old = !accepted.empty() && s + ReplayWindow::kWindow <= newest;
    const bool expect_fresh = !seen && !too_old;
    ASSERT_EQ(window.is_fresh(s), expect_fresh) << "step " << i << " seq " << s;
    if (expect_fresh) {
      window.accept(s);
      accepted.push_back(s);
      newest = std::max(newest, s);
    }
  }
}

TEST(StatePacket, RoundTripWithTheAnsweredCommandsStamps) {
  HmacKey key("state key");
  RobotState s;
  s.sequence = 77;
  s.robot_stamp_ns = 123456789012345LL;
  s.command_sequence = 70;
  s.command_stamp_ns = 123456000000000LL;
  s.command_receive_ns = 123456700000000LL;
  s.count = kMaxStateValues;
  for (int i = 0; i < s.count; ++i) s.state[std::size_t(i)] = std::sin(0.1 * i);
  Bytes b(kMaxStateBytes);
  b.resize(encode_state(s, &key, b));
  EXPECT_EQ(b.size(), kMaxStateBytes);
  RobotState got;
  ReplayWindow window;
  ASSERT_EQ(decode_state(b, &key, &window, got), PacketStatus::kOk);
  EXPECT_EQ(got.sequence, 77u);
  EXPECT_EQ(got.robot_stamp_ns, s.robot_stamp_ns);
  EXPECT_EQ(got.command_sequence, 70u);
  EXPECT_EQ(got.command_stamp_ns, s.command_stamp_ns);
  EXPECT_EQ(got.command_receive_ns, s.command_receive_ns);
  EXPECT_EQ(got.state, s.state);
  EXPECT_EQ(decode_state(b, &key, &window, got), PacketStatus::kReplay);
  Command c;
  EXPECT_EQ(decode_command(b, &key, nullptr, c), PacketStatus::kBadMagic);
}

TEST(LinkReportPacket, RoundTripAndConsistencyChecks) {
  HmacKey key("link key");
  LinkReport r;
  r.sequence = 3;
  r.operator_stamp_ns = 42;
  r.playout_delay_ns = 850'000'000;
  r.buffer_length_ns = 100'000'000;
  r.transit_mean_ns = 760'000'000;
  r.transit_std_ns = 20'000'000;
  r.frames_played = 1000;
  r.frames_late = 7;
  r.added_trend = -2e-4;
  Bytes b(kMaxLinkReportBytes);
  b.resize(encode_link_report(r, &key, b));
  EXPECT_EQ(b.size(), kMaxLinkReportBytes);
  LinkReport got;
  ReplayWindow window;
  ASSERT_EQ(decode_link_report(b, &key, &window, got), PacketStatus::kOk);
  EXPECT_EQ(got.sequence, 3u);
  EXPECT_EQ(got.frames_late, 7u);
  EXPECT_DOUBLE_EQ(got.tau_b_s(), 0.85);
  EXPECT_EQ(got.added_trend, -2e-4);
  EXPECT_EQ(decode_link_report(b, &key, &window, got), PacketStatus::kReplay);
  const auto status_of = [&](LinkReport bad) {
    Bytes out(kMaxLinkReportBytes);
    out.resize(encode_link_report(bad, nullptr, out));
    LinkReport ignored;
    return decode_link_report(out, nullptr, nullptr, ignored);
  };
  LinkReport negative = r;
  negative.playout_delay_ns = -1;
  EXPECT_EQ(status_of(negative), PacketStatus::kBadHeader);
  LinkReport longer = r;
  longer.buffer_length_ns = r.playout_delay_ns + 1;
  EXPECT_EQ(status_of(longer), PacketStatus::kBadHeader) << "d cannot exceed tau_b,D + d";
  LinkReport nan = r;
  nan.added_trend = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(status_of(nan), PacketStatus::kNonFinite);
  Command c;
  EXPECT_EQ(decode_command(b, &key, nullptr, c), PacketStatus::kBadMagic);
}

}  // namespace
}  // namespace prescient::net
