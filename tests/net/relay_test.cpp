// net/relay_test.cpp: the link emulator's draws (rates, distribution, determinism, outages) and the relay on
// loopback: 500 command packets at 100 Hz through tau_f,D = 0.2 s with jitter, loss and duplicates; the constant
// backward delay and an outage; clock-sync packets crossing undelayed.
#include "prescient/net/relay.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "net_test_util.hpp"
#include "sanitizers.hpp"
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

using testing::kMs;

// the median lateness a loopback delivery may show: about 0.2 ms measured in a release build on this shared
// 2-core machine; the sanitizers slow every thread (measured median 3.5 ms with a parallel build running)
constexpr double kLatenessBound_s = tests::kSanitized ? 15e-3 : 1e-3;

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

  // match each packet's copies to its drawn delays (both copies leave in the order of their draws), then
  // lateness = measured - drawn: never negative (the relay never releases early; the stamp is read before the
  // send), small when the relay, the sender and this receiver are scheduled in time
  std::map<std::uint64_t, std::vector<double>> measured_by_sequence;
  int inversions = 0;
  RunningStats delay;
  for (std::size_t k = 0; k < received.size(); ++k) {
    measured_by_sequence[received[k].first].push_back(received[k].second);
    delay.add(received[k].second);
    if (k > 0 && received[k].first < received[k - 1].first) ++inversions;
  }
  std::vector<double> lateness;
  RunningStats drawn_stats;
  int twice = 0;
  for (auto& [sequence, measured] : measured_by_sequence) {
    std::vector<double> drawn = expected[sequence];
    ASSERT_EQ(measured.size(), drawn.size()) << "sequence " << sequence;
    twice += measured.size() == 2;
    std::sort(measured.begin(), measured.end());
    std::sort(drawn.begin(), drawn.end());
    for (std::size_t k = 0; k < drawn.size(); ++k) {
      lateness.push_back(measured[k] - drawn[k]);
      drawn_stats.add(drawn[k]);
    }
  }
  std::sort(lateness.begin(), lateness.end());
  const double median_late = lateness[lateness.size() / 2];
  const double p90_late = lateness[lateness.size() * 9 / 10];
  std::printf("relay: %zu received of %d sent (lost %d, duplicated %d), delay mean %.2f ms std %.2f ms (drawn "
              "%.2f / %.2f, configured 200.00 / 26.67), lateness min %.3f median %.3f p90 %.3f max %.3f ms, "
              "inversions %d, relay release late max %.3f ms\n",
              received.size(), n, expected_lost, expected_duplicated, delay.mean * 1e3, delay.std() * 1e3,
              drawn_stats.mean * 1e3, drawn_stats.std() * 1e3, lateness.front() * 1e3, median_late * 1e3,
              p90_late * 1e3, lateness.back() * 1e3, inversions, report.forward.release_late_s.max * 1e3);
  EXPECT_EQ(twice, expected_duplicated);
  EXPECT_GT(twice, 5);
  EXPECT_GE(lateness.front(), -1e-6) << "a copy left before its time";
  // measured on this 2-core machine shared with other builds (load ~3.5), release build: median 0.1-0.2 ms, p90
  // under 1 ms, a few copies up to 10 ms late when a thread was not scheduled; under the sanitizers and a
  // parallel build: median 3.5 ms, max 30 ms
  EXPECT_LT(median_late, kLatenessBound_s);
  EXPECT_LT(p90_late, 3 * kLatenessBound_s);
  // the draws against the configuration (fixed by the seed: sd of a 470-draw mean is 1.2 ms), and the measured
  // delays against the draws
  EXPECT_NEAR(drawn_stats.mean, 0.2, 0.004);
  EXPECT_NEAR(drawn_stats.std(), 0.0267, 0.003);
  EXPECT_NEAR(delay.mean, drawn_stats.mean, 2 * kLatenessBound_s);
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
  config.trace_path = (std::filesystem::temp_directory_path() /
                       ("prescient_relay_trace_" + std::to_string(::getpid()) + ".csv")).string();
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
  std::vector<std::int64_t> sent_stamps(80);
  std::thread sender([&] {
    std::array<std::uint8_t, kMaxStateBytes> out{};
    for (int i = 0; i < 80; ++i) {
      const std::int64_t at = start + 50 * kMs + i * 10 * kMs;
      const timespec t{time_t(at / 1'000'000'000), long(at % 1'000'000'000)};
      ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
      RobotState s;
      s.sequence = std::uint64_t(i);
      s.robot_stamp_ns = clock.now_ns();
      sent_stamps[std::size_t(i)] = s.robot_stamp_ns;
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
  // the frames sent inside [0.3, 0.5) s of the relay's clock met the outage (+-1 at its edges: a frame reaches
  // the relay a little after its stamp)
  int expected_dropped = 0;
  for (const std::int64_t stamp : sent_stamps) {
    const double t = double(stamp - relay.start_ns()) * 1e-9;
    expected_dropped += t >= 0.3 && t < 0.5;
  }
  EXPECT_NEAR(double(relay.report().backward.outage_dropped), double(expected_dropped), 1.0);
  EXPECT_NEAR(double(expected_dropped), 20.0, 3.0);
  EXPECT_EQ(got.size() + relay.report().backward.outage_dropped, 80u);
  // measured under load ~3.5, release build: mean 100.15-100.36 ms, std 0.07-0.9 ms, spread 0.4-6 ms
  EXPECT_GE(delay.min, 0.1 - 1e-6);
  EXPECT_NEAR(delay.mean, 0.1, 2 * kLatenessBound_s);
  EXPECT_LT(delay.std(), 2 * kLatenessBound_s);
  EXPECT_EQ(relay.report().forward.sync_packets, 1u);
  // the trace: one line per datagram (the sync request, then the 80 state frames), fates as counted
  std::ifstream trace(config.trace_path);
  std::string line;
  std::getline(trace, line);
  EXPECT_EQ(line, "direction,arrival_index,kind,sequence,bytes,fate,received_s,release_s,sent_s");
  int lines = 0, outage_lines = 0, sent_states = 0;
  while (std::getline(trace, line)) {
    ++lines;
    outage_lines += line.find(",outage,") != std::string::npos;
    if (line.rfind("backward,", 0) == 0 && line.find(",state,") != std::string::npos &&
        line.find(",sent,") != std::string::npos) {
      ++sent_states;
      // release_s - received_s = tau_b
      const std::size_t sent_at = line.find(",sent,") + 6;
      const double received_s = std::stod(line.substr(sent_at));
      const double release_s = std::stod(line.substr(line.find(',', sent_at) + 1));
      EXPECT_NEAR(release_s - received_s, 0.1, 1e-5) << line;
    }
  }
  EXPECT_EQ(lines, 81);
  EXPECT_EQ(std::uint64_t(outage_lines), relay.report().backward.outage_dropped);
  EXPECT_EQ(std::size_t(sent_states), got.size());
  std::filesystem::remove(config.trace_path);
  const nlohmann::json j = to_json(relay.report(), config);
  EXPECT_EQ(j["backward"]["received"], 80);
  EXPECT_EQ(j["config"]["outages"][0]["length_s"], 0.2);
}

TEST(RelayLoopback, ForgedPacketsInjectedOnTheLinkAreAllRejectedAndRealOnesStillPass) {
  SteadyClock clock;
  // one key object per thread, as the processes do (an HmacKey's OpenSSL context must not be shared: ASan caught
  // a double free inside HMAC_Init_ex when the sender thread and this one used the same key at once)
  HmacKey key("operator and robot"), sender_key("operator and robot");
  UdpSocket op(Endpoint{kLoopbackAddress, 0});
  UdpSocket robot(Endpoint{kLoopbackAddress, 0});
  RelayConfig config;
  config.to_robot = robot.local_endpoint();
  config.link.forward_delay_s = 0.05;
  config.link.forward_jitter_s = 0.005;
  config.link.forge_rate_hz = 300.0;
  Relay relay(config);
  std::atomic<bool> stop{false};
  std::thread relay_thread([&] { relay.run(stop); });
  std::thread sender([&] {
    std::array<std::uint8_t, kMaxCommandBytes> out{};
    for (int i = 0; i < 40; ++i) {
      Command c;
      c.sequence = std::uint64_t(1000 + i);
      c.operator_stamp_ns = clock.now_ns();
      c.count = 12;
      const std::size_t bytes = encode_command(c, &sender_key, out);
      op.send_to(std::span<const std::uint8_t>(out.data(), bytes), relay.operator_endpoint());
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  ReplayWindow window;
  Command c;
  std::array<std::uint8_t, kMaxCommandBytes + 1> buffer{};
  std::array<int, kPacketStatusCount> by_status{};
  std::vector<std::uint64_t> accepted;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(700);
  while (std::chrono::steady_clock::now() < until) {
    const Received r = robot.receive(buffer, std::chrono::milliseconds(50));
    if (!r.ok()) continue;
    const PacketStatus status = decode_command(std::span<const std::uint8_t>(buffer.data(), r.size_bytes), &key,
                                               &window, c);
    ++by_status[std::size_t(status)];
    if (status == PacketStatus::kOk) accepted.push_back(c.sequence);
  }
  stop = true;  // the forger stops with the relay: what it sent after the loop above is not read
  sender.join();
  relay_thread.join();
  const std::uint64_t forged = relay.report().forward.forged;
  std::printf("relay forging: %llu forged injected, %d rejected bad_hmac, %zu real accepted\n",
              static_cast<unsigned long long>(forged), by_status[std::size_t(PacketStatus::kBadHmac)],
              accepted.size());
  EXPECT_GT(forged, 100u);
  EXPECT_GE(std::uint64_t(by_status[std::size_t(PacketStatus::kBadHmac)]) + 5, forged);
  EXPECT_GT(by_status[std::size_t(PacketStatus::kBadHmac)], 100);
  EXPECT_EQ(accepted.size(), 40u) << "forgeries with sequences just ahead did not lock real commands out";
  EXPECT_EQ(by_status[std::size_t(PacketStatus::kBadHmac)] + int(accepted.size()),
            std::accumulate(by_status.begin(), by_status.end(), 0));
}

}  // namespace
}  // namespace prescient::net
