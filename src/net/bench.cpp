// net/bench.cpp: the link layer's per-packet benchmarks.
#include "prescient/net/bench.hpp"

#include <array>
#include <cstdint>

#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/jitter_buffer.hpp"
#include "prescient/net/relay.hpp"

namespace prescient::net {

std::vector<core::BenchRecord> run_link_benchmarks(bool quick) {
  const int n = quick ? 200 : 20000;
  std::vector<core::BenchRecord> out;
  std::array<std::uint8_t, kMaxStateBytes> buffer{};
  HmacKey key("benchmark key");

  Command command, decoded;
  command.count = 40;
  for (int i = 0; i < 40; ++i) command.reference[std::size_t(i)] = 0.01 * i;
  ReplayWindow window;
  std::uint64_t sequence = 0;
  const auto command_round_trip = [&](HmacKey* k) {
    command.sequence = sequence++;
    const std::size_t bytes = encode_command(command, k, buffer);
    decode_command(std::span<const std::uint8_t>(buffer.data(), bytes), k, &window, decoded);
  };
  out.push_back(core::measure("link_command_codec", n, [&] { command_round_trip(nullptr); }, 10,
                              "encode + checked decode of a 40-reference command, replay window"));
  window.reset();
  out.push_back(core::measure("link_command_codec_hmac", n, [&] { command_round_trip(&key); }, 10,
                              "the same with HMAC-SHA256 (tag + verify)"));

  RobotState state, decoded_state;
  state.count = 100;
  ReplayWindow state_window;
  out.push_back(core::measure(
      "link_state_codec_hmac", n,
      [&] {
        state.sequence = sequence++;
        const std::size_t bytes = encode_state(state, &key, buffer);
        decode_state(std::span<const std::uint8_t>(buffer.data(), bytes), &key, &state_window, decoded_state);
      },
      10, "encode + checked decode of a 100-value state packet with HMAC-SHA256"));

  ClockSyncEstimator estimator;
  std::int64_t t = 0;
  for (int i = 0; i < 128; ++i, t += 100'000'000) estimator.add(SyncSample{t, t + 40'000, t + 50'000, t + 95'000});
  out.push_back(core::measure(
      "link_clock_sync_fit", n,
      [&] {
        t += 100'000'000;
        estimator.add(SyncSample{t, t + 40'000 + (t / 7) % 9000, t + 50'000, t + 95'000});
      },
      10, "one exchange into a full 128-sample window: select lowest delays, refit the line"));

  JitterBufferConfig config;
  config.base_delay_s = 0.3;
  config.length_s = 0.1;
  JitterBuffer jitter(config);
  ClockMapping identity;
  identity.valid = true;
  std::int64_t now = 0;
  std::uint64_t frame_sequence = 0;
  for (int i = 0; i < 40; ++i, now += 10'000'000) {
    jitter.push(frame_sequence++, now, now + 1'000'000, identity, std::span<const std::uint8_t>(buffer.data(), 400));
  }
  PlayedFrame frame;
  out.push_back(core::measure(
      "link_jitter_buffer", n,
      [&] {
        now += 10'000'000;
        jitter.push(frame_sequence++, now, now + 1'000'000, identity,
                    std::span<const std::uint8_t>(buffer.data(), 400));
        while (jitter.pop_due(now, frame)) {
        }
      },
      10, "push a 400-byte frame and pop what is due, 40 frames held (512 slots)"));

  LinkConfig link_config;
  link_config.loss = 0.1;
  LinkEmulator link(link_config);
  out.push_back(core::measure("link_relay_fate", n, [&] { link.forward(1.0); }, 10,
                              "one forward packet's fate: loss, delay, duplicate draws"));
  return out;
}

}  // namespace prescient::net
