// net/relay_test.cpp: the link emulator's draws (rates, distribution, determinism, outages) and the relay on
// loopback: 500 command packets at 100 Hz through tau_f,D = 0.2 s with jitter, loss and duplicates; the constant
// backward delay and an outage; clock-sync packets crossing undelayed.
#include "prescient/net/relay.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <thread>
#include <vector>

#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"

namespace prescient::net {
namespace {

TEST(LinkEmulator, DrawsTheConfiguredDelayLossAndDuplicateRates) {
  LinkConfig config;
  config.forward_delay_s = 0.2;
  config.forward_jitter_s = 2.0 / 15.0 * 0.2;
  config.loss = 0.1;
  config.duplicate = 0.05;
  config.seed = 11;
  LinkEmulator link(config);
  constexpr int n = 100000;
  RunningStats delay;
  int lost = 0, duplicated = 0;
  for (int i = 0; i < n; ++i) {
    const Fate f = link.forward(0.01 * i);
    lost += f.lost;
    duplicated += f.copies == 2;
    for (int c = 0; c < f.copies; ++c) delay.add(f.delay_s[c]);
  }
  // binomial standard deviations: 0.095 % on the loss, 0.069 % on the duplicates; Gaussian sd of the mean 0.09 ms
  EXPECT_NEAR(double(lost) / n, 0.1, 0.004);
  EXPECT_NEAR(double(duplicated) / (n - lost), 0.05, 0.003);
  EXPECT_NEAR(delay.mean, 0.2, 0.0005);
  EXPECT_NEAR(delay.std(), 0.02667, 0.0005);
  EXPECT_GE(delay.min, 0.0);
  // the same seed gives the same fates, another seed others
  LinkEmulator again(config), other([&] { LinkConfig c = config; c.seed = 12; return c; }());
  LinkEmulator first(config);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const Fate a = first.forward(0.0), b = again.forward(0.0), c = other.forward(0.0);
    EXPECT_EQ(a.copies, b.copies);
    EXPECT_EQ(a.delay_s[0], b.delay_s[0]);
    differ += a.delay_s[0] != c.delay_s[0];
  }
  EXPECT_GT(differ, 90);
}

TEST(LinkEmulator, OutagesDropBothWaysAndBackwardIsConstant) {
  LinkConfig config;
  config.backward_delay_s = 0.3;
  config.outages = {{1.0, 0.5}, {4.0, 1.0}};
  LinkEmulator link(config);
  EXPECT_FALSE(link.in_outage(0.999));
  EXPECT_TRUE(link.in_outage(1.0));
  EXPECT_TRUE(link.in_outage(1.499));
  EXPECT_FALSE(link.in_outage(1.5));
  EXPECT_TRUE(link.in_outage(4.7));
  EXPECT_EQ(link.forward(1.2).copies, 0);
  EXPECT_TRUE(link.forward(1.2).in_outage);
  EXPECT_EQ(link.backward(4.2).copies, 0);
  const Fate b = link.backward(3.0);
  EXPECT_EQ(b.copies, 1);
  EXPECT_EQ(b.delay_s[0], 0.3);
  const Fate s = link.sync(3.0, true);
  EXPECT_EQ(s.copies, 1);
  EXPECT_EQ(s.delay_s[0], 0.0);
  EXPECT_EQ(link.sync(1.2, false).copies, 0);
}

constexpr std::int64_t kMs = 1'000'000;

TEST(RelayLoopback, ForwardDelaysLossAndDuplicatesMatchTheConfiguration) {
  SteadyClock clock;
  UdpSocket op(Endpoint{kLoopbackAddress, 0});
  UdpSocket robot(Endpoint{kLoopbackAddress, 0});
  robot.set_receive_buffer_bytes(1 << 20);
  RelayConfig config;
  config.to_robot = robot.local_endpoint();
  config.link.forward_delay_s = 0.2;
  config.link.forward_jitter_s = 2.0 / 15.0 * 0.2;
  config.link.loss = 0.1;
  config.link.duplicate = 0.05;
  config.link.seed = 7;
  Relay relay(config);
  std::atomic<bool> stop{false};
  std::thread relay_thread([&] { relay.run(stop); });

  // the operator: 500 commands at 100 Hz, stamped at send
  constexpr int n = 500;
  std::vector<std::pair<std::uint64_t, double>> received;  // sequence, measured delay [s]
  std::thread sender([&] {
    std::array<std::uint8_t, kMaxCommandBytes> buffer{};
    const std::int64_t start = clock.now_ns();
    for (int i = 0; i < n; ++i) {
      const std::int64_t at = start + i * 10 * kMs;
      const timespec t{time_t(at / 1'000'000'000), long(at % 1'000'000'000)};
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
      Command c;
      c.sequence = std::uint64_t(i);
      c.operator_stamp_ns = clock.now_ns();
      c.count = 3;
      const std::size_t bytes = encode_command(c, nullptr, buffer);
      op.send_to(std::span<const std::uint8_t>(buffer.data(), bytes), relay.operator_endpoint());
    }
  });
  std::array<std::uint8_t, kMaxCommandBytes + 1> buffer{};
  Command c;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    const Received r = robot.receive(buffer, std::chrono::milliseconds(600));
    if (!r.ok()) {
      if (received.size() > 100) break;  // 600 ms without a packet after the stream: it is over
      continue;
    }
    const std::int64_t now = clock.now_ns();
    ASSERT_EQ(decode_command(std::span<const std::uint8_t>(buffer.data(), r.size_bytes), nullptr, nullptr, c),
              PacketStatus::kOk);
    received.emplace_back(c.sequence, double(now - c.operator_stamp_ns) * 1e-9);
  }
  sender.join();
  stop = true;
  relay_thread.join();
  const RelayReport& report = relay.report();

