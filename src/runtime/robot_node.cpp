// runtime/robot_node.cpp: the robot process's four threads (see the header's picture).
#include "prescient/runtime/robot_node.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <mujoco/mujoco.h>

#include "prescient/core/error.hpp"
#include "prescient/core/monotonic.hpp"
#include "prescient/core/numeric.hpp"
#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/video/encoder.hpp"
#include "prescient/video/frame.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/signal_probe.hpp"
#include "prescient/wbc/simulate.hpp"

namespace prescient::runtime {

namespace {

using core::kNaN;

// sleeps until an absolute CLOCK_MONOTONIC time (the clock SteadyClock reads), through signals
void sleep_until_ns(std::int64_t t_ns) {
  while (!core::sleep_until_monotonic_ns(t_ns)) {
  }
}

// the per-signal bounds the safety supervisor clamps into: the robot's reach, its squat range, the support
// polygon for the CoM ground projection, the joint limits
void signal_bounds(const std::vector<std::string>& names, const sim::Plant& plant, const wbc::SupportPolygon& support,
                   double support_margin_m, double waist_home_m, Eigen::VectorXd& lower, Eigen::VectorXd& upper) {
  const auto n = static_cast<Eigen::Index>(names.size());
  lower.resize(n);
  upper.resize(n);
  const sim::JointVector q_lo = plant.joint_lower_limits_rad(), q_hi = plant.joint_upper_limits_rad();
  for (Eigen::Index c = 0; c < n; ++c) {
    const wbc::ColumnSignal s = wbc::column_signal(names[static_cast<std::size_t>(c)]);
    double lo = -1.0, hi = 1.0;
    switch (s.signal) {
      case wbc::Signal::kComX:
        lo = support.min_xy_m.x() + support_margin_m;
        hi = support.max_xy_m.x() - support_margin_m;
        break;
      case wbc::Signal::kComY:
        lo = support.min_xy_m.y() + support_margin_m;
        hi = support.max_xy_m.y() - support_margin_m;
        break;
      case wbc::Signal::kComZ: lo = 0.2; hi = 1.0; break;
      case wbc::Signal::kWaistZ: lo = 0.35; hi = waist_home_m + 0.05; break;  // 0.35 m: the no-fall line of sim
      case wbc::Signal::kRightHand:
      case wbc::Signal::kLeftHand: {
        // a box around the robot (x forward, y left, z up, world frame of the home pose; the robot is 1.04 m tall)
        static constexpr double kLo[3] = {-0.3, -0.7, 0.0}, kHi[3] = {0.7, 0.7, 1.3};
        lo = kLo[s.index];
        hi = kHi[s.index];
        break;
      }
      case wbc::Signal::kJoint: lo = q_lo(s.index); hi = q_hi(s.index); break;
      case wbc::Signal::kUnknown: break;
    }
    lower(c) = lo;
    upper(c) = hi;
  }
}

// the fastest each signal's reference may change (the SafetySupervisor's slew limit): the controller's own caps
// (hands 0.8 m/s, CoM ground projection 0.06 m/s, waist 0.3 m/s: wbc::ControllerConfig) applied to the reference
// itself, so that every task moves together, and 1.5 rad/s for the posture joints. Measured on two falls of the
// live robot under compensated references (tests/data/ref_fall.csv and the demo's box_pick_low squat): with the
// controller's caps alone it fell; with the references slew-limited it stands.
Eigen::VectorXd signal_rates(const std::vector<std::string>& names, const wbc::ControllerConfig& controller) {
  Eigen::VectorXd rate(static_cast<Eigen::Index>(names.size()));
  for (std::size_t c = 0; c < names.size(); ++c) {
    const wbc::ColumnSignal s = wbc::column_signal(names[c]);
    double r = 1.5;
    switch (s.signal) {
      case wbc::Signal::kComX:
      case wbc::Signal::kComY: r = controller.max_com_speed_m_s; break;
      case wbc::Signal::kComZ:
      case wbc::Signal::kWaistZ: r = controller.max_waist_speed_m_s; break;
      case wbc::Signal::kRightHand:
      case wbc::Signal::kLeftHand: r = controller.max_hand_speed_m_s; break;
      case wbc::Signal::kJoint:
      case wbc::Signal::kUnknown: r = 1.5; break;
    }
    rate(static_cast<Eigen::Index>(c)) = r;
  }
  return rate;
}

// what the predictor publishes for the control thread
struct Published {
  bool valid = false;
  double for_time_s = 0.0;                 // the robot time (tick) the reference is for
  Eigen::VectorXd reference, delayed;      // (N)
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> future;  // (H x N): ticks after for_time
  compensate::Mode mode = compensate::Mode::kDelayed;
  int task = -1;
  double alpha = 1.0, tau_f_s = 0.0, tau_b_s = 0.0;
  double start_s = 0.0, end_s = 0.0;       // when the step ran (robot clock)
};

}  // namespace

bool balance_signal(const std::string& name) {
  const wbc::ColumnSignal s = wbc::column_signal(name);
  switch (s.signal) {
    case wbc::Signal::kComX:
    case wbc::Signal::kComY:
    case wbc::Signal::kComZ:
    case wbc::Signal::kWaistZ: return true;
    case wbc::Signal::kJoint: {
      const std::string_view j = sim::kJointNames[static_cast<std::size_t>(s.index)];
      return j.find("_hip_") != std::string_view::npos || j.ends_with("_knee") ||
             j.find("_ankle_") != std::string_view::npos;
    }
    default: return false;
  }
}

nlohmann::json RobotReport::to_json() const {
  nlohmann::json j;
  j["ticks"] = ticks;
  j["deadline_misses"] = deadline_misses;
  j["deadline_miss_rate"] = ticks > 0 ? static_cast<double>(deadline_misses) / static_cast<double>(ticks) : 0.0;
  j["tick_late_s"] = tick_late_s.to_json();
  j["tick_work_s"] = tick_work_s.to_json();
  j["predictor_step_s"] = predictor_step_s.to_json();
  j["predictor_age_s"] = predictor_age_s.to_json();
  j["render_s"] = render_s.to_json();
  j["frame_sink_s"] = frame_sink_s.to_json();
  j["predictor_steps"] = predictor_steps;
  j["future_samples_used"] = future_samples_used;
  j["datagrams"] = datagrams;
  j["commands_accepted"] = commands_accepted;
  nlohmann::json rejected;
  for (std::size_t k = 0; k < command_rejected.size(); ++k)
    if (command_rejected[k] > 0) rejected[net::to_string(static_cast<net::PacketStatus>(k))] = command_rejected[k];
  j["commands_rejected"] = rejected;
  j["wrong_signal_count"] = wrong_signal_count;
  j["unknown_datagrams"] = unknown_datagrams;
  j["link_reports"] = link_reports;
  j["sync_answered"] = sync_answered;
  j["sync_samples"] = sync_samples;
  j["states_sent"] = states_sent;
  j["frames_rendered"] = frames_rendered;
  j["video"] = {{"frames_encoded", frames_encoded}, {"frames_dropped_by_encoder", frames_dropped_by_encoder},
                {"rtp_packets", rtp_packets}, {"rtp_bytes", rtp_bytes}, {"keyframe_requests", keyframe_requests},
                {"error", video_error}};
  j["compensator_packets"] = {{"received", compensator_packets.received},   {"accepted", compensator_packets.accepted},
                              {"duplicates", compensator_packets.duplicates}, {"malformed", compensator_packets.malformed},
                              {"from_future", compensator_packets.from_future}, {"too_old", compensator_packets.too_old},
                              {"reordered", compensator_packets.reordered}};
  j["safety"] = {{"non_finite", safety.non_finite}, {"clamped_ticks", safety.clamped},
                 {"rate_limited_ticks", safety.rate_limited},
                 {"engagements", safety.engagements}, {"holds", safety.holds}, {"returns", safety.returns}};
  nlohmann::json times;
  for (int s = 0; s < 6; ++s) times[to_string(static_cast<SafetyState>(s))] = safety_time_s[static_cast<std::size_t>(s)];
  j["safety_time_s"] = times;
  j["tau_b_s"] = tau_b_s;
  j["tau_b_updates"] = tau_b_updates;
  j["clock_offset_s"] = clock_offset_s;
  j["clock_drift_ppm"] = clock_drift_ppm;
  j["fell"] = fell;
  j["falls"] = falls;
  j["fall_times_s"] = fall_times_s;
  j["min_com_margin_m"] = min_com_margin_m;
  j["max_foot_slide_m"] = max_foot_slide_m;
  j["min_pelvis_z_m"] = min_pelvis_z_m;
  j["controller_failures"] = controller_failures;
  j["plant_unstable_steps"] = plant_unstable;
  j["non_finite_commands"] = non_finite_commands;
  j["elapsed_s"] = elapsed_s;
  return j;
}

struct RobotNode::Impl {
  compensate::Compensator compensator;
  RobotNodeConfig config;
  std::vector<std::string> names;
  int n = 0;
  net::UdpSocket socket;
  // one HmacKey per thread that uses one (OpenSSL's MAC context is not thread-safe): the net thread's (commands,
  // link reports, clock sync) and the control thread's (state packets)
  std::optional<net::HmacKey> key, state_key;
  net::SteadyClock clock;
  sim::Plant plant;

