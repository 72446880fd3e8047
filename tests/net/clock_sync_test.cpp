// net/clock_sync_test.cpp: the offset/drift estimator on synthetic exchanges with delay spikes, the sync packets'
// checks, and a loopback exchange against a client clock 5 s ahead drifting by 100 ppm.
#include "prescient/net/clock_sync.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <thread>
#include <vector>

namespace prescient::net {
namespace {

// a clock the test sets by hand
class ManualClock final : public Clock {
 public:
  std::int64_t now_ns() const override { return t_ns; }
  std::int64_t t_ns = 0;
};

constexpr std::int64_t kSecond = 1'000'000'000;

// the exchange of a client whose clock reads local = true + offset + drift x true, with legs of the given delays
SyncSample exchange_at(std::int64_t true_t1, std::int64_t up_ns, std::int64_t hold_ns, std::int64_t down_ns,
                       std::int64_t offset_ns, double drift) {
  const auto local = [&](std::int64_t t) { return t + offset_ns + std::llround(drift * double(t)); };
  SyncSample s;
  s.t1_ns = local(true_t1);
  s.t2_ns = true_t1 + up_ns;
  s.t3_ns = s.t2_ns + hold_ns;
  s.t4_ns = local(s.t3_ns + down_ns);
  return s;
}

TEST(ClockSyncEstimator, FitsOffsetAndDriftThroughTheLowestDelaySamplesDespiteSpikes) {
  // the remote is the true clock; the local one is 5 s ahead and gains 100 ppm
  const std::int64_t offset = 5 * kSecond;
  const double drift = 100e-6;
  ClockSyncEstimator estimator;
  std::mt19937_64 rng(3);
  std::exponential_distribution<double> queueing(1.0 / 200e3);  // 200 us mean queueing per leg
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {  // 10 Hz for 20 s
    const std::int64_t t = 100 * kSecond + i * kSecond / 10;
    std::int64_t up = 50'000 + std::llround(queueing(rng)), down = 50'000 + std::llround(queueing(rng));
    if (u(rng) < 0.2) up += 80'000'000;  // a one-sided 80 ms spike: offset wrong by 40 ms on that sample
    ASSERT_TRUE(estimator.add(exchange_at(t, up, 20'000, down, offset, drift)));
  }
  EXPECT_EQ(estimator.size(), 128);
  const ClockMapping& m = estimator.mapping();
  ASSERT_TRUE(m.valid);
  // remote = (local - offset) / (1 + drift): check at the end of the run and 10 s later (extrapolated)
  for (const std::int64_t true_t : {120 * kSecond, 130 * kSecond}) {
    const std::int64_t local = true_t + offset + std::llround(drift * double(true_t));
    const double error_us = double(m.to_remote(local) - true_t) * 1e-3;
    EXPECT_LT(std::abs(error_us), 60.0) << "at " << true_t / kSecond << " s";
    EXPECT_NEAR(double(m.to_local(true_t) - local) * 1e-3, 0.0, 60.0);
  }
  // d(remote - local)/d(local) = -drift / (1 + drift)
  EXPECT_NEAR(m.drift * 1e6, -100.0, 5.0);
  EXPECT_LT(estimator.min_delay_ns(), 200'000);
}

TEST(ClockSyncEstimator, HoldsTheDriftUntilTheSamplesSpanEnoughTime) {
  ClockSyncEstimator estimator;
  for (int i = 0; i < 5; ++i) {
    estimator.add(exchange_at(i * kSecond / 100, 100'000, 10'000, 100'000, -3 * kSecond, 1e-3));
  }
  EXPECT_EQ(estimator.mapping().drift, 0.0);
  EXPECT_NEAR(estimator.mapping().offset_ns, 3.0 * kSecond, 1e5);
}

TEST(ClockSyncEstimator, RefusesInconsistentStampsAndMapsBothWays) {
  ClockSyncEstimator estimator;
  EXPECT_FALSE(estimator.add(SyncSample{100, 50, 40, 200}));  // t3 < t2
  EXPECT_FALSE(estimator.add(SyncSample{100, 0, 500, 200}));  // hold longer than the round trip
  EXPECT_FALSE(estimator.add(SyncSample{100, 0, 0, 50}));     // t4 < t1
  EXPECT_EQ(estimator.size(), 0);
  EXPECT_FALSE(estimator.mapping().valid);
  EXPECT_EQ(estimator.mapping().to_remote(12345), 12345);
  ClockMapping m;
  m.valid = true;
  m.reference_ns = 7 * kSecond;
  m.offset_ns = -2.5e9;
  m.drift = 3e-4;
  for (const std::int64_t t : {std::int64_t{0}, 7 * kSecond, 1000 * kSecond}) {
    EXPECT_NEAR(double(m.to_local(m.to_remote(t)) - t), 0.0, 1.0);
  }
  EXPECT_EQ(m.to_remote(7 * kSecond), 7 * kSecond - 2'500'000'000LL);
  EXPECT_EQ(m.to_remote(17 * kSecond), 17 * kSecond - 2'500'000'000LL + 3'000'000);
}

TEST(ClockSyncPackets, ClientAcceptsOnlyAnswersToItsOwnRequestsOnceAndAuthenticated) {
  ManualClock client_clock, server_clock;
  client_clock.t_ns = 1000;
  server_clock.t_ns = 5000;
  HmacKey key("sync key");
  HmacKey wrong("not it");
  ClockSyncClient client(client_clock, &key);
  std::array<std::uint8_t, kMaxSyncBytes> request{}, response{};
  const std::size_t n = client.make_request(request);
  EXPECT_EQ(n, kSyncRequestBytes + kHmacBytes);
  PacketStatus status = PacketStatus::kOk;
  // an unkeyed server refuses a tagged request, a wrong key too
  EXPECT_EQ(answer_sync_request(std::span(request.data(), n), 5000, server_clock, nullptr, response, &status), 0u);
  EXPECT_EQ(status, PacketStatus::kBadHmac);
  EXPECT_EQ(answer_sync_request(std::span(request.data(), n), 5000, server_clock, &wrong, response, &status), 0u);
  server_clock.t_ns = 5100;
  const std::size_t m = answer_sync_request(std::span(request.data(), n), 5000, server_clock, &key, response, &status);
  ASSERT_EQ(m, kSyncResponseBytes + kHmacBytes);
  const std::span<const std::uint8_t> answer(response.data(), m);
  EXPECT_EQ(client.on_response(answer, 1400), PacketStatus::kOk);
  // t1 1000, t2 5000, t3 5100, t4 1400: delay 300, offset ((4000) + (3700)) / 2 = 3850
  EXPECT_EQ(client.estimator().last_delay_ns(), 300);
  EXPECT_DOUBLE_EQ(client.mapping().offset_ns, 3850.0);
  EXPECT_EQ(client.on_response(answer, 1500), PacketStatus::kReplay) << "answered already";
  // an answer to a request never sent
  std::array<std::uint8_t, kMaxSyncBytes> forged = response;
  wire::put_u64(forged, 8, 77);
  HmacKey(std::string_view("sync key")).compute(std::span(forged.data(), kSyncResponseBytes),
                                                std::span<std::uint8_t, kHmacBytes>(forged.data() + kSyncResponseBytes,
                                                                                    kHmacBytes));
  EXPECT_EQ(client.on_response(std::span(forged.data(), m), 1500), PacketStatus::kReplay);
  forged[30] ^= 1;
  EXPECT_EQ(client.on_response(std::span(forged.data(), m), 1500), PacketStatus::kBadHmac);
  EXPECT_EQ(client.rejected(), 3u);
}

TEST(ClockSyncLoopback, EstimatesA5SecondOffsetAnd100PpmDriftWithinAMillisecond) {
  SteadyClock robot_clock;                          // the server: the real clock
  SkewedClock operator_clock(robot_clock, 5 * kSecond, 100.0);  // the client: 5 s ahead, gaining 100 ppm
  UdpSocket server(Endpoint{kLoopbackAddress, 0});
  UdpSocket client_socket(Endpoint{kLoopbackAddress, 0});
  std::atomic<bool> stop{false};
  std::uint64_t answered = 0;
  std::thread server_thread([&] { answered = serve_clock_sync(server, robot_clock, nullptr, stop, 5); });
  ClockSyncClient client(operator_clock, nullptr);
  int samples = 0;
  for (int i = 0; i < 80; ++i) {  // 20 Hz for 4 s
    if (client.exchange(client_socket, server.local_endpoint(), std::chrono::milliseconds(200))) ++samples;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  stop = true;
  server_thread.join();
  EXPECT_GE(samples, 70);
  EXPECT_GE(answered, std::uint64_t(samples));
  // the truth: read both clocks at (nearly) the same instant
  const std::int64_t robot_now = robot_clock.now_ns();
  const std::int64_t mapped = client.mapping().to_remote(operator_clock.at_base(robot_now));
  const double error_ms = double(mapped - robot_now) * 1e-6;
  const double drift_ppm = client.mapping().drift * 1e6;
  std::printf("loopback sync: %d samples, error %.4f ms, drift %.1f ppm (true -100.0), min delay %.3f ms, "
              "residual rms %.4f ms\n",
              samples, error_ms, drift_ppm, double(client.estimator().min_delay_ns()) * 1e-6,
              client.estimator().residual_rms_ns() * 1e-6);
  EXPECT_LT(std::abs(error_ms), 1.0);
  EXPECT_NEAR(drift_ppm, -100.0, 50.0);
  // S8 with mapped stamps: a command stamped now by the operator, received 20 ms later by the robot
  const std::int64_t stamp = operator_clock.at_base(robot_now);
  const double tau_f_ms = double(robot_now + 20'000'000 - client.mapping().to_remote(stamp)) * 1e-6;
  EXPECT_NEAR(tau_f_ms, 20.0, 1.0);
}

}  // namespace
}  // namespace prescient::net
