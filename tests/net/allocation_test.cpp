// net/allocation_test.cpp: the link layer's per-packet calls (encode, decode with replay window, clock-sync fit,
// jitter buffer push/pop, link draws) allocate nothing once built; HMAC's allocations are OpenSSL's, counted.
// The counters: tests/counting_allocator.hpp; malloc and friends are interposed, which also counts operator new and
// OpenSSL's own allocations; not under AddressSanitizer, which owns malloc.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "counting_allocator.hpp"
#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/jitter_buffer.hpp"
#include "prescient/net/relay.hpp"

namespace prescient::net {
namespace {

long mallocs() { return tests::malloc_calls(); }

TEST(NetAllocation, CountingWorks) {
  if (!tests::counts_malloc()) GTEST_SKIP() << "not counted under AddressSanitizer";
  const long before = mallocs();
  void* volatile p = std::malloc(64);
  std::free(p);
  EXPECT_GE(mallocs() - before, 1);
}

TEST(NetAllocation, PacketsSyncJitterBufferAndLinkDrawsAllocateNothingPerPacket) {
  if (!tests::counts_malloc()) GTEST_SKIP() << "not counted under AddressSanitizer";
  HmacKey key("allocation test key");
  ReplayWindow window, state_window;
  std::array<std::uint8_t, kMaxStateBytes> buffer{};
  Command command, decoded;
  command.count = 40;
  RobotState state, decoded_state;
  state.count = 100;
  ClockSyncEstimator estimator;
  JitterBufferConfig jb;
  jb.base_delay_s = 0.01;
  jb.length_s = 0.01;
  JitterBuffer jitter(jb);
  ClockMapping identity;
  identity.valid = true;
  LinkConfig link_config;
  link_config.loss = 0.1;
  link_config.duplicate = 0.1;
  LinkEmulator link(link_config);
  const auto tick = [&](int i, HmacKey* k) {
    command.sequence = std::uint64_t(i);
    const std::size_t n = encode_command(command, k, buffer);
    EXPECT_EQ(decode_command(std::span<const std::uint8_t>(buffer.data(), n), k, &window, decoded), PacketStatus::kOk);
    state.sequence = std::uint64_t(i);
    const std::size_t m = encode_state(state, k, buffer);
    EXPECT_EQ(decode_state(std::span<const std::uint8_t>(buffer.data(), m), k, &state_window, decoded_state),
              PacketStatus::kOk);
    const std::int64_t t = std::int64_t(i) * 10'000'000;
    estimator.add(SyncSample{t, t + 50'000, t + 60'000, t + 110'000});
    jitter.push(std::uint64_t(i), t, t + 5'000'000, identity, std::span<const std::uint8_t>(buffer.data(), m));
    PlayedFrame frame;
    while (jitter.pop_due(t, frame)) {
    }
    link.forward(double(i) * 0.01);
  };
  for (int i = 0; i < 200; ++i) tick(i, nullptr);  // warm-up
  long before = mallocs();
  for (int i = 200; i < 10200; ++i) tick(i, nullptr);
  EXPECT_EQ(mallocs() - before, 0) << "unauthenticated packets";
  // with HMAC: OpenSSL 3.0's HMAC copies its inner and outer digest contexts per message (EVP_MD_CTX_copy_ex,
  // measured: 2 allocations per tag computed or verified). Not ours to remove without hand-writing HMAC: the
  // authenticated decode belongs on a receiver thread, not in the control tick (hmac.hpp says so)
  window.reset();
  state_window.reset();
  for (int i = 0; i < 200; ++i) tick(20000 + i, &key);
  before = mallocs();
  for (int i = 200; i < 10200; ++i) tick(20000 + i, &key);
  const long with_hmac = mallocs() - before;
  std::printf("allocations over 10,000 authenticated command + state round trips (40,000 tags): %ld\n", with_hmac);
  EXPECT_LE(with_hmac, 2 * 40000) << "more than OpenSSL's two per tag";
}

}  // namespace
}  // namespace prescient::net