  // net thread -> predictor
  std::mutex mailbox_mutex;
  std::vector<compensate::CommandPacket> mailbox, taken;
  std::atomic<std::int64_t> last_arrival_ns{0};
  std::atomic<std::uint64_t> newest_sequence{0};
  std::atomic<std::int64_t> newest_stamp_ns{0}, newest_receive_ns{0};
  std::atomic<double> reported_tau_b{-1.0};
  std::atomic<bool> keyframe_wanted{false};
  std::mutex sync_mutex;
  net::ClockSyncClient sync_client;
  net::ClockMapping mapping;  // operator -> robot (remote = operator): guarded by sync_mutex

  // predictor -> control
  std::mutex published_mutex;
  Published front, back;

  // control -> render
  std::mutex render_mutex;
  std::condition_variable render_cv;
  mjData* snapshot = nullptr;
  bool snapshot_ready = false;
  std::atomic<bool> render_ready{false};  // the render thread made its GL context (or gave up)
  std::uint64_t snapshot_id = 0;
  std::int64_t snapshot_stamp_ns = 0;

  RobotReport report;
  std::mutex report_mutex;  // the counters the net / render threads add to

  Impl(const promp::TaskLibrary& library, RobotNodeConfig c)
      : compensator(library, c.compensator),
        config(std::move(c)),
        names(library.tasks.front().signals),
        n(library.n_signals()),
        socket(config.listen),
        key(load_key(config.key_file)),
        state_key(load_key(config.key_file)),
        plant(config.model_path.empty() ? sim::default_model_path() : config.model_path),
        sync_client(clock, key ? &*key : nullptr) {
    if (3 * n + kMetaCount > net::kMaxStateValues) throw std::invalid_argument("robot: too many signals for a state packet");
    mailbox.reserve(4096);
    taken.reserve(4096);
    for (Published* p : {&front, &back}) {
      p->reference.setZero(n);
      p->delayed.setZero(n);
      p->future.setZero(compensator.config().future_samples, n);
    }
    snapshot = mj_makeData(&plant.model());
    if (!snapshot) throw std::runtime_error("robot: MuJoCo could not allocate the render snapshot");
  }
  ~Impl() {
    if (snapshot) mj_deleteData(snapshot);
  }

