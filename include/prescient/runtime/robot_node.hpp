// runtime/robot_node.hpp: the robot process — receiver -> compensator -> safety -> whole-body controller -> MuJoCo,
// at 100 Hz with a deadline monitor, streaming the robot's state (and, through a frame sink, its cameras) back.
//
//   net thread      : socket -> classify -> commands (HMAC, replay window) -> mailbox; link reports -> tau_b;
//                     clock-sync requests answered, own sync client toward the operator (operator -> robot clock)
//   predictor thread: every 10 ms, the mailbox's commands (stamps mapped to the robot clock) -> Compensator::step ->
//                     the published output (reference and its future buffer, S26)
//   control thread  : every 10 ms on an absolute schedule: the published reference (or, when the predictor is late,
//                     the matching sample of its future buffer) -> wbc::tick (balance signals from the delayed
//                     command, SafetySupervisor, controller, 10 x 1 ms physics, probe, fall reset) -> state packet;
//                     deadline = the tick's work ends before the next tick; its record -> the log thread's queue
//   log thread      : the tick records (core::SpscQueue, no lock, a full queue drops and counts) -> robot_log.csv
//   render thread   : at frame_rate_hz of simulated time, a snapshot of the plant -> both cameras side by side ->
//                     the frame id painted -> VP8/RTP (video module) -> the peer, off the control thread
// The compensator runs off the control thread because a recognition attempt costs milliseconds (docs/speed.md): the
// control tick never waits for it, and a late predictor is covered by its own future buffer.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "prescient/compensate/compensator.hpp"
#include "prescient/net/jitter_buffer.hpp"
#include "prescient/net/udp_socket.hpp"
#include "prescient/promp/task_library.hpp"
#include "prescient/runtime/latency_series.hpp"
#include "prescient/runtime/protocol.hpp"
#include "prescient/sim/camera.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/safety.hpp"
#include "prescient/wbc/tick.hpp"

namespace prescient::runtime {

// what happens to every rendered frame: (composite of the head and external cameras, its id, its robot-clock
// stamp, a function that sends one datagram to the operator side). Called on the render thread.
using FrameSink = std::function<void(const sim::RgbImage& frame, std::uint64_t frame_id, std::int64_t stamp_ns,
                                     const std::function<void(std::span<const std::uint8_t>)>& send)>;

struct RobotNodeConfig {
  net::Endpoint listen{net::kLoopbackAddress, kRobotPort};
  net::Endpoint peer{net::kLoopbackAddress, kRelayRobotPort};  // where state, video and sync requests go
  std::string key_file;               // pre-shared HMAC key: packets without a valid tag are dropped (empty: none)
  bool compensate = true;             // false: the robot executes the newest received command (the baseline)
  wbc::TickConfig tick;               // the robot's tick: anticipate_balance (the balance signals from the
                                      // prediction too; false: from the delayed command, wbc::robot_layout says
                                      // why) and the safety supervisor's engage / hold / return ramps
  compensate::CompensatorConfig compensator;  // its backward delay is the default until a link report arrives
  wbc::ControllerConfig controller;   // the whole-body controller's weights, caps and QP time budget
  std::string model_path;             // MJCF; empty: sim::default_model_path()
  double duration_s = 0.0;            // stop after this long (0: when stop is set)
  double sync_period_s = 0.2;         // clock-sync requests toward the operator
  bool render = true;                 // render the cameras at frame_rate_hz (simulated time)
  double frame_rate_hz = 30.0;
  int camera_width_px = 320, camera_height_px = 240;  // each camera; the frame is both side by side
  bool stream_video = true;           // VP8 over RTP to the peer (video::RtpVp8Encoder), frame ids in the pixels
  int video_bitrate_kbps = 1000;
  FrameSink on_frame;                 // also called with every frame (after the id is painted), e.g. for tests
  std::string log_path;               // CSV of every tick (empty: none): what the tick read (now_s, alive,
                                      // since_last_s, desired_*, delayed_*) at full precision, what it did (ref_*,
                                      // act_*, the joint commands q_cmd_*); written by a log thread, never the tick
  bool realtime_priority = true;      // try SCHED_FIFO for the control thread (ignored when not permitted)
};

struct RobotReport {
  std::uint64_t ticks = 0, deadline_misses = 0;
  LatencySeries tick_late_s, tick_work_s, predictor_step_s, predictor_age_s, render_s, frame_sink_s;
  std::uint64_t predictor_steps = 0, future_samples_used = 0;
  // packets by kind and fate
  std::uint64_t datagrams = 0, commands_accepted = 0, link_reports = 0, sync_answered = 0, sync_samples = 0;
  std::array<std::uint64_t, net::kPacketStatusCount> command_rejected{};  // by net::PacketStatus
  std::uint64_t unknown_datagrams = 0, wrong_signal_count = 0, states_sent = 0, frames_rendered = 0;
  std::uint64_t keyframe_requests = 0, frames_encoded = 0, frames_dropped_by_encoder = 0, rtp_packets = 0,
                rtp_bytes = 0;
  std::string video_error;                 // why no video is streamed ("" when it is)
  compensate::PacketStats compensator_packets;
  wbc::SafetyCounters safety;
  std::array<double, 6> safety_time_s{};   // seconds spent in each SafetyState
  double tau_b_s = 0.0;                    // the last backward delay anticipated
  std::uint64_t tau_b_updates = 0;
  double clock_offset_s = 0.0, clock_drift_ppm = 0.0;
  bool fell = false;                       // the robot fell at least once (pelvis < 0.35 m or CoM 2 cm outside)
  std::uint64_t falls = 0;                 // each fall resets the simulated robot to its home posture
  std::vector<double> fall_times_s;        // since the schedule started
  double min_com_margin_m = 0.0, max_foot_slide_m = 0.0, min_pelvis_z_m = 0.0;
  std::uint64_t controller_failures = 0, plant_unstable = 0, non_finite_commands = 0;
  std::uint64_t log_records_dropped = 0;   // tick records the log thread could not keep up with
  double elapsed_s = 0.0;
  nlohmann::json to_json() const;
};

class RobotNode {
 public:
  // the library's signals are the command's signals (the robot must have every one: wbc::SignalProbe); throws
  // std::invalid_argument / std::runtime_error on a bad configuration, model or key
  RobotNode(const promp::TaskLibrary& library, RobotNodeConfig config);
  ~RobotNode();
  RobotNode(const RobotNode&) = delete;
  RobotNode& operator=(const RobotNode&) = delete;
  // the socket's address (its port when 0 was asked)
  net::Endpoint local_endpoint() const;
  // runs until stop is set or duration_s passed; progress is called about once a second from the control thread
  RobotReport run(const std::atomic<bool>& stop, const std::function<void(const RobotReport&)>& progress = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace prescient::runtime
