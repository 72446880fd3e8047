// net/jitter_buffer_test.cpp: playout at stamp + tau_b,D + d, late / duplicate / full drops, occupancy, and the
// latency creep a stale clock mapping causes.
#include "prescient/net/jitter_buffer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "net_test_util.hpp"

namespace prescient::net {
namespace {

using testing::kMs;

struct Arrival {
  std::uint64_t sequence;
  std::int64_t stamp_ns, arrival_ns;
};

// frames at 100 Hz from t = 0 (robot clock = local clock), each in transit base + |N(0, sigma)|
std::vector<Arrival> stream(int n, double base_s, double sigma_s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> jitter(0.0, sigma_s);
  std::vector<Arrival> out;
  for (int i = 0; i < n; ++i) {
    const std::int64_t stamp = std::int64_t(i) * 10 * kMs;
    out.push_back({std::uint64_t(i), stamp, stamp + std::llround((base_s + std::abs(jitter(rng))) * 1e9)});
  }
  std::sort(out.begin(), out.end(), [](const Arrival& a, const Arrival& b) { return a.arrival_ns < b.arrival_ns; });
  return out;
}

// runs arrivals through the buffer on a 1 ms local time grid, popping what is due; returns the played sequences
std::vector<std::uint64_t> run(JitterBuffer& buffer, const std::vector<Arrival>& arrivals, const ClockMapping& mapping,
                               std::vector<std::int64_t>* pop_times = nullptr) {
  std::vector<std::uint64_t> played;
  std::size_t next = 0;
  const std::uint8_t payload[4] = {1, 2, 3, 4};
  const std::int64_t end = arrivals.back().arrival_ns + 2000 * kMs;
  for (std::int64_t now = 0; now <= end; now += kMs) {
    while (next < arrivals.size() && arrivals[next].arrival_ns <= now) {
      const Arrival& a = arrivals[next++];
      buffer.push(a.sequence, a.stamp_ns, a.arrival_ns, mapping, payload);
    }
    PlayedFrame frame;
    while (buffer.pop_due(now, frame)) {
      played.push_back(frame.sequence);
      if (pop_times != nullptr) pop_times->push_back(now - frame.remote_stamp_ns);
      EXPECT_EQ(frame.payload.size(), 4u);
    }
  }
  return played;
}

ClockMapping identity() {
  ClockMapping m;
  m.valid = true;
  return m;
}

TEST(JitterBuffer, PlaysEveryFrameAtStampPlusConstantDelayInStampOrder) {
  JitterBufferConfig config;
  config.base_delay_s = 0.05;
  config.length_s = 0.1;
  JitterBuffer buffer(config);
  // sigma 20 ms: every frame arrives well within d (100 ms past tau_b,D) and many overtake each other
  const std::vector<Arrival> arrivals = stream(1000, 0.05, 0.02, 1);
  std::vector<std::int64_t> delays;
  const std::vector<std::uint64_t> played = run(buffer, arrivals, identity(), &delays);
  ASSERT_EQ(played.size(), 1000u);
  EXPECT_TRUE(std::is_sorted(played.begin(), played.end()));
  // the delay the operator sees is tau_b,D + d on every frame (to the 1 ms pop grid)
  for (const std::int64_t d : delays) {
    EXPECT_GE(d, 150 * kMs);
    EXPECT_LE(d, 151 * kMs);
  }
  const JitterBufferStats& s = buffer.stats();
  EXPECT_EQ(s.late, 0u);
  EXPECT_EQ(s.played, 1000u);
  // transit about 50 + 16 ms (mean of |N(0, 20 ms)| = 20 sqrt(2/pi)); added latency = 150 ms - transit
  EXPECT_NEAR(s.transit_s.mean, 0.05 + 0.02 * std::sqrt(2.0 / M_PI), 0.002);
  EXPECT_NEAR(s.added_s.mean + s.transit_s.mean, 0.15, 1e-3);
  // occupancy: 100 Hz x the ~84 ms each frame waits, within a few frames
  EXPECT_GE(s.max_occupancy, 8);
  EXPECT_LE(s.max_occupancy, 16);
  EXPECT_EQ(buffer.occupancy(), 0);
  EXPECT_NEAR(s.added_trend(), 0.0, 1e-3);
  // what the operator tells the robot: tau_b = tau_b,D + d from the buffer, not from a constant in the robot
  const LinkReport report = make_link_report(buffer);
  EXPECT_DOUBLE_EQ(report.tau_b_s(), 0.15);
  EXPECT_EQ(report.buffer_length_ns, 100'000'000);
  EXPECT_EQ(report.frames_played, 1000u);
  EXPECT_NEAR(double(report.transit_mean_ns) * 1e-9, s.transit_s.mean, 1e-9);
}

TEST(JitterBuffer, DropsAndCountsFramesLaterThanTheBufferLength) {
  JitterBufferConfig config;
  config.base_delay_s = 0.05;
  config.length_s = 0.02;
  JitterBuffer buffer(config);
  // sigma 20 ms: |N| > 20 ms for about 31.7 % of the frames
  const std::vector<Arrival> arrivals = stream(2000, 0.05, 0.02, 2);
  const auto expected_late = std::count_if(arrivals.begin(), arrivals.end(), [](const Arrival& a) {
    return a.arrival_ns - a.stamp_ns > 70 * kMs;
  });
  const std::vector<std::uint64_t> played = run(buffer, arrivals, identity());
  const JitterBufferStats& s = buffer.stats();
  EXPECT_EQ(s.late, std::uint64_t(expected_late));
  EXPECT_EQ(s.played + s.late, 2000u);
  EXPECT_NEAR(double(s.late) / 2000.0, 0.317, 0.04);
  EXPECT_TRUE(std::is_sorted(played.begin(), played.end()));
}

TEST(JitterBuffer, DropsDuplicatesOverflowAndOversizedPayloads) {
  JitterBufferConfig config;
  config.base_delay_s = 1.0;
  config.length_s = 0.0;
  config.capacity = 3;
  config.max_payload_bytes = 8;
  JitterBuffer buffer(config);
  const std::uint8_t small[8] = {}, big[9] = {};
  EXPECT_EQ(buffer.push(1, 0, 0, identity(), small), JitterPush::kHeld);
  EXPECT_EQ(buffer.push(1, 0, 0, identity(), small), JitterPush::kDuplicate);
  EXPECT_EQ(buffer.push(2, 10, 0, identity(), big), JitterPush::kOversized);
  EXPECT_EQ(buffer.push(2, 10, 0, identity(), small), JitterPush::kHeld);
  EXPECT_EQ(buffer.push(3, 20, 0, identity(), small), JitterPush::kHeld);
  EXPECT_EQ(buffer.push(4, 30, 0, identity(), small), JitterPush::kFull);
  EXPECT_EQ(buffer.occupancy(), 3);
  EXPECT_EQ(buffer.next_due_ns(), 1'000'000'000);
  PlayedFrame frame;
  EXPECT_FALSE(buffer.pop_due(999'999'999, frame));
  ASSERT_TRUE(buffer.pop_due(1'000'000'000, frame));
  EXPECT_EQ(frame.sequence, 1u);
  EXPECT_EQ(buffer.push(1, 0, 5, identity(), small), JitterPush::kDuplicate) << "played already";
  // arriving after a newer frame played: late
  EXPECT_EQ(buffer.push(0, -10, 5, identity(), small), JitterPush::kLate);
  const JitterBufferStats& s = buffer.stats();
  EXPECT_EQ(s.duplicates, 2u);
  EXPECT_EQ(s.overflow, 1u);
  EXPECT_EQ(s.oversized, 1u);
  EXPECT_EQ(s.late, 1u);
}

TEST(JitterBuffer, UsesTheClockMappingAndShowsLatencyCreepWhenItGoesStale) {
  // the robot's clock is 3 s behind the operator's and runs 200 ppm slow; frames take 40 ms
  const double drift = -200e-6;
  const auto robot_at = [&](std::int64_t local) {
    return local - 3'000'000'000LL + std::llround(drift * double(local));
  };
  std::vector<Arrival> arrivals;
  for (int i = 0; i < 6000; ++i) {  // 60 s at 100 Hz
    const std::int64_t sent_local = 1'000'000'000LL + std::int64_t(i) * 10 * kMs;
    arrivals.push_back({std::uint64_t(i), robot_at(sent_local), sent_local + 40 * kMs});
  }
  JitterBufferConfig config;
  config.base_delay_s = 0.05;
  config.length_s = 0.05;
  // local -> robot mapping of a good sync: to_local(robot stamp) = the true send time
  ClockMapping synced;
  synced.valid = true;
  synced.reference_ns = 0;
  synced.offset_ns = -3e9;
  synced.drift = drift;
  JitterBuffer good(config);
  run(good, arrivals, synced);
  EXPECT_EQ(good.stats().played, 6000u);
  EXPECT_NEAR(good.stats().added_s.mean, 0.06, 1e-6);
  EXPECT_NEAR(good.stats().added_trend(), 0.0, 1e-6);
  // the same offset but no drift (a mapping frozen at t = 0): robot stamps fall behind by 200 us per second, so the
  // added latency shrinks at that rate (after 300 s every frame would be late; a fast robot clock makes it grow)
  ClockMapping stale = synced;
  stale.drift = 0.0;
  JitterBuffer creeping(config);
  run(creeping, arrivals, stale);
  EXPECT_NEAR(creeping.stats().added_trend(), -200e-6, 5e-6);
  EXPECT_NEAR(creeping.stats().added_s.max - creeping.stats().added_s.min, 0.012, 0.001);
}

}  // namespace
}  // namespace prescient::net