  net::HmacKey* key_ptr() { return key ? &*key : nullptr; }
  static std::optional<net::HmacKey> load_key(const std::string& path) {
    if (path.empty()) return std::nullopt;
    return net::load_hmac_key(path);
  }

  void send(std::span<const std::uint8_t> datagram) {
    try {
      socket.send_to(datagram, config.peer);
    } catch (const std::exception&) {
      // a send error (e.g. nothing listening yet on loopback) loses this datagram only
    }
  }

  void net_loop(const std::atomic<bool>& stop);
  void predictor_loop(const std::atomic<bool>& stop, std::int64_t t0_ns, double dt);
  void render_loop(const std::atomic<bool>& stop);
};

void RobotNode::Impl::net_loop(const std::atomic<bool>& stop) {
  std::vector<std::uint8_t> buf(net::kMaxUdpPayloadBytes);
  std::array<std::uint8_t, net::kMaxSyncBytes> out{};
  net::ReplayWindow window, report_window, keyframe_window;
  net::Command command;
  net::LinkReport link_report;
  std::int64_t next_sync_ns = 0;
  const auto sync_period_ns = static_cast<std::int64_t>(config.sync_period_s * 1e9);
  while (!stop.load()) {
    const std::int64_t now = clock.now_ns();
    if (now >= next_sync_ns) {
      std::size_t len = 0;
      {
        std::lock_guard lock(sync_mutex);
        len = sync_client.make_request(out);
      }
      send(std::span(out.data(), len));
      next_sync_ns = now + sync_period_ns;
    }
    const net::Received r = socket.receive(buf, std::chrono::milliseconds(5));
    if (!r.ok()) continue;
    const std::int64_t arrival = clock.now_ns();
    const std::span<const std::uint8_t> d(buf.data(), r.size_bytes);
    std::lock_guard report_lock(report_mutex);
    ++report.datagrams;
    switch (classify(d)) {
      case DatagramKind::kCommand: {
        const net::PacketStatus st = net::decode_command(d, key_ptr(), &window, command);
        if (st != net::PacketStatus::kOk) {
          ++report.command_rejected[static_cast<std::size_t>(st)];
          break;
        }
        if (command.count != n) {
          ++report.wrong_signal_count;
          break;
        }
        net::ClockMapping m;
        {
          std::lock_guard lock(sync_mutex);
          m = mapping;
        }
        if (!m.valid) break;  // no clock sync yet: a stamp cannot be placed on this clock
        compensate::CommandPacket p;
        p.stamp_s = static_cast<double>(m.to_local(command.operator_stamp_ns)) * 1e-9;
        p.sequence = command.sequence;
        p.n_signals = command.count;
        std::copy_n(command.reference.begin(), command.count, p.reference.begin());
        {
          std::lock_guard lock(mailbox_mutex);
          if (mailbox.size() < mailbox.capacity()) mailbox.push_back(p);
        }
        ++report.commands_accepted;
        last_arrival_ns.store(arrival);
        if (command.sequence >= newest_sequence.load()) {
          newest_sequence.store(command.sequence);
          newest_stamp_ns.store(command.operator_stamp_ns);
          newest_receive_ns.store(arrival);
        }
        break;
      }
      case DatagramKind::kKeyframeRequest: {
        std::uint64_t seq = 0;
        if (decode_keyframe_request(d, key_ptr(), &keyframe_window, seq) == net::PacketStatus::kOk) {
          ++report.keyframe_requests;
          keyframe_wanted.store(true);
        } else {
          ++report.unknown_datagrams;
        }
        break;
      }
      case DatagramKind::kLinkReport:
        if (net::decode_link_report(d, key_ptr(), &report_window, link_report) == net::PacketStatus::kOk) {
          ++report.link_reports;
          reported_tau_b.store(link_report.tau_b_s());
        }
        break;
      case DatagramKind::kSyncRequest: {
        const std::size_t len = net::answer_sync_request(d, arrival, clock, key_ptr(), out);
        if (len > 0) {
          send(std::span(out.data(), len));
          ++report.sync_answered;
        }
        break;
      }
      case DatagramKind::kSyncResponse: {
        std::lock_guard lock(sync_mutex);
        if (sync_client.on_response(d, arrival) == net::PacketStatus::kOk) {
          ++report.sync_samples;
          mapping = sync_client.mapping();
        }
        break;
      }
      default:
        ++report.unknown_datagrams;
        break;
    }
  }
}

void RobotNode::Impl::predictor_loop(const std::atomic<bool>& stop, std::int64_t t0_ns, double dt) {
  compensate::CompensatorState state = compensator.make_state(Eigen::VectorXd::Zero(n));
  compensate::TickOutput out = compensator.make_output();
  const auto dt_ns = static_cast<std::int64_t>(dt * 1e9);
  const std::int64_t lead_ns = 6'000'000;  // runs 6 ms before the control tick its reference is for
  std::int64_t k = 1;
  double applied_tau_b = -1.0;
  while (!stop.load()) {
    const std::int64_t tick_ns = t0_ns + k * dt_ns;
    sleep_until_ns(tick_ns - lead_ns);
    if (stop.load()) break;
    {
      std::lock_guard lock(mailbox_mutex);
      taken.swap(mailbox);
    }
    const double tau_b = reported_tau_b.load();
    if (tau_b >= 0.0 && tau_b != applied_tau_b && compensator.set_backward_delay(state, tau_b)) {
      applied_tau_b = tau_b;
      std::lock_guard lock(report_mutex);
      ++report.tau_b_updates;
    }
    const double start = static_cast<double>(clock.now_ns()) * 1e-9;
    compensator.step(state, taken, static_cast<double>(tick_ns) * 1e-9, out);
    const double end = static_cast<double>(clock.now_ns()) * 1e-9;
    taken.clear();
    back.valid = out.valid;
    back.for_time_s = static_cast<double>(tick_ns) * 1e-9;
    back.reference = out.reference;
    back.delayed = out.delayed;
    back.future = out.future;
    back.mode = out.mode;
    back.task = out.task;
    back.alpha = out.alpha;
    back.tau_f_s = out.tau_f_s;
    back.tau_b_s = state.tau_b_s;
    back.start_s = start;
    back.end_s = end;
    {
      std::lock_guard lock(published_mutex);
      std::swap(front, back);
    }
    {
      std::lock_guard lock(report_mutex);
      report.predictor_step_s.add(end - start);
      ++report.predictor_steps;
      report.compensator_packets = state.stats;
    }
    // a step that overran skips the ticks it missed (the control thread covers them with the future buffer)
    const std::int64_t now = clock.now_ns();
    k = std::max(k + 1, (now + lead_ns - t0_ns) / dt_ns + 1);
  }
}

void RobotNode::Impl::render_loop(const std::atomic<bool>& stop) {
  std::optional<sim::CameraRenderer> renderer;
  try {
    sim::RenderOptions o;
    o.width_px = config.camera_width_px;
    o.height_px = config.camera_height_px;
    renderer.emplace(plant.model(), o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robot: no camera rendering (%s)\n", e.what());
    render_ready.store(true);
    return;
  }
  render_ready.store(true);
  const int head = renderer->camera_id("head_camera"), external = renderer->camera_id("external_camera");
  sim::RgbImage frame;
  frame.width_px = 2 * config.camera_width_px;
  frame.height_px = config.camera_height_px;
  frame.rgb.assign(static_cast<std::size_t>(frame.width_px) * static_cast<std::size_t>(frame.height_px) * 3, 0);
  const auto sender = [this](std::span<const std::uint8_t> d) { send(d); };
  std::optional<video::RtpVp8Encoder> encoder;
  if (config.stream_video) {
    try {
      video::EncoderConfig ec;
      ec.width_px = frame.width_px;
      ec.height_px = frame.height_px;
      ec.fps = config.frame_rate_hz;
      ec.bitrate_kbps = config.video_bitrate_kbps;
      encoder.emplace(ec);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "robot: no video stream (%s)\n", e.what());
      std::lock_guard report_lock(report_mutex);
      report.video_error = e.what();
    }
  }
  std::uint64_t rtp_packets = 0, rtp_bytes = 0;
  const auto rtp_sender = [&](std::span<const std::uint8_t> d) {
    send(d);
    ++rtp_packets;
    rtp_bytes += d.size();
  };
  while (true) {
    std::uint64_t id = 0;
    std::int64_t stamp = 0;
    // the packets of frames encoded since (the encoder works on its own threads: a frame's packets come out a few
    // ms after push, sent from here without waiting for the next frame)
    if (encoder) {
      try {
        encoder->drain(rtp_sender);
      } catch (const std::exception&) {
      }
    }
    {
      std::unique_lock lock(render_mutex);
      render_cv.wait_for(lock, std::chrono::milliseconds(3), [&] { return snapshot_ready || stop.load(); });
      if (stop.load()) return;
      if (!snapshot_ready) continue;
      const double start = static_cast<double>(clock.now_ns()) * 1e-9;
      // render while holding the snapshot (the control thread only tries to lock it, never waits)
      const int cams[2] = {head, external};
      for (int c = 0; c < 2; ++c) {
        if (cams[c] < 0) continue;
        const sim::RgbImage& img = renderer->render(*snapshot, cams[c]);
        const std::size_t row = static_cast<std::size_t>(img.width_px) * 3;
        for (int y = 0; y < img.height_px; ++y)
          std::copy_n(img.rgb.begin() + static_cast<std::ptrdiff_t>(y * row), row,
                      frame.rgb.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y) * row * 2 +
                                                                      static_cast<std::size_t>(c) * row));
      }
      id = snapshot_id;
      stamp = snapshot_stamp_ns;
      snapshot_ready = false;
      const double end = static_cast<double>(clock.now_ns()) * 1e-9;
      std::lock_guard report_lock(report_mutex);
      report.render_s.add(end - start);
      ++report.frames_rendered;
    }
    video::stamp_frame_id(frame.rgb, frame.width_px, frame.height_px, id);
    if (encoder) {
      try {
        if (keyframe_wanted.exchange(false)) encoder->request_keyframe();
        encoder->push(frame.rgb, stamp);
        encoder->drain(rtp_sender);
        const video::EncoderStats es = encoder->stats();
        std::lock_guard report_lock(report_mutex);
        report.frames_encoded = static_cast<std::uint64_t>(es.frames_encoded);
        report.frames_dropped_by_encoder = static_cast<std::uint64_t>(es.frames_dropped);
        report.rtp_packets = rtp_packets;
        report.rtp_bytes = rtp_bytes;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "robot: the video encoder failed (%s); no more video\n", e.what());
        std::lock_guard report_lock(report_mutex);
        report.video_error = e.what();
        encoder.reset();
      }
    }
    if (config.on_frame) {
      const double start = static_cast<double>(clock.now_ns()) * 1e-9;
      config.on_frame(frame, id, stamp, sender);
      const double end = static_cast<double>(clock.now_ns()) * 1e-9;
      std::lock_guard report_lock(report_mutex);
      report.frame_sink_s.add(end - start);
    }
  }
}

