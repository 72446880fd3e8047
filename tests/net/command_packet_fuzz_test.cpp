// net/command_packet_fuzz_test.cpp: seeded mutations of command and state packets through the decoders (run under
// ASan by scripts/test.sh): every one rejected or decoded to finite values; forged packets all rejected.
// Command, state and link-report packets, each datagram through all three decoders.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "prescient/net/command_packet.hpp"

namespace prescient::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

// valid packets of both kinds, of several lengths, with and without a tag
std::vector<Bytes> seeds(HmacKey& key) {
  std::vector<Bytes> out;
  for (const int n : {0, 1, 7, 31, kMaxCommandValues}) {
    Command c;
    c.sequence = static_cast<std::uint64_t>(n) * 1000;
    c.operator_stamp_ns = 5'000'000'000LL + n;
    c.count = n;
    for (int i = 0; i < n; ++i) c.reference[std::size_t(i)] = 0.01 * i;
    for (HmacKey* k : {static_cast<HmacKey*>(nullptr), &key}) {
      Bytes b(kMaxCommandBytes);
      b.resize(encode_command(c, k, b));
      out.push_back(b);
    }
  }
  for (const int n : {0, 32, kMaxStateValues}) {
    RobotState s;
    s.sequence = static_cast<std::uint64_t>(n);
    s.count = n;
    for (int i = 0; i < n; ++i) s.state[std::size_t(i)] = -0.5 * i;
    for (HmacKey* k : {static_cast<HmacKey*>(nullptr), &key}) {
      Bytes b(kMaxStateBytes);
      b.resize(encode_state(s, k, b));
      out.push_back(b);
    }
  }
  LinkReport report;
  report.playout_delay_ns = 850'000'000;
  report.buffer_length_ns = 100'000'000;
  for (HmacKey* k : {static_cast<HmacKey*>(nullptr), &key}) {
    Bytes b(kMaxLinkReportBytes);
    b.resize(encode_link_report(report, k, b));
    out.push_back(b);
  }
  return out;
}

// one mutation of a seed: bit flips, random bytes, a truncation, an extension, a random header field, a
// non-finite value, or a wholly random tail behind a valid header
Bytes mutate(const Bytes& seed, std::mt19937_64& rng) {
  Bytes b = seed;
  std::uniform_int_distribution<int> byte(0, 255);
  const auto at = [&](std::size_t n) { return static_cast<std::size_t>(rng() % std::max<std::size_t>(n, 1)); };
  switch (rng() % 8) {
    case 0:
      for (int k = 1 + int(rng() % 4); k > 0 && !b.empty(); --k) b[at(b.size())] ^= std::uint8_t(1u << (rng() % 8));
      break;
    case 1:
      for (int k = 1 + int(rng() % 8); k > 0 && !b.empty(); --k) b[at(b.size())] = std::uint8_t(byte(rng));
      break;
    case 2: b.resize(at(b.size())); break;
    case 3:
      for (int k = 1 + int(rng() % 64); k > 0; --k) b.push_back(std::uint8_t(byte(rng)));
      break;
    case 4: if (b.size() >= 8) wire::put_u16(b, 6, std::uint16_t(rng())); break;
    case 5: if (b.size() >= 8) b[4 + rng() % 2] = std::uint8_t(byte(rng)); break;
    case 6: {
      const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::denorm_min()};
      if (b.size() >= 8 + 8 + 24) wire::put_f64(b, 24 + 8 * at((b.size() - 24) / 8 - 1), bad[rng() % 4]);
      break;
    }
    default:
      for (std::size_t i = 8; i < b.size(); ++i) b[i] = std::uint8_t(byte(rng));
      break;
  }
  return b;
}

bool all_finite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

