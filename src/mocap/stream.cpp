// mocap/stream.cpp: the real-time player of recordings as MVN datagrams.
#include "prescient/mocap/stream.hpp"

#include <cmath>
#include <stdexcept>

#include "prescient/core/monotonic.hpp"
#include "prescient/mocap/mvn_protocol.hpp"

namespace prescient::mocap {

const char* to_string(StreamLayout layout) {
  switch (layout) {
    case StreamLayout::kCurrent: return "current";
    case StreamLayout::kLegacyHeader: return "legacy-header";
    case StreamLayout::kErgonomicJoints: return "ergonomic-joints";
    case StreamLayout::kFingerPart: return "finger-part";
    case StreamLayout::kMixed: return "mixed";
    case StreamLayout::kCount: break;
  }
  return "unknown";
}

std::optional<StreamLayout> parse_stream_layout(std::string_view name) {
  for (int l = 0; l < static_cast<int>(StreamLayout::kCount); ++l) {
    if (name == to_string(static_cast<StreamLayout>(l))) return static_cast<StreamLayout>(l);
  }
  return std::nullopt;
}

EncodeLayout encode_layout(StreamLayout layout, std::int64_t k) {
  switch (layout) {
    case StreamLayout::kCurrent: return {};
    case StreamLayout::kLegacyHeader: return {.header = HeaderLayout::kLegacy};
    case StreamLayout::kErgonomicJoints: return {.ergonomic_joints = true};
    case StreamLayout::kFingerPart: return {.finger_segments = kMaxFingerSegments};
    case StreamLayout::kMixed:
      if (k % 5 == 4) {
        return {.header = HeaderLayout::kLegacy, .ergonomic_joints = true, .finger_segments = kMaxFingerSegments};
      }
      return encode_layout(static_cast<StreamLayout>(k % 5), k);
    case StreamLayout::kCount: break;
  }
  return {};
}

std::int64_t MonotonicClock::now_ns() { return core::monotonic_now_ns(); }

bool MonotonicClock::sleep_until_ns(std::int64_t deadline_ns) { return core::sleep_until_monotonic_ns(deadline_ns); }

void read_stream_frame(const Recording& recording, const StreamOptions& options, std::int64_t k, BodyFrame& frame) {
  read_frame(recording, static_cast<int>(k % recording.n_frames()), frame);
  const std::int64_t offset_ms = std::llround(1000.0 * static_cast<double>(k) / recording.rate_hz);
  frame.sample_counter = static_cast<std::uint32_t>(k & 0xffffffff);
  frame.time_code_ms = static_cast<std::uint32_t>((options.time_code_origin_ms + offset_ms) & 0xffffffff);
}

StreamStats stream_recording(const Recording& recording, const StreamOptions& options, net::UdpSocket& socket,
                             const net::Endpoint& to, Clock& clock, const std::atomic<bool>* stop,
                             const std::function<void(const StreamStats&)>& on_progress) {
  if (!std::isfinite(recording.rate_hz) || recording.rate_hz <= 0.0 || !std::isfinite(options.speed) ||
      options.speed <= 0.0) {
    throw std::invalid_argument("stream_recording: rate and speed must be finite and > 0");
  }
  StreamStats stats;
  const std::int64_t n_frames = options.max_frames >= 0 ? options.max_frames
                                : options.loop          ? -1
                                                        : recording.n_frames();
  const double period_ns = 1e9 / (recording.rate_hz * options.speed);
  const std::int64_t progress_ns = std::llround(options.progress_interval_s * 1e9);
  BodyFrame frame;
  SampleDatagrams datagrams;
  const std::int64_t start_ns = clock.now_ns();
  std::int64_t last_progress_ns = start_ns;
  std::int64_t last_send_ns = start_ns;
  for (std::int64_t k = 0; n_frames < 0 || k < n_frames; ++k) {
    // absolute deadlines from the start: no drift, whatever the time spent per frame
    const std::int64_t deadline_ns = start_ns + std::llround(static_cast<double>(k) * period_ns);
    while (clock.now_ns() < deadline_ns) {
      if (stop != nullptr && stop->load()) break;
      clock.sleep_until_ns(deadline_ns);  // false on a signal: check the stop flag, sleep again
    }
    if (stop != nullptr && stop->load()) break;

    read_stream_frame(recording, options, k, frame);
    if (encode_sample(frame, options.character_id, datagrams, encode_layout(options.layout, k)) !=
        DatagramStatus::kOk) {
      ++stats.invalid_frames;
      continue;
    }
    for (int d = 0; d < datagrams.count; ++d) {
      stats.bytes += static_cast<std::int64_t>(socket.send_to(datagrams.datagram(d), to));
      ++stats.datagrams;
    }
    last_send_ns = clock.now_ns();
    ++stats.frames;
    const double lateness_s = static_cast<double>(last_send_ns - deadline_ns) * 1e-9;
    if (lateness_s > stats.max_lateness_s) stats.max_lateness_s = lateness_s;
    if (static_cast<double>(last_send_ns - deadline_ns) > period_ns) ++stats.late_frames;
    stats.elapsed_s = static_cast<double>(last_send_ns - start_ns) * 1e-9;
    if (on_progress && last_send_ns - last_progress_ns >= progress_ns) {
      last_progress_ns = last_send_ns;
      on_progress(stats);
    }
  }
  return stats;
}

}  // namespace prescient::mocap