  // every fate, recomputed from the seed: the n-th packet to reach the relay is the n-th sent on loopback
  LinkEmulator link(config.link);
  std::map<std::uint64_t, std::vector<double>> expected;
  int expected_lost = 0, expected_duplicated = 0;
  for (int i = 0; i < n; ++i) {
    const Fate f = link.forward(0.0);
    expected_lost += f.lost;
    expected_duplicated += f.copies == 2;
    for (int k = 0; k < f.copies; ++k) expected[std::uint64_t(i)].push_back(f.delay_s[k]);
  }
  EXPECT_EQ(report.forward.received, std::uint64_t(n));
  EXPECT_EQ(report.forward.lost, std::uint64_t(expected_lost));
  EXPECT_EQ(report.forward.duplicated, std::uint64_t(expected_duplicated));
  EXPECT_EQ(received.size(), std::size_t(n - expected_lost + expected_duplicated));
  EXPECT_EQ(report.forward.sent, received.size());

  // each copy arrived within ~1 ms of its drawn delay
  RunningStats delay, error;
  std::map<std::uint64_t, int> copies;
  int within_1ms = 0, inversions = 0;
  for (std::size_t k = 0; k < received.size(); ++k) {
    const auto [sequence, measured] = received[k];
    delay.add(measured);
    const std::vector<double>& drawn = expected[sequence];
    ASSERT_FALSE(drawn.empty()) << "sequence " << sequence << " was meant to be lost";
    double best = 1e9;
    for (const double d : drawn) best = std::min(best, std::abs(measured - d));
    error.add(best);
    within_1ms += best < 1e-3;
    ++copies[sequence];
    if (k > 0 && sequence < received[k - 1].first) ++inversions;
  }
  const auto twice = std::count_if(copies.begin(), copies.end(), [](const auto& p) { return p.second == 2; });
  std::printf("relay: %zu received of %d sent (lost %d, duplicated %d), delay mean %.2f ms std %.2f ms "
              "(configured 200.00 / 26.67), |measured - drawn| mean %.3f ms max %.3f ms, within 1 ms %d, "
              "inversions %d, release late max %.3f ms\n",
              received.size(), n, expected_lost, expected_duplicated, delay.mean * 1e3, delay.std() * 1e3,
              error.mean * 1e3, error.max * 1e3, within_1ms, inversions, report.forward.release_late_s.max * 1e3);
  EXPECT_EQ(twice, expected_duplicated);
  EXPECT_GT(twice, 5);
  // measured on this 2-core machine shared with other builds (load ~3.5): 93-98 % within 1 ms, median 0.1-0.2 ms,
  // mean 0.25-1.3 ms: a few copies up to 10 ms late, and once a burst 70 ms late, when the relay or this receiver
  // was not scheduled (the relay's own release lateness is in its report)
  std::vector<double> errors;
  for (const auto& [sequence, measured] : received) {
    double best = 1e9;
    for (const double d : expected[sequence]) best = std::min(best, std::abs(measured - d));
    errors.push_back(best);
  }
  std::nth_element(errors.begin(), errors.begin() + std::ptrdiff_t(errors.size() / 2), errors.end());
  std::printf("relay: |measured - drawn| median %.3f ms\n", errors[errors.size() / 2] * 1e3);
  EXPECT_LT(errors[errors.size() / 2], 0.7e-3);
  EXPECT_GE(within_1ms, int(0.85 * double(received.size())));
  // against the configuration: sd of the mean of ~470 draws is 1.2 ms
  EXPECT_NEAR(delay.mean, 0.2, 0.005);
  EXPECT_NEAR(delay.std(), 0.0267, 0.004);
  EXPECT_NEAR(double(expected_lost) / n, 0.1, 0.05);
  EXPECT_GT(inversions, 50) << "sigma 26.7 ms at a 10 ms period reorders many packets";
  EXPECT_GT(report.forward.reordered, 50u);
}

