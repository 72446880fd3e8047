// runtime/operator_node.hpp: the operator process — a schedule of motions (or a live Xsens stream) sent as commands at
// 100 Hz, the robot's state shown through the jitter buffer, clock sync both ways, link reports, and the exact log
// the evaluation reads.
//
//   schedule (build_schedule: lead | per motion: reposition, rest_before, motion, rest_after | tail), or
//   live MVN frames (mocap::MvnReceiver -> retarget_step, mvn thread)
//        |
//   send thread, 100 Hz, clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC:
//        row of tick k -> net::Command (sequence from 1, operator_stamp_ns = now, HMAC) -> relay
//        -> the current-command slot (seqlock: what the operator "does" now; read by the log)
//   receive thread, one socket (runtime::classify):
//        PSTA  -> decode_state (HMAC, replay window) -> net::JitterBuffer (robot stamp mapped by the
//                 robot->operator ClockMapping, playout = mapped + tau_b,D + d) -> pop when due -> log row
//        RTP   -> VideoSink (the video decoder plugs in here; default: count)
//        PSYQ  -> answer_sync_request (the robot maps operator stamps with it)
//        PSYR  -> ClockSyncClient (requests sent to the relay, a few per second)
//        every 0.5 s: net::make_link_report of the jitter buffer -> relay -> robot (tau_b = tau_b,D + d)
//   run(): starts both threads (and the mvn thread), prints progress once a second, joins, writes nothing itself:
//        write_outputs(dir) writes operator_log.csv and operator_summary.json atomically.
// States are not buffered before the clock sync has its first samples (counted as before_sync): an identity
// mapping would misplace them by the clock offset.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "prescient/io/dataset.hpp"
#include "prescient/net/udp_socket.hpp"
#include "prescient/runtime/protocol.hpp"

namespace prescient::runtime {

// ---------------------------------------------------------------------------------------------------------------
// the schedule: every command row, precomputed

// where a tick of the schedule is
enum class Segment : std::uint8_t { kLead, kReposition, kRestBefore, kMotion, kRestAfter, kTail, kLive };
// "lead", "reposition", "rest_before", "motion", "rest_after", "tail", "live"
const char* to_string(Segment segment);

// how a schedule is laid out [s]
struct ScheduleConfig {
  double rate_hz = 100.0;       // command rate; motions are resampled to it
  double lead_s = 3.0;          // the first sample held before everything (the robot engages, clocks sync)
  double reposition_s = 1.5;    // min-jerk from the current command to the motion's first sample
  double rest_before_s = 1.5;   // the first sample held
  double rest_after_s = 1.5;    // the last sample held
  double tail_s = 3.0;          // after the last motion: the last sample held while the last states come back
};

// one motion's place in the schedule (ticks are row indices; times are k / rate_hz after the node starts)
struct ScheduleEntry {
  std::string task, id, source;
  int first_tick = 0;         // its reposition starts (its lead, for motion 0)
  int motion_first_tick = 0;  // its first sample
  int motion_last_tick = 0;   // its last sample
  int last_tick = 0;          // its rest_after ends (inclusive)
};

// every command row of a run. Row k is sent at k / rate_hz after the start.
struct Schedule {
  double rate_hz = 100.0;
  std::vector<std::string> names;  // (n_signals) the command's signals, in the motions' column order
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> values;  // (n_ticks x n_signals)
  std::vector<int> motion_index;      // (n_ticks) index into motions
  std::vector<Segment> segment;       // (n_ticks)
  std::vector<double> motion_time_s;  // (n_ticks) time since its motion's first sample (negative before)
  std::vector<ScheduleEntry> motions;

