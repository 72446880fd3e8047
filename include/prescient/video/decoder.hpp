// video/decoder.hpp: the operator side of the video stream: RTP packets (VP8) to RGB frames behind a jitter
// buffer, through a GStreamer pipeline that owns no socket: appsrc (application/x-rtp) ! rtpjitterbuffer ! rtpvp8depay
// ! vp8dec ! videoconvert ! video/x-raw,format=RGB ! appsink.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "prescient/video/frame.hpp"

namespace prescient::video {

struct DecoderConfig {
  int width_px = 640;               // the expected frame size (preallocation; decoded frames keep the stream's size)
  int height_px = 240;
  // d: the rtpjitterbuffer's latency: it holds the stream's first packet this long, then passes packets in order
  // as they come and waits at most this long for a missing one. A frame is handed to pop() as soon as it is
  // decoded: a fixed playout delay is the caller's (by the frame id or the robot stamp the state packets carry).
  int latency_ms = 100;
  std::uint32_t ssrc = 0x5052534Eu;  // accept only this RTP SSRC (0: any)
  int payload_type = 96;            // accept only this RTP payload type
  int max_ready_frames = 8;         // decoded frames kept for pop(); the oldest is dropped (counted) beyond
  // take_keyframe_request() says true at most this often [ms]
  int keyframe_request_interval_ms = 200;
};

// what the decoder did so far
struct DecoderStats {
  std::int64_t packets_in = 0;      // push_rtp() calls
  std::int64_t malformed = 0;       // dropped: not RTP version 2, too short, bad padding / CSRC / extension lengths
  std::int64_t foreign = 0;         // dropped: well-formed RTP of another SSRC or payload type
  std::int64_t backlog_dropped = 0; // dropped: more than 4 MB were still waiting in front of the jitter buffer
  std::int64_t packets_missing = 0;  // sequence numbers skipped by the packets pushed (lost or reordered)
  std::int64_t keyframe_requests = 0;  // times take_keyframe_request() said true
  std::int64_t frames_out = 0;      // decoded frames that reached the appsink
  std::int64_t frames_popped = 0;   // handed to pop()
  std::int64_t frames_dropped = 0;  // decoded but dropped because max_ready_frames were waiting
  std::int64_t errors = 0;          // errors the pipeline posted (each restarts the pipeline)
  std::int64_t warnings = 0;        // warnings the pipeline posted (e.g. a frame vp8dec could not decode)
  std::string last_error;           // the newest error or warning, "" when none
};

// one VP8/RTP stream's receiver. Thread-safe: push_rtp(), pop() and stats() may be called from different threads.
// Neither blocks: decoding runs on GStreamer's streaming threads.
class RtpVp8Decoder {
 public:
  // builds and starts the pipeline; std::runtime_error naming the missing element or the failure
  explicit RtpVp8Decoder(const DecoderConfig& config);
  ~RtpVp8Decoder();
  RtpVp8Decoder(const RtpVp8Decoder&) = delete;
  RtpVp8Decoder& operator=(const RtpVp8Decoder&) = delete;

  const DecoderConfig& config() const;

  // hands one received datagram to the jitter buffer; never throws on its content: malformed or foreign packets
  // are counted and dropped
  void push_rtp(std::span<const std::uint8_t> packet);

  // moves the oldest decoded frame into out [out] (swapping storage, so a reused out does not allocate) and
  // returns true, or returns false when none is ready
  bool pop(Frame& out);

  // true when the robot should send a keyframe (RtpVp8Encoder::request_keyframe(), the operator carries the wish
  // over its own link): a packet was missing since the last request, or packets arrived for
  // keyframe_request_interval_ms without a decoded frame. Says true at most once per
  // keyframe_request_interval_ms. Without these requests a lost packet spoils the frames up to the next periodic
  // keyframe (their id strips fail the check) and a lost keyframe stops the stream up to the next one.
  bool take_keyframe_request();

  DecoderStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// checks the fixed RTP header (RFC 3550 section 5.1) of a datagram: version 2, room for the CSRC list, the header
// extension and the padding it declares, and a non-empty payload
bool is_well_formed_rtp(std::span<const std::uint8_t> packet);

}  // namespace prescient::video