TEST(RelayLoopback, BackwardDelayIsConstantOutagesDropAndSyncCrossesUndelayed) {
  SteadyClock clock;
  UdpSocket op(Endpoint{kLoopbackAddress, 0});
  UdpSocket robot(Endpoint{kLoopbackAddress, 0});
  RelayConfig config;
  config.to_robot = robot.local_endpoint();
  config.to_operator = op.local_endpoint();
  config.link.forward_delay_s = 0.5;
  config.link.backward_delay_s = 0.1;
  config.link.outages = {{0.3, 0.2}};
  Relay relay(config);
  std::atomic<bool> stop{false};
  std::thread relay_thread([&] { relay.run(stop); });
  const std::int64_t start = clock.now_ns();
  // a clock-sync request from the operator crosses the 0.5 s forward delay at once
  ClockSyncClient client(clock, nullptr);
  std::array<std::uint8_t, kMaxStateBytes + 1> buffer{};
  const std::size_t req = client.make_request(buffer);
  op.send_to(std::span<const std::uint8_t>(buffer.data(), req), relay.operator_endpoint());
  Received r = robot.receive(buffer, std::chrono::milliseconds(400));
  ASSERT_TRUE(r.ok());
  EXPECT_LT(double(clock.now_ns() - start) * 1e-9, 0.25);
  EXPECT_EQ(wire::get_u32(std::span<const std::uint8_t>(buffer.data(), 4), 0), kSyncRequestMagic);
  // the robot's state stream: 80 frames at 100 Hz from 0.05 s; those sent in [0.3, 0.5) meet the outage
  std::thread sender([&] {
    std::array<std::uint8_t, kMaxStateBytes> out{};
    for (int i = 0; i < 80; ++i) {
      const std::int64_t at = start + 50 * kMs + i * 10 * kMs;
      const timespec t{time_t(at / 1'000'000'000), long(at % 1'000'000'000)};
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
      RobotState s;
      s.sequence = std::uint64_t(i);
      s.robot_stamp_ns = clock.now_ns();
      const std::size_t bytes = encode_state(s, nullptr, out);
      robot.send_to(std::span<const std::uint8_t>(out.data(), bytes), relay.robot_endpoint());
    }
  });
  RunningStats delay;
  RobotState s;
  std::vector<std::uint64_t> got;
  while (true) {
    r = op.receive(buffer, std::chrono::milliseconds(500));
    if (!r.ok()) break;
    const std::int64_t now = clock.now_ns();
    ASSERT_EQ(decode_state(std::span<const std::uint8_t>(buffer.data(), r.size_bytes), nullptr, nullptr, s),
              PacketStatus::kOk);
    delay.add(double(now - s.robot_stamp_ns) * 1e-9);
    got.push_back(s.sequence);
  }
  sender.join();
  stop = true;
  relay_thread.join();
  std::printf("relay backward: %zu of 80, delay mean %.3f ms std %.3f ms min %.3f max %.3f, outage dropped %llu\n",
              got.size(), delay.mean * 1e3, delay.std() * 1e3, delay.min * 1e3, delay.max * 1e3,
              static_cast<unsigned long long>(relay.report().backward.outage_dropped));
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end())) << "a constant delay keeps the order";
  // frames 25..44 were sent inside the outage (+-1 at its edges, where the relay's start and the sender's differ)
  EXPECT_NEAR(double(relay.report().backward.outage_dropped), 20.0, 1.5);
  EXPECT_EQ(got.size() + relay.report().backward.outage_dropped, 80u);
  // measured under load ~3.5: mean 100.24-100.36 ms, std 0.5-0.9 ms, spread 4-6 ms
  EXPECT_NEAR(delay.mean, 0.1, 0.002);
  EXPECT_LT(delay.std(), 0.002);
  EXPECT_LT(delay.max - delay.min, 0.02);
  EXPECT_EQ(relay.report().forward.sync_packets, 1u);
  const nlohmann::json j = to_json(relay.report(), config);
  EXPECT_EQ(j["backward"]["received"], 80);
  EXPECT_EQ(j["config"]["outages"][0]["length_s"], 0.2);
}

}  // namespace
}  // namespace prescient::net