TEST(PacketFuzz, MutatedDatagramsAreRejectedOrDecodedFinite) {
  HmacKey key("fuzz key");
  const std::vector<Bytes> base = seeds(key);
  std::mt19937_64 rng(2023);
  constexpr int kMutations = 20000;
  int decoded = 0, rejected = 0, tagged_accepted_changed = 0;
  std::array<int, kPacketStatusCount> by_status{};
  Command command;
  RobotState state;
  LinkReport report;
  for (int i = 0; i < kMutations; ++i) {
    const Bytes& seed = base[rng() % base.size()];
    const Bytes b = mutate(seed, rng);
    for (HmacKey* k : {static_cast<HmacKey*>(nullptr), &key}) {
      const PacketStatus sc = decode_command(b, k, nullptr, command);
      const PacketStatus ss = decode_state(b, k, nullptr, state);
      const PacketStatus sr = decode_link_report(b, k, nullptr, report);
      ++by_status[std::size_t(sc)];
      ++by_status[std::size_t(ss)];
      ++by_status[std::size_t(sr)];
      ASSERT_LE(int(sc == PacketStatus::kOk) + int(ss == PacketStatus::kOk) + int(sr == PacketStatus::kOk), 1);
      if (sr == PacketStatus::kOk) {
        ASSERT_TRUE(std::isfinite(report.added_trend));
        ASSERT_GE(report.playout_delay_ns, report.buffer_length_ns);
      }
      if (sc == PacketStatus::kOk) {
        ASSERT_LE(command.count, kMaxCommandValues);
        ASSERT_TRUE(all_finite(command.reference.data(), command.count));
      }
      if (ss == PacketStatus::kOk) {
        ASSERT_LE(state.count, kMaxStateValues);
        ASSERT_TRUE(all_finite(state.state.data(), state.count));
      }
      const bool any = sc == PacketStatus::kOk || ss == PacketStatus::kOk || sr == PacketStatus::kOk;
      any ? ++decoded : ++rejected;
      // with the key, a packet that differs from its (tagged) seed is never accepted
      if (k != nullptr && b != seed && any) ++tagged_accepted_changed;
    }
  }
  EXPECT_EQ(tagged_accepted_changed, 0);
  EXPECT_GT(rejected, kMutations);  // most mutations break something
  EXPECT_GT(decoded, 100);          // and some (e.g. a flipped value bit, unkeyed) still decode
  // every rejection reason the decoder has was exercised (kTooLarge is encode-only, kReplay needs a window)
  for (const PacketStatus s : {PacketStatus::kTruncated, PacketStatus::kBadMagic, PacketStatus::kUnknownVersion,
                               PacketStatus::kBadHeader, PacketStatus::kBadLength, PacketStatus::kBadHmac,
                               PacketStatus::kNonFinite}) {
    EXPECT_GT(by_status[std::size_t(s)], 0) << to_string(s);
  }
}

TEST(PacketFuzz, ForgedPacketsAreAllRejected) {
  HmacKey key("the robot's key");
  std::mt19937_64 rng(99);
  ReplayWindow window;
  Command command;
  constexpr int kForged = 5000;
  int rejected = 0;
  for (int i = 0; i < kForged; ++i) {
    Command c;
    c.sequence = rng();
    c.operator_stamp_ns = static_cast<std::int64_t>(rng() >> 1);
    c.count = int(rng() % (kMaxCommandValues + 1));
    for (int j = 0; j < c.count; ++j) c.reference[std::size_t(j)] = double(rng() % 1000) * 1e-3;
    Bytes b(kMaxCommandBytes);
    if (i % 2 == 0) {
      // signed with a wrong key (a different random key each time)
      std::array<std::uint8_t, 16> guess{};
      for (auto& g : guess) g = std::uint8_t(rng());
      HmacKey wrong{std::span<const std::uint8_t>(guess)};
      b.resize(encode_command(c, &wrong, b));
    } else {
      // a tag of random bytes
      b.resize(encode_command(c, nullptr, b));
      b[5] = kFlagHmac;
      for (std::size_t k = 0; k < kHmacBytes; ++k) b.push_back(std::uint8_t(rng()));
    }
    if (decode_command(b, &key, &window, command) == PacketStatus::kBadHmac) ++rejected;
  }
  EXPECT_EQ(rejected, kForged);
}

}  // namespace
}  // namespace prescient::net