  int n_ticks() const { return static_cast<int>(values.rows()); }
  int n_signals() const { return static_cast<int>(names.size()); }
};

// lays the motions out: lead, then per motion reposition (min-jerk, 10 t^3 - 15 t^4 + 6 t^5), rest_before, the
// motion resampled to rate_hz (linear interpolation), rest_after; then the tail. Throws core::InputError naming the
// motion's source when it has no sample, when its signals differ from the first motion's, when it has more than
// net::kMaxCommandValues signals, or when a value is not finite (with its row and column).
Schedule build_schedule(const std::vector<core::Motion>& motions, const ScheduleConfig& config);

// selects motions: `names` entries "task/id" or "id" (each must match; the schedule follows their order; empty: all
// in the dataset's order), then the first max_motions (0: all). Throws core::InputError("--motions", ...) naming an
// entry that matches nothing.
std::vector<core::Motion> select_motions(std::vector<core::Motion> motions, const std::vector<std::string>& names,
                                         int max_motions);

// ---------------------------------------------------------------------------------------------------------------
// the node

// receives the robot's RTP video datagrams (called on the receive thread; must not block for long). The video
// decoder (module video) plugs in here; the node only counts without one.
class VideoSink {
 public:
  virtual ~VideoSink() = default;
  // [in] datagram: one RTP datagram as received; arrival_ns: operator steady clock
  virtual void on_rtp(std::span<const std::uint8_t> datagram, std::int64_t arrival_ns) = 0;
  // true when the robot should send a keyframe now (the receive thread then sends a PKEY request to it)
  virtual bool take_keyframe_request() { return false; }
  // the robot took camera frame frame_id at captured_ns (its physics stamp, mapped to the operator's steady clock by
  // the clock sync): called from the receive thread with the first state that carries a new frame id
  virtual void on_frame_captured(std::uint64_t /*frame_id*/, std::int64_t /*captured_ns*/) {}
};

// the live input: an Xsens MVN network stream, retargeted frame by frame
struct LiveMvnConfig {
  net::Endpoint listen;           // where the MVN stream arrives (mocap-stream --to)
  double duration_s = 0.0;        // stop after this long from the first frame (0: until stopped or timed out)
  double timeout_s = 2.0;         // stop when no frame came for this long after the first one
  double rate_hz = 60.0;          // not used to time anything: the stream's frames are used as they arrive
};

// the node's fixed parameters
struct OperatorConfig {
  net::Endpoint listen{net::kLoopbackAddress, kOperatorPort};  // its one socket (port 0: ephemeral)
  net::Endpoint relay{net::kLoopbackAddress, kRelayOperatorPort};  // commands, link reports, sync requests go here
  double rate_hz = 100.0;              // command rate
  double tail_s = 3.0;                 // live input: receiving after the stream ends (a schedule has its own tail)
  double jitter_buffer_s = 0.1;        // d
  double backward_delay_s = 0.75;      // tau_b,D: the relay's backward delay
  double link_report_period_s = 0.5;
  double sync_rate_hz = 5.0;           // clock-sync requests per second (20 Hz until 8 samples)
  int sync_min_samples = 3;            // states are buffered once the sync has this many samples
  std::vector<std::uint8_t> key;       // pre-shared HMAC key (empty: no HMAC)
  std::optional<LiveMvnConfig> live;   // set: live input instead of a schedule
  bool progress = true;                // a line on stderr once a second
};

// the log: one row per played-out state; columns (n = signals):
//   t_s (operator time at playout, s since the node started), motion, segment (text in the CSV: to_string),
//   motion_t_s, op_<name> (n), seen_<name> (n), ref_<name> (n), del_<name> (n), the kMetaCount meta_name()s,
//   state_sequence, command_sequence, command_stamp_s (the answered command's operator stamp, s since start),
//   robot_stamp_s (robot clock, raw), stamp_mapped_s, arrival_s, playout_s (s since start)
struct OperatorLog {
  std::vector<std::string> columns;
  std::vector<double> values;  // (rows x columns.size()) row-major; segment stored as its enumerator value
  int n_columns() const { return static_cast<int>(columns.size()); }
  int n_rows() const { return columns.empty() ? 0 : static_cast<int>(values.size() / columns.size()); }
  double at(int row, int column) const { return values[static_cast<std::size_t>(row) * columns.size() + column]; }
  // index of a column; throws std::out_of_range when absent
  int column(const std::string& name) const;
};

// the operator process. Construction binds the socket (bad address or port in use: std::system_error) and checks
// the schedule; run() blocks until the schedule (and its tail) is done or stop is set; then log() and summary()
// hold the run.
class OperatorNode {
 public:
  // [in] schedule: ignored (may be empty) when config.live is set; video: not owned, may be null (count only)
  OperatorNode(const OperatorConfig& config, Schedule schedule, VideoSink* video = nullptr);
  ~OperatorNode();
  OperatorNode(const OperatorNode&) = delete;
  OperatorNode& operator=(const OperatorNode&) = delete;

  // the bound socket (its port when 0 was asked)
  const net::Endpoint& local_endpoint() const;
  // the live input's bound socket (port 0 without live input)
  const net::Endpoint& mvn_endpoint() const;
  // runs the node; returns when done or when stop is set (then within ~50 ms)
  void run(const std::atomic<bool>& stop);
  // the command being sent now (what the operator does), any thread: [out] out, returns the values written (0
  // before the first command)
  int current_command(std::span<double> out) const;
  // the operator steady clock [ns] at which tick 0 was due (the origin of every _s time of the log)
  std::int64_t start_ns() const;
  const Schedule& schedule() const;
  const OperatorLog& log() const;
  // the run's figures (see operator_node.cpp: commands, states by status, jitter buffer, clock sync, video,
  // latencies per stage, the schedule)
  nlohmann::json summary() const;
  // writes dir/operator_log.csv and dir/operator_summary.json (each atomically; dir created)
  void write_outputs(const std::filesystem::path& dir) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// parses a hex key ("00ff..."; even length, at least one byte); throws core::InputError(option, ...) otherwise
std::vector<std::uint8_t> parse_hex_key(const std::string& option, const std::string& hex);

}  // namespace prescient::runtime
