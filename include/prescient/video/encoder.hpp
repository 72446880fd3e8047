// video/encoder.hpp: the robot side of the video stream: RGB frames to VP8 in RTP packets (RFC 7741), through a
// GStreamer pipeline that owns no socket: appsrc (RGB) ! videoconvert ! vp8enc (realtime) ! rtpvp8pay ! appsink.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

namespace prescient::video {

// the RTP payload type of the stream (dynamic range)
inline constexpr int kVp8PayloadType = 96;

struct EncoderConfig {
  int width_px = 640;                // frames pushed must have exactly this size
  int height_px = 240;
  double fps = 30.0;                 // nominal frame rate (the encoder's rate control and the caps)
  int bitrate_kbps = 1000;           // vp8enc target-bitrate, constant bit rate
  int mtu_bytes = 1200;              // largest RTP packet (rtpvp8pay mtu)
  int keyframe_interval = 30;        // at most this many frames between keyframes (vp8enc keyframe-max-dist)
  std::uint32_t ssrc = 0x5052534Eu;  // RTP SSRC ("PRSN")
  int cpu_used = 8;                  // vp8enc cpu-used: speed against quality (-16..16; 8 is the fastest realtime)
  int max_backlog_frames = 8;        // push() drops a frame (counted) when this many are still being encoded
};

// what the encoder did so far
struct EncoderStats {
  std::int64_t frames_pushed = 0;    // accepted by push()
  std::int64_t frames_dropped = 0;   // refused by push() because max_backlog_frames were still being encoded
  std::int64_t frames_encoded = 0;   // frames whose last packet (RTP marker bit) came out
  std::int64_t packets_out = 0;      // RTP packets produced
  std::int64_t bytes_out = 0;        // their bytes (RTP headers included)
  std::int64_t packets_drained = 0;  // handed to drain()'s sink
  // encode latency: push() -> the frame's last packet out of the pipeline (steady clock) [ms]
  double latency_last_ms = 0.0;
  double latency_mean_ms = 0.0;
  double latency_max_ms = 0.0;
};

// one VP8/RTP stream. Thread-safe: push(), drain(), wait_encoded(), request_keyframe() and stats() may be called
// from different threads (e.g. push from the render thread, drain from the sender thread). push() and drain()
// never block on the encoder: frames are encoded on GStreamer's streaming thread, packets wait in a queue here.
// Errors of the pipeline (posted on its bus) are thrown by push() as std::runtime_error.
class RtpVp8Encoder {
 public:
  // builds and starts the pipeline; std::runtime_error naming the missing element or the failure,
  // std::invalid_argument on a bad config
  explicit RtpVp8Encoder(const EncoderConfig& config);
  ~RtpVp8Encoder();
  RtpVp8Encoder(const RtpVp8Encoder&) = delete;
  RtpVp8Encoder& operator=(const RtpVp8Encoder&) = delete;

  const EncoderConfig& config() const;

  // queues one frame rgb (height_px x width_px x 3, else std::invalid_argument) for encoding; stamp_ns is the
  // frame's robot-clock time (it sets the RTP timestamp; a stamp not after the previous one is moved 1 ns after
  // it). Returns false when the frame was dropped because the encoder is max_backlog_frames behind.
  bool push(std::span<const std::uint8_t> rgb, std::int64_t stamp_ns);

  // hands every RTP packet produced so far to sink, in order, without waiting for the encoder; returns how many.
  // sink runs on the calling thread with no lock of the encoder held.
  int drain(const std::function<void(std::span<const std::uint8_t>)>& sink);

  // waits until every pushed frame's last packet is out (true) or timeout passed (false); for tests and tools
  bool wait_encoded(std::chrono::milliseconds timeout);

  // asks vp8enc for a keyframe as soon as possible (e.g. when the operator reports loss)
  void request_keyframe();

  EncoderStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace prescient::video
