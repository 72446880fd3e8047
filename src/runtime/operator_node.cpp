// runtime/operator_node.cpp: the operator process — schedule, 100 Hz command sender, state receiver, log, summary.
#include "prescient/runtime/operator_node.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iterator>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include <fmt/format.h>

#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"
#include "prescient/core/monotonic.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/mocap/frame.hpp"
#include "prescient/mocap/mvn_protocol.hpp"
#include "prescient/mocap/mvn_receiver.hpp"
#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/net/jitter_buffer.hpp"
#include "prescient/retarget/retarget.hpp"
#include "prescient/runtime/latency_series.hpp"

namespace prescient::runtime {

const char* to_string(Segment segment) {
  switch (segment) {
    case Segment::kLead: return "lead";
    case Segment::kReposition: return "reposition";
    case Segment::kRestBefore: return "rest_before";
    case Segment::kMotion: return "motion";
    case Segment::kRestAfter: return "rest_after";
    case Segment::kTail: return "tail";
    case Segment::kLive: return "live";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------------------------
// schedule

namespace {

int ticks_of(double seconds, double rate_hz) { return static_cast<int>(std::lround(std::max(0.0, seconds) * rate_hz)); }

// the min-jerk profile 10 s^3 - 15 s^4 + 6 s^5 over s in [0, 1]
double min_jerk(double s) { return s * s * s * (10.0 + s * (-15.0 + 6.0 * s)); }

// every motion checked (the first one's signals in the same order, finite samples) and resampled to the command
// rate
std::vector<core::Trajectory> resampled_motions(const std::vector<core::Motion>& motions, double rate_hz) {
  const core::Trajectory& first = motions.front().trajectory;
  const int n = first.n_signals();
  std::vector<core::Trajectory> resampled;
  resampled.reserve(motions.size());
  for (const core::Motion& motion : motions) {
    const core::Trajectory& t = motion.trajectory;
    if (t.names != first.names) {
      throw core::InputError(t.source, "its signals differ from those of " + first.source +
                                           " (a schedule's motions command the same signals in the same order)");
    }
    if (t.n_samples() < 1 || t.values.rows() != t.n_samples() || t.values.cols() != n) {
      throw core::InputError(t.source, "no sample, or values that do not match the time stamps");
    }
    for (int i = 0; i < t.n_samples(); ++i) {
      if (!std::isfinite(t.time_s(i))) {
        throw core::InputError(t.source, fmt::format("sample {}: time stamp is not finite", i + 1));
      }
      for (int j = 0; j < n; ++j) {
        if (!std::isfinite(t.values(i, j))) {
          throw core::InputError(t.source, fmt::format("sample {} (t = {} s), signal '{}' (column {}): value is not "
                                                       "finite", i + 1, t.time_s(i), t.names[j], j + 1));
        }
      }
    }
    resampled.push_back(t.n_samples() > 1 ? core::resample_uniform(t, rate_hz) : t);
  }
  return resampled;
}

}  // namespace

Schedule build_schedule(const std::vector<core::Motion>& motions, const ScheduleConfig& config) {
  if (motions.empty()) throw core::InputError("schedule", "no motion to schedule");
  if (!std::isfinite(config.rate_hz) || config.rate_hz <= 0.0) {
    throw core::InputError("schedule", fmt::format("rate must be finite and > 0 Hz, got {}", config.rate_hz));
  }
  const core::Trajectory& first = motions.front().trajectory;
  const int n = first.n_signals();
  if (n < 1) throw core::InputError(first.source, "no signal to command");
  if (n > net::kMaxCommandValues) {
    throw core::InputError(first.source, fmt::format("{} signals, more than a command carries ({})", n,
                                                     net::kMaxCommandValues));
  }
  const std::vector<core::Trajectory> resampled = resampled_motions(motions, config.rate_hz);

  const double rate = config.rate_hz;
  const int lead = ticks_of(config.lead_s, rate), reposition = ticks_of(config.reposition_s, rate);
  const int rest_before = ticks_of(config.rest_before_s, rate), rest_after = ticks_of(config.rest_after_s, rate);
  const int tail = ticks_of(config.tail_s, rate);
  long long total = lead + tail;
  for (const core::Trajectory& t : resampled) total += reposition + rest_before + t.n_samples() + rest_after;
  if (total > 100'000'000) throw core::InputError("schedule", fmt::format("{} ticks is too long", total));

  Schedule s;
  s.rate_hz = rate;
  s.names = first.names;
  s.values.resize(static_cast<Eigen::Index>(total), n);
  s.motion_index.reserve(static_cast<std::size_t>(total));
  s.segment.reserve(static_cast<std::size_t>(total));
  s.motion_time_s.reserve(static_cast<std::size_t>(total));
  int k = 0;
  Eigen::RowVectorXd current = resampled.front().values.row(0);
  const auto push = [&](const Eigen::RowVectorXd& row, int motion, Segment segment) {
    s.values.row(k) = row;
    s.motion_index.push_back(motion);
    s.segment.push_back(segment);
    s.motion_time_s.push_back(0.0);  // set below, once the motion's first tick is known
    ++k;
  };
  for (int i = 0; i < lead; ++i) push(current, 0, Segment::kLead);
  for (std::size_t m = 0; m < resampled.size(); ++m) {
    const core::Trajectory& t = resampled[m];
    const int mi = static_cast<int>(m);
    ScheduleEntry entry{motions[m].task, motions[m].id, motions[m].trajectory.source, m == 0 ? 0 : k, 0, 0, 0};
    const Eigen::RowVectorXd start = t.values.row(0);
    for (int i = 0; i < reposition; ++i) {
      const double a = min_jerk(static_cast<double>(i + 1) / reposition);
      push(current + a * (start - current), mi, Segment::kReposition);
    }
    for (int i = 0; i < rest_before; ++i) push(start, mi, Segment::kRestBefore);
    entry.motion_first_tick = k;
    for (int i = 0; i < t.n_samples(); ++i) push(t.values.row(i), mi, Segment::kMotion);
    entry.motion_last_tick = k - 1;
    current = t.values.row(t.n_samples() - 1);
    for (int i = 0; i < rest_after; ++i) push(current, mi, Segment::kRestAfter);
    entry.last_tick = k - 1;
    s.motions.push_back(std::move(entry));
  }
  for (int i = 0; i < tail; ++i) push(current, static_cast<int>(resampled.size()) - 1, Segment::kTail);
  for (int i = 0; i < k; ++i) {
    const ScheduleEntry& e = s.motions[static_cast<std::size_t>(s.motion_index[static_cast<std::size_t>(i)])];
    s.motion_time_s[static_cast<std::size_t>(i)] = static_cast<double>(i - e.motion_first_tick) / rate;
  }
  return s;
}

std::vector<core::Motion> select_motions(std::vector<core::Motion> motions, const std::vector<std::string>& names,
                                         int max_motions) {
  std::vector<core::Motion> out;
  if (names.empty()) {
    out = std::move(motions);
  } else {
    for (const std::string& name : names) {
      bool found = false;
      for (const core::Motion& m : motions) {
        if (name == m.task + "/" + m.id || name == m.id) {
          out.push_back(m);
          found = true;
          if (name == m.task + "/" + m.id) break;
        }
      }
      if (!found) {
        std::string available;
        for (std::size_t i = 0; i < motions.size() && i < 12; ++i) {
          available += (i ? ", " : "") + motions[i].task + "/" + motions[i].id;
        }
        if (motions.size() > 12) available += ", ...";
        throw core::InputError("--motions", "no motion '" + name + "' (task/id or id); available: " + available);
      }
    }
  }
  if (max_motions > 0 && static_cast<int>(out.size()) > max_motions) out.resize(static_cast<std::size_t>(max_motions));
  if (out.empty()) throw core::InputError("--motions", "no motion selected");
  return out;
}

std::vector<std::uint8_t> parse_hex_key(const std::string& option, const std::string& hex) {
  const auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  if (hex.empty() || hex.size() % 2 != 0) {
    throw core::InputError(option, "expected an even number of hex digits (at least one byte)");
  }
  std::vector<std::uint8_t> out(hex.size() / 2);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int hi = nibble(hex[2 * i]), lo = nibble(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) {
      throw core::InputError(option, fmt::format("not a hex digit at character {}", hi < 0 ? 2 * i + 1 : 2 * i + 2));
    }
    out[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return out;
}

int OperatorLog::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  throw std::out_of_range("operator log: no column '" + name + "'");
}

// ---------------------------------------------------------------------------------------------------------------
// the node

namespace {

// one command as it is being sent, handed from the send thread to the log (receive thread) without a lock: a
// sequence lock over atomics (the writer never waits; a reader retries while a write is in progress)
class CommandSlot {
 public:
  struct Snapshot {
    std::int64_t tick = -1;  // -1: nothing written yet
    std::uint64_t sequence = 0;
    std::int64_t stamp_ns = 0;
    int motion = 0;
    Segment segment = Segment::kLead;
    double motion_time_s = 0.0;
    int count = 0;
    std::array<double, net::kMaxCommandValues> values{};
  };

  void write(std::int64_t tick, std::uint64_t sequence, std::int64_t stamp_ns, int motion, Segment segment,
             double motion_time_s, std::span<const double> values) {
    const std::uint64_t v = version_.load(std::memory_order_relaxed);
    version_.store(v + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    tick_.store(tick, std::memory_order_relaxed);
    sequence_.store(sequence, std::memory_order_relaxed);
    stamp_ns_.store(stamp_ns, std::memory_order_relaxed);
    motion_.store(motion, std::memory_order_relaxed);
    segment_.store(static_cast<int>(segment), std::memory_order_relaxed);
    motion_time_s_.store(motion_time_s, std::memory_order_relaxed);
    count_.store(static_cast<int>(values.size()), std::memory_order_relaxed);
    for (std::size_t i = 0; i < values.size(); ++i) values_[i].store(values[i], std::memory_order_relaxed);
    version_.store(v + 2, std::memory_order_release);
  }

  // [out] s: the newest complete write
  void read(Snapshot& s) const {
    for (;;) {
      const std::uint64_t v1 = version_.load(std::memory_order_acquire);
      if (v1 & 1u) {
        std::this_thread::yield();
        continue;
      }
      s.tick = tick_.load(std::memory_order_relaxed);
      s.sequence = sequence_.load(std::memory_order_relaxed);
      s.stamp_ns = stamp_ns_.load(std::memory_order_relaxed);
      s.motion = motion_.load(std::memory_order_relaxed);
      s.segment = static_cast<Segment>(segment_.load(std::memory_order_relaxed));
      s.motion_time_s = motion_time_s_.load(std::memory_order_relaxed);
      s.count = std::clamp(count_.load(std::memory_order_relaxed), 0, net::kMaxCommandValues);
      for (int i = 0; i < s.count; ++i) s.values[static_cast<std::size_t>(i)] = values_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (version_.load(std::memory_order_relaxed) == v1) return;
    }
  }

 private:
  std::atomic<std::uint64_t> version_{0};
  std::atomic<std::int64_t> tick_{-1};
  std::atomic<std::uint64_t> sequence_{0};
  std::atomic<std::int64_t> stamp_ns_{0};
  std::atomic<int> motion_{0};
  std::atomic<int> segment_{0};
  std::atomic<double> motion_time_s_{0.0};
  std::atomic<int> count_{0};
  std::array<std::atomic<double>, net::kMaxCommandValues> values_{};
};

nlohmann::json running_summary(const net::RunningStats& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"std", s.std()}, {"min", s.min}, {"max", s.max}};
}

retarget::BodyPose to_body_pose(const mocap::BodyFrame& frame) {
  retarget::BodyPose pose;
  pose.position_m = frame.segment_position_m;
  pose.orientation_wxyz = frame.segment_orientation_wxyz;
  return pose;
}

constexpr int kRobotStages = 4;
using core::kNaN;  // kMetaCompensatorStart .. kMetaPhysicsEnd

}  // namespace

struct OperatorNode::Impl {
  OperatorConfig config;
  Schedule schedule;
  VideoSink* video = nullptr;
  double newest_frame_id = -1.0;  // the newest camera frame id seen in a state (receive thread)
  net::SteadyClock clock;
  net::UdpSocket socket;
  std::optional<net::HmacKey> send_key, recv_key;
  int n_signals = 0;
  StateLayout layout;
  std::int64_t period_ns = 10'000'000;
  std::int64_t start_ns = 0;

  const std::atomic<bool>* stop = nullptr;
  std::atomic<bool> sending_done{false};
  std::atomic<bool> receive_stop{false};
  std::atomic<bool> abort_send{false};
  bool stopped = false;  // the caller's stop flag ended the run before the schedule did
  std::exception_ptr send_error, receive_error, mvn_error;
  std::mutex error_mutex;

  // send thread (read by others only through atomics, or after join)
  CommandSlot current;
  std::uint64_t keyframe_request_sequence = 0;
  std::atomic<std::uint64_t> commands_sent{0};
  std::atomic<std::uint64_t> missed_periods{0};
  std::atomic<std::int64_t> current_tick{-1};
  std::uint64_t send_errors = 0;
  std::uint64_t waiting_ticks = 0;  // live: ticks before the first frame
  net::RunningStats capture_to_send_s;
  net::Command command;
  std::array<std::uint8_t, net::kMaxCommandBytes> command_bytes{};

  // mvn thread (live input)
  CommandSlot live;
  std::atomic<std::uint64_t> live_frames{0};
  std::atomic<std::int64_t> first_frame_ns{-1};
  std::uint64_t live_invalid_frames = 0;
  mocap::ReceiverCounts mvn_counts;
  net::Endpoint mvn_endpoint;
  std::optional<net::UdpSocket> mvn_socket;

  // receive thread
  net::ClockSyncClient sync;
  net::JitterBuffer jitter;
  net::ReplayWindow state_window;
  net::RobotState state;
  std::array<std::uint8_t, sizeof(net::RobotState)> state_bytes{};
  std::vector<std::uint8_t> datagram;
  std::array<std::uint64_t, net::kPacketStatusCount> state_status{};
  std::uint64_t states_received = 0, bad_layout = 0, before_sync = 0, truncated = 0;
  std::atomic<std::uint64_t> states_decoded{0}, states_played{0};
  std::atomic<double> transit_mean_s{0.0}, round_trip_s{0.0};
  std::uint64_t rtp_datagrams = 0, rtp_bytes = 0, unknown = 0, unexpected = 0;
  std::uint64_t sync_answered = 0, sync_answer_rejected = 0, sync_responses = 0, sync_response_rejected = 0;
  std::uint64_t relay_send_errors = 0;
  std::uint64_t sync_requests_sent = 0, link_reports_sent = 0, link_report_sequence = 0;
  net::LinkReport last_report;
  CommandSlot::Snapshot snapshot;
  OperatorLog log;
  LatencySeries transit, hold, playout_late, round_trip, forward_transit, robot_command_to_state;
  std::array<LatencySeries, kRobotStages> robot_stage;
  LatencySeries robot_tick_late;

  static std::optional<net::HmacKey> make_key(const std::vector<std::uint8_t>& key) {
    if (key.empty()) return std::nullopt;
    return std::optional<net::HmacKey>(std::in_place, std::span<const std::uint8_t>(key));
  }

  static net::JitterBufferConfig jitter_config(const OperatorConfig& c) {
    net::JitterBufferConfig j;
    j.length_s = c.jitter_buffer_s;
    j.base_delay_s = c.backward_delay_s;
    j.capacity = std::max(512, static_cast<int>(std::ceil(4.0 * c.rate_hz * (c.backward_delay_s + c.jitter_buffer_s))));
    j.max_payload_bytes = sizeof(net::RobotState);
    return j;
  }

  Impl(const OperatorConfig& c, Schedule s, VideoSink* v)
      : config(c),
        schedule(std::move(s)),
        video(v),
        socket(c.listen),
        send_key(make_key(c.key)),
        recv_key(make_key(c.key)),
        sync(clock, recv_key ? &*recv_key : nullptr),
        jitter(jitter_config(c)),
        datagram(net::kMaxUdpPayloadBytes + 1) {
    if (!std::isfinite(config.rate_hz) || config.rate_hz <= 0.0) {
      throw core::InputError("--rate-hz", "must be finite and > 0");
    }
    period_ns = std::llround(1e9 / config.rate_hz);
    if (config.live) {
      n_signals = static_cast<int>(retarget::reference_signal_names().size());
      schedule = Schedule{};
      schedule.rate_hz = config.rate_hz;
      schedule.names = retarget::reference_signal_names();
      schedule.motions.push_back({"live", "mvn", config.live->listen.to_string(), 0, 0, 0, 0});
      mvn_socket.emplace(config.live->listen);
      mvn_endpoint = mvn_socket->local_endpoint();
    } else {
      if (schedule.n_ticks() < 1) throw core::InputError("schedule", "empty schedule");
      if (std::abs(schedule.rate_hz - config.rate_hz) > 1e-9) {
        throw core::InputError("schedule", "built for another rate than the node's");
      }
      n_signals = schedule.n_signals();
    }
    if (n_signals < 1 || n_signals > net::kMaxCommandValues) {
      throw core::InputError("schedule", fmt::format("{} signals (1..{})", n_signals, net::kMaxCommandValues));
    }
    layout.n_signals = n_signals;
    if (layout.count() > net::kMaxStateValues) {
      throw core::InputError("schedule", fmt::format("{} signals: the state packet would need {} values (max {})",
                                                     n_signals, layout.count(), net::kMaxStateValues));
    }
    command.count = n_signals;
    // log columns
    std::vector<std::string>& cols = log.columns;
    cols = {"t_s", "motion", "segment", "motion_t_s"};
    for (const char* prefix : {"op_", "seen_", "ref_", "del_"})
      for (const std::string& name : schedule.names) cols.push_back(prefix + name);
    for (int m = 0; m < kMetaCount; ++m) cols.emplace_back(meta_name(m));
    for (const char* name : {"state_sequence", "command_sequence", "command_stamp_s", "robot_stamp_s",
                             "stamp_mapped_s", "arrival_s", "playout_s"})
      cols.emplace_back(name);
    log.values.reserve(cols.size() * 4096);
  }

  // the parts of OperatorNode::summary()
  nlohmann::json states_json() const;
  nlohmann::json link_json() const;
  nlohmann::json latency_json() const;
  nlohmann::json schedule_json() const;
  nlohmann::json live_json() const;
  double since_start_s(std::int64_t t_ns) const { return static_cast<double>(t_ns - start_ns) * 1e-9; }
  bool stopping() const { return stop->load() || receive_stop.load(); }
  // the send thread stops on the caller's flag, or when another thread failed
  bool send_stopping() const { return stop->load() || abort_send.load(); }

  void keep_error(std::exception_ptr& slot) {
    std::lock_guard<std::mutex> lock(error_mutex);
    slot = std::current_exception();
  }

  // -- send thread --------------------------------------------------------------------------------------------

  // sends row as the command of tick; capture_ns: when its values were captured (-1: not a new capture)
  void send_row(std::int64_t tick, std::span<const double> row, int motion, Segment segment, double motion_time_s,
                std::int64_t capture_ns) {
    const std::int64_t now = clock.now_ns();
    command.sequence += 1;
    command.operator_stamp_ns = now;
    std::copy(row.begin(), row.end(), command.reference.begin());
    current.write(tick, command.sequence, now, motion, segment, motion_time_s, row);
    current_tick.store(tick);
    const std::size_t n = net::encode_command(command, send_key ? &*send_key : nullptr, command_bytes);
    try {
      socket.send_to(std::span<const std::uint8_t>(command_bytes.data(), n), config.relay);
    } catch (const std::system_error&) {
      ++send_errors;
    }
    commands_sent.fetch_add(1);
    if (capture_ns >= 0) capture_to_send_s.add(static_cast<double>(clock.now_ns() - capture_ns) * 1e-9);
  }

  // sleeps until tick k is due; returns the tick to run (k, or later when periods were missed), or -1 to stop
  std::int64_t wait_for_tick(std::int64_t k) {
    const std::int64_t deadline = start_ns + k * period_ns;
    while (clock.now_ns() < deadline) {
      if (send_stopping()) return -1;
      core::sleep_until_monotonic_ns(deadline);  // a signal cuts it short: check the stop flag, sleep again
    }
    if (send_stopping()) return -1;
    const std::int64_t late = clock.now_ns() - deadline;
    if (late >= period_ns) {
      const std::int64_t missed = late / period_ns;
      missed_periods.fetch_add(static_cast<std::uint64_t>(missed));
      k += missed;
    }
    return k;
  }

  void send_schedule() {
    const std::int64_t n = schedule.n_ticks();
    for (std::int64_t k = 0;;) {
      k = wait_for_tick(k);
      if (k < 0 || k >= n) break;
      const std::size_t i = static_cast<std::size_t>(k);
      const std::int64_t capture = clock.now_ns();
      send_row(k, std::span<const double>(schedule.values.row(k).data(), static_cast<std::size_t>(n_signals)),
               schedule.motion_index[i], schedule.segment[i], schedule.motion_time_s[i], capture);
      ++k;
    }
  }

  void send_live() {
    CommandSlot::Snapshot frame;
    const LiveMvnConfig& lc = *config.live;
    const std::int64_t tail_ticks = std::llround(config.tail_s * config.rate_hz);
    std::int64_t tail_end = -1, last_frame = -1;
    for (std::int64_t k = 0;;) {
      k = wait_for_tick(k);
      if (k < 0 || (tail_end >= 0 && k >= tail_end)) break;
      const std::int64_t now = clock.now_ns();
      live.read(frame);
      if (frame.tick < 0) {  // no frame yet: nothing to command
        ++waiting_ticks;
        ++k;
        continue;
      }
      const std::int64_t first = first_frame_ns.load();
      const bool ended = (lc.duration_s > 0.0 && static_cast<double>(now - first) * 1e-9 >= lc.duration_s) ||
                         static_cast<double>(now - frame.stamp_ns) * 1e-9 >= lc.timeout_s;
      if (ended && tail_end < 0) tail_end = k + tail_ticks;
      // capture -> send counts a frame's first send only (a held frame is not a new capture)
      send_row(k, std::span<const double>(frame.values.data(), static_cast<std::size_t>(n_signals)), 0,
               tail_end >= 0 ? Segment::kTail : Segment::kLive, static_cast<double>(now - first) * 1e-9,
               frame.tick != last_frame ? frame.stamp_ns : -1);
      last_frame = frame.tick;
      ++k;
    }
  }

  void send_main() {
    try {
      if (config.live) {
        send_live();
      } else {
        send_schedule();
      }
    } catch (...) {
      keep_error(send_error);
    }
    sending_done.store(true);
  }

  // -- mvn thread ---------------------------------------------------------------------------------------------

  void mvn_main() {
    try {
      mocap::ReceiverConfig rc;
      mocap::MvnReceiver receiver(rc);
      retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
      retarget::RetargetState rs = retarget::make_retarget_state();
      std::vector<std::uint8_t> buffer(mocap::kMaxDatagramBytes + 1);
      mocap::BodyFrame frame;
      std::array<double, net::kMaxCommandValues> row{};
      std::int64_t frames = 0;
      while (!stopping() && !sending_done.load()) {
        const net::Received r = mvn_socket->receive(buffer, std::chrono::milliseconds(50));
        if (!r.ok()) continue;
        const std::int64_t arrival = clock.now_ns();
        const mocap::PushResult result = receiver.push(std::span<const std::uint8_t>(buffer.data(), r.size_bytes),
                                                       static_cast<double>(arrival) * 1e-9, frame);
        if (!result.frame_ready) continue;
        if (mocap::check_frame(frame) != mocap::FrameStatus::kOk) {
          ++live_invalid_frames;
          continue;
        }
        const retarget::RobotReference ref = retarget::retarget_step(model, rs, to_body_pose(frame));
        const std::span<double> values(row.data(), static_cast<std::size_t>(n_signals));
        retarget::write_reference(ref, values);
        if (first_frame_ns.load() < 0) first_frame_ns.store(arrival);
        live.write(frames++, frame.sample_counter, arrival, 0, Segment::kLive, 0.0, values);
        live_frames.fetch_add(1);
      }
      mvn_counts = receiver.counts();
    } catch (...) {
      keep_error(mvn_error);
    }
  }

  // -- receive thread -----------------------------------------------------------------------------------------

  void send_to_relay(std::span<const std::uint8_t> bytes) {
    try {
      socket.send_to(bytes, config.relay);
    } catch (const std::system_error&) {
      ++relay_send_errors;
    }
  }

  void on_state(std::span<const std::uint8_t> bytes, std::int64_t arrival) {
    ++states_received;
    const net::PacketStatus status = net::decode_state(bytes, recv_key ? &*recv_key : nullptr, &state_window, state);
    if (status != net::PacketStatus::kOk) {
      ++state_status[static_cast<std::size_t>(status)];
      return;
    }
    if (state.count != layout.count()) {
      ++bad_layout;
      return;
    }
    states_decoded.fetch_add(1);
    if (sync.estimator().size() < config.sync_min_samples) {
      ++before_sync;
      return;
    }
    const double frame_id = state.state[static_cast<std::size_t>(layout.meta() + kMetaFrameId)];
    // (a frame id is an integer below 2^53 as a double: anything else, NaN included, is not a frame id)
    if (video != nullptr && frame_id > newest_frame_id && frame_id < 9.0e15) {
      newest_frame_id = frame_id;
      video->on_frame_captured(static_cast<std::uint64_t>(frame_id), sync.mapping().to_local(state.robot_stamp_ns));
    }
    std::memcpy(state_bytes.data(), &state, sizeof(net::RobotState));
    jitter.push(state.sequence, state.robot_stamp_ns, arrival, sync.mapping(), state_bytes);
    transit_mean_s.store(jitter.stats().transit_s.mean);
  }

  void on_played(const net::PlayedFrame& frame, std::int64_t now) {
    net::RobotState s;
    std::memcpy(&s, frame.payload.data(), sizeof(net::RobotState));
    current.read(snapshot);
    const std::int64_t mapped = frame.playout_ns - jitter.delay_ns();
    std::vector<double>& v = log.values;
    v.push_back(since_start_s(now));
    v.push_back(snapshot.motion);
    v.push_back(static_cast<double>(static_cast<int>(snapshot.segment)));
    v.push_back(snapshot.motion_time_s);
    const bool have_command = snapshot.tick >= 0;
    for (int i = 0; i < n_signals; ++i) v.push_back(have_command ? snapshot.values[static_cast<std::size_t>(i)] : kNaN);
    for (int block : {layout.actual(), layout.reference(), layout.delayed()})
      for (int i = 0; i < n_signals; ++i) v.push_back(s.state[static_cast<std::size_t>(block + i)]);
    for (int m = 0; m < kMetaCount; ++m) v.push_back(s.state[static_cast<std::size_t>(layout.meta() + m)]);
    v.push_back(static_cast<double>(s.sequence));
    v.push_back(static_cast<double>(s.command_sequence));
    v.push_back(s.command_sequence > 0 ? since_start_s(s.command_stamp_ns) : kNaN);
    v.push_back(static_cast<double>(s.robot_stamp_ns) * 1e-9);
    v.push_back(since_start_s(mapped));
    v.push_back(since_start_s(frame.arrival_ns));
    v.push_back(since_start_s(frame.playout_ns));
    // latencies
    transit.add(static_cast<double>(frame.arrival_ns - mapped) * 1e-9);
    hold.add(static_cast<double>(frame.playout_ns - frame.arrival_ns) * 1e-9);
    playout_late.add(static_cast<double>(now - frame.playout_ns) * 1e-9);
    if (s.command_sequence > 0) {
      const double rt = static_cast<double>(now - s.command_stamp_ns) * 1e-9;
      round_trip.add(rt);
      round_trip_s.store(rt);
      forward_transit.add(static_cast<double>(sync.mapping().to_local(s.command_receive_ns) - s.command_stamp_ns) *
                          1e-9);
      robot_command_to_state.add(static_cast<double>(s.robot_stamp_ns - s.command_receive_ns) * 1e-9);
    }
    for (int k = 0; k < kRobotStages; ++k)
      robot_stage[static_cast<std::size_t>(k)].add(s.state[static_cast<std::size_t>(layout.meta() + kMetaCompensatorStart + k)]);
    robot_tick_late.add(s.state[static_cast<std::size_t>(layout.meta() + kMetaTickLate)]);
    states_played.fetch_add(1);
  }

  void on_datagram(std::span<const std::uint8_t> bytes, const net::Endpoint& from, std::int64_t arrival) {
    switch (classify(bytes)) {
      case DatagramKind::kState:
        on_state(bytes, arrival);
        break;
      case DatagramKind::kRtp:
        ++rtp_datagrams;
        rtp_bytes += bytes.size();
        if (video) video->on_rtp(bytes, arrival);
        break;
      case DatagramKind::kSyncRequest: {
        std::array<std::uint8_t, net::kMaxSyncBytes> out{};
        const std::size_t n =
            net::answer_sync_request(bytes, arrival, clock, recv_key ? &*recv_key : nullptr, out);
        if (n > 0) {
          try {
            socket.send_to(std::span<const std::uint8_t>(out.data(), n), from);
            ++sync_answered;
          } catch (const std::system_error&) {
            ++sync_answer_rejected;
          }
        } else {
          ++sync_answer_rejected;
        }
        break;
      }
      case DatagramKind::kSyncResponse:
        if (sync.on_response(bytes, arrival) == net::PacketStatus::kOk) {
          ++sync_responses;
        } else {
          ++sync_response_rejected;
        }
        break;
      case DatagramKind::kCommand:
      case DatagramKind::kLinkReport:
      case DatagramKind::kKeyframeRequest:
        ++unexpected;  // an operator never receives these
        break;
      case DatagramKind::kUnknown:
        ++unknown;
        break;
    }
  }

  void receive_main() {
    try {
      std::array<std::uint8_t, net::kMaxLinkReportBytes> report_bytes{};
      std::array<std::uint8_t, net::kMaxSyncBytes> sync_bytes{};
      const std::int64_t fast_sync_ns = 50'000'000;
      const std::int64_t slow_sync_ns = std::llround(1e9 / std::max(0.1, config.sync_rate_hz));
      const std::int64_t report_ns = std::llround(1e9 * std::max(0.01, config.link_report_period_s));
      std::int64_t next_sync = clock.now_ns();
      std::int64_t next_report = start_ns + report_ns;
      net::PlayedFrame frame;
      while (!stopping()) {
        std::int64_t now = clock.now_ns();
        if (now >= next_sync) {
          const std::size_t n = sync.make_request(sync_bytes);
          send_to_relay(std::span<const std::uint8_t>(sync_bytes.data(), n));
          ++sync_requests_sent;
          next_sync = now + (sync.estimator().size() < 8 ? fast_sync_ns : slow_sync_ns);
        }
        if (now >= next_report) {
          net::LinkReport report = net::make_link_report(jitter);
          report.sequence = ++link_report_sequence;
          report.operator_stamp_ns = now;
          const std::size_t n = net::encode_link_report(report, recv_key ? &*recv_key : nullptr, report_bytes);
          if (n > 0) {
            send_to_relay(std::span<const std::uint8_t>(report_bytes.data(), n));
            ++link_reports_sent;
            last_report = report;
          }
          next_report += report_ns;
          if (next_report <= now) next_report = now + report_ns;
        }
        if (video && video->take_keyframe_request()) {
          std::array<std::uint8_t, kMaxKeyframeRequestBytes> key_bytes{};
          const std::size_t n = encode_keyframe_request(++keyframe_request_sequence, recv_key ? &*recv_key : nullptr, key_bytes);
          if (n > 0) send_to_relay(std::span<const std::uint8_t>(key_bytes.data(), n));
        }
        while (jitter.pop_due(now, frame)) on_played(frame, now);
        // wait for a datagram or the next due time, whichever comes first (at most 50 ms: the stop flag)
        std::int64_t wake = std::min({next_sync, next_report, now + 50'000'000});
        const std::int64_t due = jitter.next_due_ns();
        if (due >= 0) wake = std::min(wake, due);
        const std::int64_t wait = std::max<std::int64_t>(0, wake - now);
        pollfd pfd{socket.native_handle(), POLLIN, 0};
        timespec ts{static_cast<time_t>(wait / 1'000'000'000), static_cast<long>(wait % 1'000'000'000)};
        const int ready = ppoll(&pfd, 1, &ts, nullptr);
        if (ready < 0 && errno != EINTR) throw std::system_error(errno, std::generic_category(), "operator: ppoll");
        if (ready <= 0) continue;
        for (int drained = 0; drained < 256; ++drained) {
          const net::Received r = socket.try_receive(datagram);
          if (!r.ok()) break;
          now = clock.now_ns();
          if (r.truncated()) {
            ++truncated;
            continue;
          }
          on_datagram(std::span<const std::uint8_t>(datagram.data(), r.size_bytes), r.from, now);
          while (jitter.pop_due(now, frame)) on_played(frame, now);
        }
      }
    } catch (...) {
      keep_error(receive_error);
    }
  }

  void print_progress() const {
    const std::int64_t tick = current_tick.load();
    std::string where = "waiting";
    if (tick >= 0 && !config.live && tick < schedule.n_ticks()) {
      const std::size_t i = static_cast<std::size_t>(tick);
      const int m = schedule.motion_index[i];
      const ScheduleEntry& e = schedule.motions[static_cast<std::size_t>(m)];
      where = fmt::format("motion {}/{} {}/{} {}", m + 1, schedule.motions.size(), e.task, e.id,
                          to_string(schedule.segment[i]));
    } else if (tick >= 0) {
      where = fmt::format("live, {} frames", live_frames.load());
    }
    std::fprintf(stderr,
                 "operator: %6.1f s  %s  sent %llu (missed %llu)  states %llu played %llu  tau_b,D+d %.3f s  "
                 "transit %.3f s  round trip %.3f s\n",
                 since_start_s(clock.now_ns()), where.c_str(),
                 static_cast<unsigned long long>(commands_sent.load()),
                 static_cast<unsigned long long>(missed_periods.load()),
                 static_cast<unsigned long long>(states_decoded.load()),
                 static_cast<unsigned long long>(states_played.load()), static_cast<double>(jitter.delay_ns()) * 1e-9,
                 transit_mean_s.load(), round_trip_s.load());
  }
};

OperatorNode::OperatorNode(const OperatorConfig& config, Schedule schedule, VideoSink* video)
    : impl_(std::make_unique<Impl>(config, std::move(schedule), video)) {}

OperatorNode::~OperatorNode() = default;

const net::Endpoint& OperatorNode::local_endpoint() const { return impl_->socket.local_endpoint(); }
const net::Endpoint& OperatorNode::mvn_endpoint() const { return impl_->mvn_endpoint; }
std::int64_t OperatorNode::start_ns() const { return impl_->start_ns; }
const Schedule& OperatorNode::schedule() const { return impl_->schedule; }
const OperatorLog& OperatorNode::log() const { return impl_->log; }

int OperatorNode::current_command(std::span<double> out) const {
  CommandSlot::Snapshot snap;
  impl_->current.read(snap);
  if (snap.tick < 0) return 0;
  const int n = std::min<int>(snap.count, static_cast<int>(out.size()));
  for (int i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = snap.values[static_cast<std::size_t>(i)];
  return n;
}

void OperatorNode::run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  m.stop = &stop;
  m.start_ns = m.clock.now_ns() + 20'000'000;  // the threads are up before tick 0
  std::thread receiver([&m] { m.receive_main(); });
  std::thread mvn;
  if (m.config.live) mvn = std::thread([&m] { m.mvn_main(); });
  std::thread sender([&m] { m.send_main(); });
  std::int64_t next_progress = m.start_ns + 1'000'000'000;
  while (!m.sending_done.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (m.config.progress && m.clock.now_ns() >= next_progress) {
      next_progress += 1'000'000'000;
      m.print_progress();
    }
    std::lock_guard<std::mutex> lock(m.error_mutex);
    if (m.receive_error || m.mvn_error) {
      m.abort_send.store(true);
      break;
    }
  }
  m.stopped = stop.load();
  m.receive_stop.store(true);
  sender.join();
  if (mvn.joinable()) mvn.join();
  receiver.join();
  for (const std::exception_ptr& e : {m.send_error, m.receive_error, m.mvn_error})
    if (e) std::rethrow_exception(e);
}

// the summary's state counts
nlohmann::json OperatorNode::Impl::states_json() const {
  nlohmann::json out;
  nlohmann::json rejected = nlohmann::json::object();
  std::uint64_t rejected_total = bad_layout;
  for (std::size_t s = 1; s < net::kPacketStatusCount; ++s) {
    rejected[net::to_string(static_cast<net::PacketStatus>(s))] = state_status[s];
    rejected_total += state_status[s];
  }
  rejected["bad_layout"] = bad_layout;
  out["states"] = {{"received", states_received},
                   {"decoded", states_decoded.load()},
                   {"rejected", rejected},
                   {"rejected_total", rejected_total},
                   {"before_sync", before_sync},
                   {"played", states_played.load()},
                   {"layout_values", layout.count()}};
  return out;
}

// the summary's jitter buffer and clock sync
nlohmann::json OperatorNode::Impl::link_json() const {
  nlohmann::json out;
  const net::JitterBufferStats& js = jitter.stats();
  out["jitter_buffer"] = {{"length_s", config.jitter_buffer_s},
                          {"base_delay_s", config.backward_delay_s},
                          {"playout_delay_s", static_cast<double>(jitter.delay_ns()) * 1e-9},
                          {"pushed", js.pushed},
                          {"played", js.played},
                          {"late", js.late},
                          {"duplicates", js.duplicates},
                          {"overflow", js.overflow},
                          {"oversized", js.oversized},
                          {"max_occupancy", js.max_occupancy},
                          {"added_latency_mean_s", js.added_s.mean},
                          {"added_latency_std_s", js.added_s.std()},
                          {"added_trend", js.added_trend()},
                          {"transit_mean_s", js.transit_s.mean},
                          {"transit_std_s", js.transit_s.std()}};
  const net::ClockMapping& cm = sync.mapping();
  out["clock_sync"] = {{"valid", cm.valid},
                       {"samples", sync.estimator().size()},
                       {"offset_s", cm.offset_ns * 1e-9},
                       {"drift_ppm", cm.drift * 1e6},
                       {"rtt_min_s", static_cast<double>(sync.estimator().min_delay_ns()) * 1e-9},
                       {"rtt_last_s", static_cast<double>(sync.estimator().last_delay_ns()) * 1e-9},
                       {"residual_rms_s", sync.estimator().residual_rms_ns() * 1e-9},
                       {"rejected", sync.rejected()}};
  return out;
}

// the summary's per-stage latencies
nlohmann::json OperatorNode::Impl::latency_json() const {
  nlohmann::json lat;
  lat["capture_to_send"] = running_summary(capture_to_send_s);
  lat["forward_transit"] = forward_transit.to_json();
  lat["robot_command_receive_to_state"] = robot_command_to_state.to_json();
  const char* stages[kRobotStages] = {"robot_compensator_start_rel_state", "robot_compensator_end_rel_state",
                                      "robot_controller_end_rel_state", "robot_physics_end_rel_state"};
  for (int k = 0; k < kRobotStages; ++k) lat[stages[k]] = robot_stage[static_cast<std::size_t>(k)].to_json();
  lat["robot_tick_late"] = robot_tick_late.to_json();
  lat["state_transit"] = transit.to_json();
  lat["jitter_buffer_hold"] = hold.to_json();
  lat["playout_late"] = playout_late.to_json();
  lat["round_trip_command_to_playout"] = round_trip.to_json();
  return lat;
}

// the summary's schedule
nlohmann::json OperatorNode::Impl::schedule_json() const {
  nlohmann::json out;
  nlohmann::json motions = nlohmann::json::array();
  const double dt = 1.0 / config.rate_hz;
  for (std::size_t i = 0; i < schedule.motions.size(); ++i) {
    const ScheduleEntry& e = schedule.motions[i];
    nlohmann::json mj = {{"index", i}, {"task", e.task}, {"id", e.id}, {"source", e.source}};
    if (!config.live) {
      mj["start_s"] = e.first_tick * dt;
      mj["motion_start_s"] = e.motion_first_tick * dt;
      mj["motion_end_s"] = e.motion_last_tick * dt;
      mj["end_s"] = (e.last_tick + 1) * dt;
    }
    motions.push_back(mj);
  }
  out["schedule"] = {{"motions", motions}, {"ticks", schedule.n_ticks()}, {"duration_s", schedule.n_ticks() * dt}};
  return out;
}

// the summary's live MVN input: header layouts of the accepted datagrams, items skipped and datagrams rejected
nlohmann::json OperatorNode::Impl::live_json() const {
  nlohmann::json out = {{"listen", mvn_endpoint.to_string()},
                         {"frames", live_frames.load()},
                         {"invalid_frames", live_invalid_frames},
                         {"datagrams", mvn_counts.datagrams},
                         {"datagrams_rejected", mvn_counts.rejected_total()},
                         {"frames_dropped", mvn_counts.frames_dropped},
                         {"parts_after_frame", mvn_counts.parts_after_frame}};
  // what the MVN receiver saw: header layouts of the accepted datagrams, items skipped and datagrams rejected
  // by reason (nonzero reasons only)
  nlohmann::json layouts = nlohmann::json::object(), skipped = nlohmann::json::object(),
                 mvn_rejected = nlohmann::json::object();
  for (std::size_t l = 0; l < mocap::kHeaderLayoutCount; ++l) {
    layouts[mocap::to_string(static_cast<mocap::HeaderLayout>(l))] = mvn_counts.accepted_by_layout[l];
  }
  for (std::size_t r = 0; r < mocap::kSkippedItemCount; ++r) {
    if (mvn_counts.items_skipped[r] > 0) {
      skipped[mocap::to_string(static_cast<mocap::SkippedItem>(r))] = mvn_counts.items_skipped[r];
    }
  }
  for (std::size_t r = 1; r < mocap::kDatagramStatusCount; ++r) {
    if (mvn_counts.rejected[r] > 0) {
      mvn_rejected[mocap::to_string(static_cast<mocap::DatagramStatus>(r))] = mvn_counts.rejected[r];
    }
  }
  out["accepted_by_header_layout"] = layouts;
  out["items_skipped"] = skipped;
  out["rejected_by_reason"] = mvn_rejected;
  if (first_frame_ns.load() >= 0) out["first_frame_s"] = since_start_s(first_frame_ns.load());
  return out;
}

nlohmann::json OperatorNode::summary() const {
  const Impl& m = *impl_;
  nlohmann::json j;
  j["commands"] = {{"sent", m.commands_sent.load()},
                   {"missed_periods", m.missed_periods.load()},
                   {"send_errors", m.send_errors},
                   {"link_send_errors", m.relay_send_errors},
                   {"rate_hz", m.config.rate_hz},
                   {"signals", m.schedule.names}};
  if (m.config.live) j["commands"]["waiting_for_first_frame_ticks"] = m.waiting_ticks;
  j.update(m.states_json());
  j["datagrams"] = {{"truncated", m.truncated},
                    {"unknown", m.unknown},
                    {"unexpected_kind", m.unexpected},
                    {"sync_requests_answered", m.sync_answered},
                    {"sync_requests_rejected", m.sync_answer_rejected},
                    {"sync_requests_sent", m.sync_requests_sent},
                    {"sync_responses_accepted", m.sync_responses},
                    {"sync_responses_rejected", m.sync_response_rejected}};
  j.update(m.link_json());
  j["link_reports"] = {{"sent", m.link_reports_sent}, {"last_playout_delay_s", m.last_report.tau_b_s()}};
  j["video"] = {{"rtp_datagrams", m.rtp_datagrams}, {"rtp_bytes", m.rtp_bytes}, {"decoder", m.video != nullptr}};
  j["latency_s"] = m.latency_json();
  j.update(m.schedule_json());
  if (m.config.live) j["live"] = m.live_json();
  j["log_rows"] = m.log.n_rows();
  j["stopped_early"] = m.stopped;
  j["listen"] = m.socket.local_endpoint().to_string();
  j["relay"] = m.config.relay.to_string();
  j["hmac"] = m.send_key.has_value();
  return j;
}

void OperatorNode::write_outputs(const std::filesystem::path& dir) const {
  const OperatorLog& log = impl_->log;
  fmt::memory_buffer csv;
  for (int c = 0; c < log.n_columns(); ++c) fmt::format_to(std::back_inserter(csv), "{}{}", c ? "," : "", log.columns[static_cast<std::size_t>(c)]);
  csv.push_back('\n');
  const int segment_column = 2;
  for (int r = 0; r < log.n_rows(); ++r) {
    for (int c = 0; c < log.n_columns(); ++c) {
      if (c) csv.push_back(',');
      const double v = log.at(r, c);
      if (c == segment_column) {
        fmt::format_to(std::back_inserter(csv), "{}", to_string(static_cast<Segment>(static_cast<int>(v))));
      } else {
        fmt::format_to(std::back_inserter(csv), "{}", v);
      }
    }
    csv.push_back('\n');
  }
  core::write_file_atomic(dir / "operator_log.csv", fmt::to_string(csv));
  core::write_file_atomic(dir / "operator_summary.json", summary().dump(2) + "\n");
}

}  // namespace prescient::runtime