RobotNode::RobotNode(const promp::TaskLibrary& library, RobotNodeConfig config)
    : impl_(std::make_unique<Impl>(library, std::move(config))) {}

RobotNode::~RobotNode() = default;

net::Endpoint RobotNode::local_endpoint() const { return impl_->socket.local_endpoint(); }

RobotReport RobotNode::run(const std::atomic<bool>& stop_requested, const std::function<void(const RobotReport&)>& progress) {
  Impl& s = *impl_;
  const RobotNodeConfig& cfg = s.config;
  const int n = s.n;
  const StateLayout layout{n};

  // the plant, the controller and the safety supervisor, at home
  sim::Plant& plant = s.plant;
  plant.reset_home();
  wbc::WholeBodyController controller(plant.model());
  controller.reset(plant.data());
  const double dt = controller.config().period_s;
  const int steps_per_tick = std::max(1, static_cast<int>(std::lround(dt / plant.timestep_s())));
  const wbc::UpperBodyGravityCompensation gravity(plant.model());
  const wbc::SignalProbe probe(plant, s.names);
  core::Trajectory columns_of;
  columns_of.source = "the task library's signals";
  columns_of.names = s.names;
  const wbc::ReferenceColumns columns = wbc::reference_columns(columns_of);
  const sim::JointVector home = plant.home_joint_positions_rad();
  std::vector<bool> balance(static_cast<std::size_t>(n));
  for (int c = 0; c < n; ++c) balance[static_cast<std::size_t>(c)] = balance_signal(s.names[static_cast<std::size_t>(c)]);

  SafetyConfig safety_config;
  safety_config.engage_s = cfg.engage_s;
  safety_config.hold_after_s = cfg.hold_after_s;
  safety_config.return_after_s = cfg.return_after_s;
  safety_config.return_s = cfg.return_s;
  safety_config.safe.resize(n);
  probe.measure(plant, safety_config.safe);
  signal_bounds(s.names, plant, controller.support_polygon(), controller.config().support_margin_m,
                plant.root_pose_world().position_world_m.z(), safety_config.lower, safety_config.upper);
  safety_config.safe = safety_config.safe.cwiseMax(safety_config.lower).cwiseMin(safety_config.upper);
  safety_config.max_rate = signal_rates(s.names, controller.config());
  std::optional<SafetySupervisor> safety_holder(std::in_place, safety_config);
  SafetyCounters carried;  // the counters of the supervisors a fall replaced

  std::atomic<bool> stop{false};
  const auto dt_ns = static_cast<std::int64_t>(dt * 1e9);
  // the renderer's GL context is made first (about 0.1 s on llvmpipe): the schedule starts once it is there
  std::thread render_thread;
  if (cfg.render) {
    render_thread = std::thread([&] { s.render_loop(stop); });
    for (int i = 0; i < 500 && !s.render_ready.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::int64_t t0_ns = s.clock.now_ns() + 20'000'000;
  std::thread net_thread([&] { s.net_loop(stop); });
  std::thread predictor_thread([&] { s.predictor_loop(stop, t0_ns, dt); });

  if (cfg.realtime_priority) {
    sched_param param{};
    param.sched_priority = 10;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);  // refused without CAP_SYS_NICE: fine
  }

  std::ofstream log;
  if (!cfg.log_path.empty()) {
    log.open(cfg.log_path);
    if (!log) throw core::InputError(cfg.log_path, "cannot write the robot log");
    log << "t_s,safety,mode,task,alpha,tau_f_s,tau_b_s,compensated,late_s,work_s";
    for (const std::string& name : s.names) log << ",ref_" << name;
    for (const std::string& name : s.names) log << ",act_" << name;
    log << '\n';
  }

  Published pub;
  pub.reference.setZero(n);
  pub.delayed.setZero(n);
  pub.future.setZero(s.compensator.config().future_samples, n);
  Eigen::VectorXd desired(n), safe_out(n), actual(n);
  const Eigen::RowVectorXd zero_rates = Eigen::RowVectorXd::Zero(n);
  wbc::ControlReference target = controller.hold_reference();
  net::RobotState state;
  state.count = layout.count();
  std::vector<std::uint8_t> packet(net::kMaxStateBytes);
  std::array<Eigen::Vector3d, 2> foot_start{plant.foot_pose_world(sim::Side::kLeft).position_world_m,
                                                  plant.foot_pose_world(sim::Side::kRight).position_world_m};
  RobotReport& report = s.report;
  report.min_com_margin_m = controller.support_polygon().margin_m(plant.com_world_m().head<2>());
  report.min_pelvis_z_m = plant.root_pose_world().position_world_m.z();
  const double frame_period = cfg.frame_rate_hz > 0.0 ? 1.0 / cfg.frame_rate_hz : 0.0;
  double next_frame_sim_s = 0.0;
  std::uint64_t frame_id = 0;
  double last_frame_id = -1.0;
  double next_progress = 1.0;
  const auto duration_ticks = static_cast<std::uint64_t>(std::llround(cfg.duration_s / dt));

  for (std::uint64_t tick = 1;; ++tick) {
    if (stop_requested.load() || (duration_ticks > 0 && tick > duration_ticks)) break;
    const std::int64_t scheduled = t0_ns + static_cast<std::int64_t>(tick) * dt_ns;
    sleep_until_ns(scheduled);
    const std::int64_t start_ns = s.clock.now_ns();
    const double now_s = static_cast<double>(scheduled) * 1e-9;
    {
      std::lock_guard lock(s.published_mutex);
      pub = s.front;  // same sizes: copies, no allocation
    }
    // the reference for this tick: the predictor's, or its future buffer's sample when it is late (S26)
    const long k = pub.valid ? std::lround((now_s - pub.for_time_s) / dt) : 0;
    if (cfg.compensate) {
      if (k <= 0) {
        desired = pub.reference;
      } else {
        desired = pub.future.row(std::min<long>(k - 1, pub.future.rows() - 1)).transpose();
        ++report.future_samples_used;
      }
      if (!cfg.anticipate_balance)
        for (int c = 0; c < n; ++c)
          if (balance[static_cast<std::size_t>(c)]) desired(c) = pub.delayed(c);
    } else {
      desired = pub.delayed;
    }
    const std::int64_t last_arrival = s.last_arrival_ns.load();
    const double since_last = last_arrival > 0 ? static_cast<double>(start_ns - last_arrival) * 1e-9 : 1e9;
    const bool alive = pub.valid && since_last < cfg.hold_after_s;
    SafetySupervisor& safety = *safety_holder;
    const SafetyState safety_state = safety.step(now_s, alive, since_last, desired, safe_out);
    // no rate is fed forward: the stream is a staircase (under 100 ms of jitter the newest command advances by
    // several samples at once, and 90 % of the delayed reference's ticks do not change), and its one-tick
    // differences drove the hands at several times their speed for a tick, then at none: the feet slid 14 cm over
    // the full demo's delayed session and the robot fell. Without it (wbc::SimulationOptions::feed_forward = false)
    // the same 220 s of references stand with 2 mm of slide; the feedback alone costs 0.03 cm of hand RMS on the
    // shipped motions (`prescient sim --all`)
    wbc::reference_from_row(columns, Eigen::Map<const Eigen::RowVectorXd>(safe_out.data(), n), zero_rates, home, target);
    const wbc::ControlStatus status = controller.step(target);
    if (status != wbc::ControlStatus::kOk) ++report.controller_failures;
    plant.set_joint_targets_rad(controller.joint_command_rad());
    const std::int64_t controller_ns = s.clock.now_ns();
    for (int step = 0; step < steps_per_tick; ++step) {
      gravity.apply(plant.data());
      if (plant.step(1) != sim::PlantStatus::kOk) ++report.plant_unstable;
    }
    const std::int64_t physics_ns = s.clock.now_ns();
    probe.measure(plant, actual);

    // health
    const double margin = controller.support_polygon().margin_m(plant.com_world_m().head<2>());
    const double pelvis = plant.root_pose_world().position_world_m.z();
    report.min_com_margin_m = std::min(report.min_com_margin_m, margin);
    report.min_pelvis_z_m = std::min(report.min_pelvis_z_m, pelvis);
    if (pelvis < 0.35 || margin < -0.02) {
      // a fall: counted, reported, and the simulated robot stood up again at home (as a gantry would catch the
      // real one), so that the session goes on; the safety supervisor starts over (waiting, then a ramp)
      report.fell = true;
      ++report.falls;
      report.fall_times_s.push_back(now_s - static_cast<double>(t0_ns) * 1e-9);
      std::fprintf(stderr, "robot: FELL at %.2f s (pelvis %.3f m, CoM margin %.3f m): reset to the home posture\n",
                   report.fall_times_s.back(), pelvis, margin);
      plant.reset_home();
      controller.reset(plant.data());
      const SafetyCounters& old = safety_holder->counters();
      carried.non_finite += old.non_finite;
      carried.clamped += old.clamped;
      carried.engagements += old.engagements;
      carried.holds += old.holds;
      carried.returns += old.returns;
      carried.rate_limited += old.rate_limited;
      safety_holder.emplace(safety_config);
      foot_start = {plant.foot_pose_world(sim::Side::kLeft).position_world_m,
                    plant.foot_pose_world(sim::Side::kRight).position_world_m};
      next_frame_sim_s = 0.0;
    }
    for (int f = 0; f < 2; ++f) {
      const Eigen::Vector3d d =
          plant.foot_pose_world(f == 0 ? sim::Side::kLeft : sim::Side::kRight).position_world_m - foot_start[f];
      report.max_foot_slide_m = std::max(report.max_foot_slide_m, d.head<2>().norm());
    }

    // a camera snapshot for the render thread (never waits for it: a busy renderer skips this frame)
    if (cfg.render && frame_period > 0.0 && plant.time_s() + 1e-9 >= next_frame_sim_s) {
      next_frame_sim_s += frame_period;
      std::unique_lock lock(s.render_mutex, std::try_to_lock);
      if (lock.owns_lock()) {
        mj_copyData(s.snapshot, &plant.model(), &plant.data());
        s.snapshot_id = ++frame_id;
        s.snapshot_stamp_ns = physics_ns;
        s.snapshot_ready = true;
        last_frame_id = static_cast<double>(frame_id);
        lock.unlock();
        s.render_cv.notify_one();
      }
    }

    // the state packet
    state.sequence = tick;
    state.robot_stamp_ns = physics_ns;
    state.command_sequence = s.newest_sequence.load();
    state.command_stamp_ns = s.newest_stamp_ns.load();
    state.command_receive_ns = s.newest_receive_ns.load();
    double* v = state.state.data();
    for (int c = 0; c < n; ++c) {
      v[layout.actual() + c] = actual(c);
      v[layout.reference() + c] = safe_out(c);
      v[layout.delayed() + c] = pub.delayed(c);
    }
    double* meta = v + layout.meta();
    const double stamp_s = static_cast<double>(physics_ns) * 1e-9;
    meta[kMetaMode] = static_cast<double>(pub.mode);
    meta[kMetaTask] = pub.task;
    meta[kMetaAlpha] = pub.alpha;
    meta[kMetaTauF] = pub.tau_f_s;
    meta[kMetaTauB] = pub.tau_b_s;
    meta[kMetaSafety] = static_cast<double>(safety_state);
    meta[kMetaCompensated] = cfg.compensate ? 1.0 : 0.0;
    meta[kMetaFrameId] = last_frame_id;
    meta[kMetaCompensatorStart] = pub.valid ? pub.start_s - stamp_s : 0.0;
    meta[kMetaCompensatorEnd] = pub.valid ? pub.end_s - stamp_s : 0.0;
    meta[kMetaControllerEnd] = static_cast<double>(controller_ns - physics_ns) * 1e-9;
    meta[kMetaPhysicsEnd] = 0.0;
    meta[kMetaTickLate] = static_cast<double>(start_ns - scheduled) * 1e-9;
    meta[kMetaDeadlineMisses] = static_cast<double>(report.deadline_misses);
    meta[kMetaTicks] = static_cast<double>(tick);
    const std::size_t len = net::encode_state(state, s.state_key ? &*s.state_key : nullptr, packet);
    if (len > 0) {
      s.send(std::span(packet.data(), len));
      ++report.states_sent;
    }

    // the deadline: this tick's work must end before the next tick is due
    const std::int64_t end_ns = s.clock.now_ns();
    const double late = static_cast<double>(start_ns - scheduled) * 1e-9;
    const double work = static_cast<double>(end_ns - start_ns) * 1e-9;
    {
      std::lock_guard lock(s.report_mutex);
      ++report.ticks;
      if (end_ns > scheduled + dt_ns) ++report.deadline_misses;
      report.tick_late_s.add(late);
      report.tick_work_s.add(work);
      if (pub.valid) report.predictor_age_s.add(now_s - pub.end_s);
      report.safety_time_s[static_cast<std::size_t>(safety_state)] += dt;
      report.tau_b_s = pub.tau_b_s;
      const SafetyCounters& now_counters = safety_holder->counters();
      report.safety = carried;
      report.safety.non_finite += now_counters.non_finite;
      report.safety.clamped += now_counters.clamped;
      report.safety.engagements += now_counters.engagements;
      report.safety.holds += now_counters.holds;
      report.safety.returns += now_counters.returns;
      report.safety.rate_limited += now_counters.rate_limited;
      report.non_finite_commands = report.safety.non_finite;
    }
    if (log.is_open()) {
      log << now_s - static_cast<double>(t0_ns) * 1e-9 << ',' << to_string(safety_state) << ','
          << compensate::mode_name(pub.mode) << ',' << pub.task << ',' << pub.alpha << ',' << pub.tau_f_s << ','
          << pub.tau_b_s << ',' << (cfg.compensate ? 1 : 0) << ',' << late << ',' << work;
      for (int c = 0; c < n; ++c) log << ',' << safe_out(c);
      for (int c = 0; c < n; ++c) log << ',' << actual(c);
      log << '\n';
    }
    if (progress && now_s - static_cast<double>(t0_ns) * 1e-9 >= next_progress) {
      next_progress += 1.0;
      RobotReport snapshot_report;
      {
        std::lock_guard lock(s.report_mutex);
        snapshot_report.ticks = report.ticks;
        snapshot_report.deadline_misses = report.deadline_misses;
        snapshot_report.commands_accepted = report.commands_accepted;
        snapshot_report.frames_rendered = report.frames_rendered;
        snapshot_report.tau_b_s = report.tau_b_s;
        snapshot_report.fell = report.fell;
      }
      progress(snapshot_report);
    }
  }
  stop.store(true);
  s.render_cv.notify_all();
  net_thread.join();
  predictor_thread.join();
  if (render_thread.joinable()) render_thread.join();
  {
    std::lock_guard lock(s.sync_mutex);
    const net::ClockMapping m = s.sync_client.mapping();
    report.clock_offset_s = m.offset_ns * 1e-9;
    report.clock_drift_ppm = m.drift * 1e6;
  }
  report.elapsed_s = static_cast<double>(s.clock.now_ns() - t0_ns) * 1e-9;
  return report;
}

}  // namespace prescient::runtime
