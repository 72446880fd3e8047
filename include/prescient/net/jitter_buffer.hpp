// net/jitter_buffer.hpp: the operator's fixed-length playout buffer for the backward stream (Appendix III-D):
// a frame stamped t (robot clock, mapped to the local clock through the sync) plays out at t + tau_b,D + d, late
// frames are dropped and counted, and the latency it adds is measured so that a creep (clock skew) shows.
//
//   push(frame, arrival)  -> late (arrival after its playout time, or behind a frame already played): dropped
//                         -> duplicate (sequence seen) / full / oversized: dropped
//                         -> held until playout = to_local(stamp) + tau_b,D + d
//   pop_due(now)          -> the held frame with the earliest playout time <= now
// The backward delay the operator sees is then tau_b,D + d whatever the jitter (as long as it stays under d): the
// value the robot anticipates (S9 with the jitter buffer's K = d). Fixed storage, no allocation after construction.
// Hand-written rather than GStreamer's rtpjitterbuffer: the state stream is not RTP, and this one maps stamps
// through the link's clock sync and reports the latency it adds (the video's own buffer stays GStreamer's).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"

namespace prescient::net {

// the buffer's fixed parameters
struct JitterBufferConfig {
  double length_s = 0.1;            // d: how long past tau_b,D a frame may arrive and still play
  double base_delay_s = 0.75;       // tau_b,D: the deterministic backward delay
  int capacity = 512;               // frames held at most (rate x (tau_b,D + d) with margin)
  std::size_t max_payload_bytes = kMaxStateBytes;
};

// running mean, spread and extremes of a series (Welford)
struct RunningStats {
  std::uint64_t count = 0;
  double mean = 0.0, m2 = 0.0, min = 0.0, max = 0.0;
  void add(double x);
  double std() const;
};

// what the buffer did since it was built
struct JitterBufferStats {
  std::uint64_t pushed = 0;
  std::uint64_t played = 0;
  std::uint64_t late = 0;        // arrived after its playout time or behind a frame already played
  std::uint64_t duplicates = 0;  // a sequence already held or played
  std::uint64_t overflow = 0;    // the buffer was full
  std::uint64_t oversized = 0;   // payload over max_payload_bytes
  int max_occupancy = 0;
  RunningStats transit_s;        // arrival - mapped stamp of accepted frames: tau_b as it was on the wire
  RunningStats added_s;          // playout - arrival of played frames: the latency the buffer added
  RunningStats playout_late_s;   // pop time - playout time of played frames (how late the caller popped)
  // least-squares slope of the added latency against arrival time [s per s]: about 0 when the clocks are in sync,
  // about -drift when the mapping goes stale (the buffer's latency creeps)
  double added_trend() const;
  // the sums behind added_trend (x: arrival time since the first played frame [s], y: added latency [s])
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  std::int64_t first_arrival_ns = 0;
};

// one frame handed out; payload points into the buffer and is valid until the next push or pop
struct PlayedFrame {
  std::uint64_t sequence = 0;
  std::int64_t remote_stamp_ns = 0;  // as sent (robot clock)
  std::int64_t arrival_ns = 0;       // local clock
  std::int64_t playout_ns = 0;       // local clock: mapped stamp + tau_b,D + d
  std::span<const std::uint8_t> payload;
};

// what push did with a frame
enum class JitterPush : std::uint8_t { kHeld, kLate, kDuplicate, kFull, kOversized };

class JitterBuffer {
 public:
  explicit JitterBuffer(const JitterBufferConfig& config);

  // a frame arrived at arrival_ns (local clock); its stamp is mapped to the local clock with mapping.to_local
  JitterPush push(std::uint64_t sequence, std::int64_t remote_stamp_ns, std::int64_t arrival_ns,
                  const ClockMapping& mapping, std::span<const std::uint8_t> payload);
  // the earliest held frame whose playout time is at or before now_ns: true and [out] frame, else false
  bool pop_due(std::int64_t now_ns, PlayedFrame& frame);
  // playout time of the earliest held frame (local clock), or -1 when empty: when to call pop_due next
  std::int64_t next_due_ns() const;

  int occupancy() const { return occupancy_; }
  const JitterBufferStats& stats() const { return stats_; }
  const JitterBufferConfig& config() const { return config_; }
  // tau_b,D + d [ns]
  std::int64_t delay_ns() const { return delay_ns_; }

 private:
  struct Slot {
    bool held = false;
    std::uint64_t sequence = 0;
    std::int64_t remote_stamp_ns = 0, arrival_ns = 0, playout_ns = 0;
    std::size_t size = 0;
  };
  int earliest() const;

  JitterBufferConfig config_;
  std::int64_t delay_ns_ = 0;
  std::vector<Slot> slots_;             // (capacity)
  std::vector<std::uint8_t> storage_;   // (capacity x max_payload_bytes)
  std::vector<std::uint8_t> out_;       // (max_payload_bytes) the payload of the last popped frame
  int occupancy_ = 0;
  bool played_any_ = false;
  std::int64_t last_played_playout_ns_ = 0;
  ReplayWindow seen_;
  JitterBufferStats stats_;
};

// the buffer's figures as a link report for the robot: [out] everything but sequence and stamp, which the caller sets
LinkReport make_link_report(const JitterBuffer& buffer);

}  // namespace prescient::net
