// mocap/stream.hpp: playing a recording as MVN datagrams over UDP in real time (absolute deadlines, injected clock).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string_view>

#include "prescient/mocap/frame.hpp"
#include "prescient/mocap/mvn_protocol.hpp"
#include "prescient/mocap/recording.hpp"
#include "prescient/net/udp_socket.hpp"

namespace prescient::mocap {

// a monotonic clock that sleeps until absolute times; injected so that tests run without waiting
class Clock {
 public:
  virtual ~Clock() = default;
  // the current time [ns] on a monotonic scale
  virtual std::int64_t now_ns() = 0;
  // sleeps until now_ns() >= deadline_ns; returns false when a signal cut the sleep short
  virtual bool sleep_until_ns(std::int64_t deadline_ns) = 0;
};

// CLOCK_MONOTONIC, sleeping with clock_nanosleep(TIMER_ABSTIME): deadlines do not drift with the time spent working
class MonotonicClock final : public Clock {
 public:
  std::int64_t now_ns() override;
  bool sleep_until_ns(std::int64_t deadline_ns) override;
};

// how a stream lays out its datagrams: this project's own layout, or one of the ways other MVN versions send
enum class StreamLayout : std::uint8_t {
  kCurrent,          // the current header, one datagram per message, the 22 joints
  kLegacyHeader,     // the pre-2019 header: bytes 17-23 reserved (zero)
  kErgonomicJoints,  // MXTP20 with the 6 ergonomic joint angles after the 22 joints (28 items)
  kFingerPart,       // MXTP02 in two datagrams: the 23 body segments, then 40 finger-tracking segments
  kMixed,            // frame k in the (k mod 5)-th of: the four above, then all three at once (a legacy header,
                     // ergonomic joints and a finger part)
  kCount
};
// "current", "legacy-header", "ergonomic-joints", "finger-part", "mixed"
const char* to_string(StreamLayout layout);
// the layout named (as to_string writes it), or nothing
std::optional<StreamLayout> parse_stream_layout(std::string_view name);
// the encoding of frame k of a stream in that layout
EncodeLayout encode_layout(StreamLayout layout, std::int64_t k);

// how a recording is played
struct StreamOptions {
  double speed = 1.0;                     // x real time: frame k is due k / (rate_hz x speed) after the start
  bool loop = false;                      // start over at the end (sample counter and time code keep increasing)
  std::int64_t max_frames = -1;           // stop after this many frames; -1: the recording's length (forever with loop)
  std::uint8_t character_id = 0;          // the header's character ID
  std::uint32_t time_code_origin_ms = 0;  // time code of frame 0 [ms]: 0, the start of the recording (the spec)
  StreamLayout layout = StreamLayout::kCurrent;
  double progress_interval_s = 1.0;       // on_progress is called at most this often (wall time)
};

// what a stream sent
struct StreamStats {
  std::int64_t frames = 0;
  std::int64_t datagrams = 0;
  std::int64_t bytes = 0;           // UDP payload bytes
  std::int64_t late_frames = 0;     // sent more than one frame period after their deadline
  std::int64_t invalid_frames = 0;  // not sent: check_frame refused them (never for a frame load_recording checked)
  double max_lateness_s = 0.0;      // the largest delay of a send after its deadline
  double elapsed_s = 0.0;           // wall time from the first deadline to the last send

  // frames per second between the first and the last frame (0 with fewer than 2 frames)
  double achieved_rate_hz() const {
    return frames > 1 && elapsed_s > 0.0 ? static_cast<double>(frames - 1) / elapsed_s : 0.0;
  }
  // datagrams per second over the same span
  double datagrams_per_s() const { return elapsed_s > 0.0 ? static_cast<double>(datagrams) / elapsed_s : 0.0; }
};

// [out] frame: frame k of the stream: recording frame k mod n_frames, with sample_counter = k (mod 2^32) and
// time_code_ms = origin + round(1000 k / rate_hz) (mod 2^32): ms since the start of the recording, as the MVN
// specification has it. The time code follows the recording's time, not the wall clock, whatever the speed.
void read_stream_frame(const Recording& recording, const StreamOptions& options, std::int64_t k, BodyFrame& frame);

// sends the frames of a recording to `to` (read_stream_frame, encode_sample in encode_layout(options.layout, k):
// 02, then 20 with joint angles),
// each frame at its absolute deadline first + k / (rate_hz x speed). A frame that is late is sent at once, never
// skipped, and the next deadlines do not move. Stops after the last frame (max_frames, or the recording's end
// without loop) or when *stop becomes true. Calls on_progress (when set) at most every progress_interval_s.
// Socket errors throw std::system_error (from UdpSocket); a rate or speed that is not finite and > 0 throws
// std::invalid_argument.
StreamStats stream_recording(const Recording& recording, const StreamOptions& options, net::UdpSocket& socket,
                             const net::Endpoint& to, Clock& clock, const std::atomic<bool>* stop = nullptr,
                             const std::function<void(const StreamStats&)>& on_progress = {});

}  // namespace prescient::mocap
