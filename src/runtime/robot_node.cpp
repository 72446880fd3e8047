// runtime/robot_node.cpp: the robot process's four threads (see the header's picture).
#include "prescient/runtime/robot_node.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <charconv>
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
#include "prescient/core/spsc_queue.hpp"
#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/sim/plant.hpp"
#include "prescient/video/encoder.hpp"
#include "prescient/video/frame.hpp"
#include "prescient/wbc/controller.hpp"
#include "prescient/wbc/signal_probe.hpp"
#include "prescient/wbc/tick.hpp"

namespace prescient::runtime {

namespace {

using core::kNaN;

// sleeps until an absolute CLOCK_MONOTONIC time (the clock SteadyClock reads), through signals
void sleep_until_ns(std::int64_t t_ns) {
  while (!core::sleep_until_monotonic_ns(t_ns)) {
  }
}

// both cameras rendered from a snapshot, side by side in one frame (a camera the model lacks stays black)
void compose_cameras(sim::CameraRenderer& renderer, mjData& snapshot, std::array<int, 2> cameras,
                     sim::RgbImage& frame) {
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    if (cameras[c] < 0) continue;
    const sim::RgbImage& img = renderer.render(snapshot, cameras[c]);
    const std::size_t row = static_cast<std::size_t>(img.width_px) * 3;
    for (int y = 0; y < img.height_px; ++y)
      std::copy_n(img.rgb.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y) * row), row,
                  frame.rgb.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y) * row * 2 + c * row));
  }
}

// one control tick's record, for the log thread (fixed size: it crosses a preallocated queue). Everything the tick
// read is there at full precision, so that a log replayed through wbc::tick gives the same joint commands.
struct TickRecord {
  double now_s = 0.0, t_s = 0.0, since_last_s = 0.0, late_s = 0.0, work_s = 0.0;
  double alpha = 1.0, tau_f_s = 0.0, tau_b_s = 0.0;
  int task = -1, n = 0;
  compensate::Mode mode = compensate::Mode::kDelayed;
  SafetyState safety = SafetyState::kWaiting;
  bool alive = false, compensated = false;
  std::array<double, compensate::kMaxSignals> desired{}, delayed{}, reference{}, actual{};
  sim::JointVector q_command = sim::JointVector::Zero();
};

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
  j["log_records_dropped"] = log_records_dropped;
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
  std::mutex report_mutex;  // the figures the predictor, render and control threads add to (each holds it briefly)
  // the net thread's counters: atomics, so that it holds no lock while it decodes (the HMAC of every datagram)
  struct NetCounters {
    std::atomic<std::uint64_t> datagrams{0}, commands_accepted{0}, wrong_signal_count{0}, keyframe_requests{0},
        unknown_datagrams{0}, link_reports{0}, sync_answered{0}, sync_samples{0};
    std::array<std::atomic<std::uint64_t>, net::kPacketStatusCount> command_rejected{};
    void copy_to(RobotReport& r) const {
      r.datagrams = datagrams.load();
      r.commands_accepted = commands_accepted.load();
      r.wrong_signal_count = wrong_signal_count.load();
      r.keyframe_requests = keyframe_requests.load();
      r.unknown_datagrams = unknown_datagrams.load();
      r.link_reports = link_reports.load();
      r.sync_answered = sync_answered.load();
      r.sync_samples = sync_samples.load();
      for (std::size_t k = 0; k < command_rejected.size(); ++k) r.command_rejected[k] = command_rejected[k].load();
    }
  } net_counters;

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

  // the control thread's tick records -> the log thread (the tick does no file I/O)
  core::SpscQueue<TickRecord> log_queue{1024};  // 10 s of ticks

  void net_loop(const std::atomic<bool>& stop);
  void on_command(std::span<const std::uint8_t> d, std::int64_t arrival, net::ReplayWindow& window,
                  net::Command& command);
  void predictor_loop(const std::atomic<bool>& stop, std::int64_t t0_ns, double dt);
  void render_loop(const std::atomic<bool>& stop);
  void start_encoder(int width_px, int height_px, std::optional<video::RtpVp8Encoder>& encoder);
  void log_loop(const std::atomic<bool>& stop, std::ostream& out);
  void control_loop(const std::atomic<bool>& stop_requested, const std::function<void(const RobotReport&)>& progress,
                    const wbc::RobotModel& model, wbc::RobotData& data, wbc::TickOutput& out, std::int64_t t0_ns,
                    std::int64_t dt_ns);
  void fill_state(std::uint64_t tick, std::int64_t physics_ns, const Published& pub, const wbc::TickOutput& out,
                  std::int64_t controller_ns, double late_s, double last_frame_id, net::RobotState& state) const;
  double offer_snapshot(double& next_frame_sim_s, std::uint64_t& frame_id, std::int64_t stamp_ns,
                        double last_frame_id);
  void account(const wbc::RobotData& data, const Published& pub, SafetyState safety, double now_s, double late_s,
               double work_s, bool missed, double dt);
  void fill_record(double now_s, double t0_s, const wbc::TickInput& in, double late_s, double work_s,
                   const Published& pub, const Eigen::VectorXd& desired, const wbc::TickOutput& out,
                   const wbc::RobotData& data, TickRecord& record) const;
  RobotReport progress_snapshot();
};

// one command datagram: authenticated, of this library's size, its stamp placed on the robot clock, into the
// predictor's mailbox
void RobotNode::Impl::on_command(std::span<const std::uint8_t> d, std::int64_t arrival, net::ReplayWindow& window,
                                 net::Command& command) {
  const net::PacketStatus st = net::decode_command(d, key_ptr(), &window, command);
  if (st != net::PacketStatus::kOk) {
    ++net_counters.command_rejected[static_cast<std::size_t>(st)];
    return;
  }
  if (command.count != n) {
    ++net_counters.wrong_signal_count;
    return;
  }
  net::ClockMapping m;
  {
    std::lock_guard lock(sync_mutex);
    m = mapping;
  }
  if (!m.valid) return;  // no clock sync yet: a stamp cannot be placed on this clock
  compensate::CommandPacket p;
  p.stamp_s = static_cast<double>(m.to_local(command.operator_stamp_ns)) * 1e-9;
  p.sequence = command.sequence;
  p.n_signals = command.count;
  std::copy_n(command.reference.begin(), command.count, p.reference.begin());
  {
    std::lock_guard lock(mailbox_mutex);
    if (mailbox.size() < mailbox.capacity()) mailbox.push_back(p);
  }
  ++net_counters.commands_accepted;
  last_arrival_ns.store(arrival);
  if (command.sequence >= newest_sequence.load()) {
    newest_sequence.store(command.sequence);
    newest_stamp_ns.store(command.operator_stamp_ns);
    newest_receive_ns.store(arrival);
  }
}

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
    ++net_counters.datagrams;
    switch (classify(d)) {
      case DatagramKind::kCommand:
        on_command(d, arrival, window, command);
        break;
      case DatagramKind::kKeyframeRequest: {
        std::uint64_t seq = 0;
        if (decode_keyframe_request(d, key_ptr(), &keyframe_window, seq) == net::PacketStatus::kOk) {
          ++net_counters.keyframe_requests;
          keyframe_wanted.store(true);
        } else {
          ++net_counters.unknown_datagrams;
        }
        break;
      }
      case DatagramKind::kLinkReport:
        if (net::decode_link_report(d, key_ptr(), &report_window, link_report) == net::PacketStatus::kOk) {
          ++net_counters.link_reports;
          reported_tau_b.store(link_report.tau_b_s());
        }
        break;
      case DatagramKind::kSyncRequest: {
        const std::size_t len = net::answer_sync_request(d, arrival, clock, key_ptr(), out);
        if (len > 0) {
          send(std::span(out.data(), len));
          ++net_counters.sync_answered;
        }
        break;
      }
      case DatagramKind::kSyncResponse: {
        std::lock_guard lock(sync_mutex);
        if (sync_client.on_response(d, arrival) == net::PacketStatus::kOk) {
          ++net_counters.sync_samples;
          mapping = sync_client.mapping();
        }
        break;
      }
      default:
        ++net_counters.unknown_datagrams;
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

// the VP8/RTP encoder of the composite frame, or none (said on stderr and in the report) when video is off or fails
void RobotNode::Impl::start_encoder(int width_px, int height_px, std::optional<video::RtpVp8Encoder>& encoder) {
  if (!config.stream_video) return;
  try {
    video::EncoderConfig ec;
    ec.width_px = width_px;
    ec.height_px = height_px;
    ec.fps = config.frame_rate_hz;
    ec.bitrate_kbps = config.video_bitrate_kbps;
    encoder.emplace(ec);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robot: no video stream (%s)\n", e.what());
    std::lock_guard report_lock(report_mutex);
    report.video_error = e.what();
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
  start_encoder(frame.width_px, frame.height_px, encoder);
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
      compose_cameras(*renderer, *snapshot, {head, external}, frame);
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

namespace {

void write_log_header(std::ostream& log, const std::vector<std::string>& names) {
  log << "now_s,t_s,safety,mode,task,alpha,tau_f_s,tau_b_s,compensated,alive,since_last_s,late_s,work_s";
  for (const char* prefix : {"desired_", "delayed_", "ref_", "act_"})
    for (const std::string& name : names) log << ',' << prefix << name;
  for (const std::string_view joint : sim::kJointNames) log << ",q_cmd_" << joint;
  log << '\n';
}

// one line, every double in its shortest round-trip form
void write_log_line(std::ostream& log, const TickRecord& r) {
  char buf[32];
  const auto num = [&](double v) {
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    log << ',' << std::string_view(buf, static_cast<std::size_t>(res.ptr - buf));
  };
  const auto first = std::to_chars(buf, buf + sizeof buf, r.now_s);
  log << std::string_view(buf, static_cast<std::size_t>(first.ptr - buf));
  num(r.t_s);
  log << ',' << to_string(r.safety) << ',' << compensate::mode_name(r.mode) << ',' << r.task;
  num(r.alpha);
  num(r.tau_f_s);
  num(r.tau_b_s);
  log << ',' << (r.compensated ? 1 : 0) << ',' << (r.alive ? 1 : 0);
  num(r.since_last_s);
  num(r.late_s);
  num(r.work_s);
  for (const auto* values : {&r.desired, &r.delayed, &r.reference, &r.actual})
    for (int c = 0; c < r.n; ++c) num((*values)[static_cast<std::size_t>(c)]);
  for (int j = 0; j < sim::kJointCount; ++j) num(r.q_command(j));
  log << '\n';
}

// the reference the control tick wants now: the predictor's, or its future buffer's sample when the predictor is
// late (S26); the delayed command when the robot runs without compensation
void choose_desired(const Published& pub, double now_s, double dt, bool compensate, Eigen::VectorXd& desired,
                    std::uint64_t& future_samples_used) {
  if (!compensate) {
    desired = pub.delayed;
    return;
  }
  const long k = pub.valid ? std::lround((now_s - pub.for_time_s) / dt) : 0;
  if (k <= 0) {
    desired = pub.reference;
  } else {
    desired = pub.future.row(std::min<long>(k - 1, pub.future.rows() - 1)).transpose();
    ++future_samples_used;
  }
}

}  // namespace

void RobotNode::Impl::log_loop(const std::atomic<bool>& stop, std::ostream& out) {
  TickRecord r;
  while (true) {
    const bool stopping = stop.load();  // read before draining: nothing pushed before the stop is left behind
    while (log_queue.pop(r)) write_log_line(out, r);
    if (stopping) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  out.flush();
}

void RobotNode::Impl::fill_state(std::uint64_t tick, std::int64_t physics_ns, const Published& pub,
                                 const wbc::TickOutput& out, std::int64_t controller_ns, double late_s,
                                 double last_frame_id, net::RobotState& state) const {
  const StateLayout layout{n};
  state.sequence = tick;
  state.robot_stamp_ns = physics_ns;
  state.command_sequence = newest_sequence.load();
  state.command_stamp_ns = newest_stamp_ns.load();
  state.command_receive_ns = newest_receive_ns.load();
  double* v = state.state.data();
  for (int c = 0; c < n; ++c) {
    v[layout.actual() + c] = out.actual(c);
    v[layout.reference() + c] = out.reference(c);
    v[layout.delayed() + c] = pub.delayed(c);
  }
  double* meta = v + layout.meta();
  const double stamp_s = static_cast<double>(physics_ns) * 1e-9;
  meta[kMetaMode] = static_cast<double>(pub.mode);
  meta[kMetaTask] = pub.task;
  meta[kMetaAlpha] = pub.alpha;
  meta[kMetaTauF] = pub.tau_f_s;
  meta[kMetaTauB] = pub.tau_b_s;
  meta[kMetaSafety] = static_cast<double>(out.safety);
  meta[kMetaCompensated] = config.compensate ? 1.0 : 0.0;
  meta[kMetaFrameId] = last_frame_id;
  meta[kMetaCompensatorStart] = pub.valid ? pub.start_s - stamp_s : 0.0;
  meta[kMetaCompensatorEnd] = pub.valid ? pub.end_s - stamp_s : 0.0;
  meta[kMetaControllerEnd] = static_cast<double>(controller_ns - physics_ns) * 1e-9;
  meta[kMetaPhysicsEnd] = 0.0;
  meta[kMetaTickLate] = late_s;
  meta[kMetaDeadlineMisses] = static_cast<double>(report.deadline_misses);
  meta[kMetaTicks] = static_cast<double>(tick);
}

// a camera snapshot for the render thread, at frame_rate_hz of simulated time (never waits for the renderer: a
// busy one skips this frame); returns the new frame's id or the last one
double RobotNode::Impl::offer_snapshot(double& next_frame_sim_s, std::uint64_t& frame_id, std::int64_t stamp_ns,
                                       double last_frame_id) {
  const double frame_period = config.frame_rate_hz > 0.0 ? 1.0 / config.frame_rate_hz : 0.0;
  if (!config.render || frame_period <= 0.0 || plant.time_s() + 1e-9 < next_frame_sim_s) return last_frame_id;
  next_frame_sim_s += frame_period;
  std::unique_lock lock(render_mutex, std::try_to_lock);
  if (!lock.owns_lock()) return last_frame_id;
  mj_copyData(snapshot, &plant.model(), &plant.data());
  snapshot_id = ++frame_id;
  snapshot_stamp_ns = stamp_ns;
  snapshot_ready = true;
  lock.unlock();
  render_cv.notify_one();
  return static_cast<double>(frame_id);
}

// the tick's figures into the report (brief lock: the other threads add theirs)
void RobotNode::Impl::account(const wbc::RobotData& data, const Published& pub, SafetyState safety, double now_s,
                              double late_s, double work_s, bool missed, double dt) {
  std::lock_guard lock(report_mutex);
  ++report.ticks;
  if (missed) ++report.deadline_misses;
  report.tick_late_s.add(late_s);
  report.tick_work_s.add(work_s);
  if (pub.valid) report.predictor_age_s.add(now_s - pub.end_s);
  report.safety_time_s[static_cast<std::size_t>(safety)] += dt;
  report.tau_b_s = pub.tau_b_s;
  report.safety = data.safety_counters();
  report.non_finite_commands = report.safety.non_finite;
  report.falls = data.falls;
  report.fell = data.falls > 0;
  report.min_com_margin_m = data.min_com_margin_m;
  report.min_pelvis_z_m = data.min_pelvis_z_m;
  report.max_foot_slide_m = data.max_foot_slide_m;
  report.controller_failures = data.controller_failures;
  report.plant_unstable = data.plant_unstable_steps;
}

RobotReport RobotNode::run(const std::atomic<bool>& stop_requested, const std::function<void(const RobotReport&)>& progress) {
  Impl& s = *impl_;
  const RobotNodeConfig& cfg = s.config;
  // the robot: its model (the library's layout with the robot's limits) and one run's state, at home
  wbc::WholeBodyController controller(s.plant.model(), cfg.controller);
  const wbc::RobotModel model(s.plant, controller, s.compensator.layout(), cfg.tick);
  wbc::RobotData data(model, s.plant, controller);
  wbc::TickOutput out = wbc::make_tick_output(model);
  const double dt = model.period_s();
  const auto dt_ns = static_cast<std::int64_t>(dt * 1e9);

  std::atomic<bool> stop{false}, stop_log{false};
  std::ofstream log;
  std::thread log_thread;
  if (!cfg.log_path.empty()) {
    log.open(cfg.log_path);
    if (!log) throw core::InputError(cfg.log_path, "cannot write the robot log");
    write_log_header(log, s.names);
    log_thread = std::thread([&] { s.log_loop(stop_log, log); });
  }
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
  s.control_loop(stop_requested, progress, model, data, out, t0_ns, dt_ns);

  stop.store(true);
  s.render_cv.notify_all();
  net_thread.join();
  predictor_thread.join();
  if (render_thread.joinable()) render_thread.join();
  stop_log.store(true);
  if (log_thread.joinable()) log_thread.join();
  RobotReport& report = s.report;
  s.net_counters.copy_to(report);
  report.log_records_dropped = s.log_queue.dropped();
  {
    std::lock_guard lock(s.sync_mutex);
    const net::ClockMapping m = s.sync_client.mapping();
    report.clock_offset_s = m.offset_ns * 1e-9;
    report.clock_drift_ppm = m.drift * 1e6;
  }
  report.elapsed_s = static_cast<double>(s.clock.now_ns() - t0_ns) * 1e-9;
  return report;
}

// the 100 Hz schedule: each tick takes the predictor's newest output, runs the robot's tick (wbc::tick), offers a
// camera snapshot, sends the state, accounts its deadline and hands its record to the log thread
void RobotNode::Impl::control_loop(const std::atomic<bool>& stop_requested,
                                   const std::function<void(const RobotReport&)>& progress,
                                   const wbc::RobotModel& model, wbc::RobotData& data, wbc::TickOutput& out,
                                   std::int64_t t0_ns, std::int64_t dt_ns) {
  const double dt = model.period_s();
  Published pub;
  pub.reference.setZero(n);
  pub.delayed.setZero(n);
  pub.future.setZero(compensator.config().future_samples, n);
  Eigen::VectorXd desired(n);
  net::RobotState state;
  state.count = StateLayout{n}.count();
  std::vector<std::uint8_t> packet(net::kMaxStateBytes);
  TickRecord record;
  record.n = n;
  double next_frame_sim_s = 0.0, last_frame_id = -1.0, next_progress = 1.0;
  std::uint64_t frame_id = 0;
  const double t0_s = static_cast<double>(t0_ns) * 1e-9;
  const auto duration_ticks = static_cast<std::uint64_t>(std::llround(config.duration_s / dt));
  for (std::uint64_t tick = 1;; ++tick) {
    if (stop_requested.load() || (duration_ticks > 0 && tick > duration_ticks)) break;
    const std::int64_t scheduled = t0_ns + static_cast<std::int64_t>(tick) * dt_ns;
    sleep_until_ns(scheduled);
    const std::int64_t start_ns = clock.now_ns();
    const double now_s = static_cast<double>(scheduled) * 1e-9;
    {
      std::lock_guard lock(published_mutex);
      pub = front;  // same sizes: copies, no allocation
    }
    choose_desired(pub, now_s, dt, config.compensate, desired, report.future_samples_used);
    const std::int64_t last_arrival = last_arrival_ns.load();
    wbc::TickInput in;
    in.now_s = now_s;
    in.since_last_command_s = last_arrival > 0 ? static_cast<double>(start_ns - last_arrival) * 1e-9 : 1e9;
    in.commands_alive = pub.valid && in.since_last_command_s < config.tick.hold_after_s;
    in.desired = &desired;
    in.delayed = &pub.delayed;
    in.clock_ns = core::monotonic_now_ns;  // the stage stamps of the state packet
    const std::uint64_t falls_before = data.falls;
    wbc::tick(model, data, in, out);
    const std::int64_t physics_ns = out.physics_end_ns;
    if (data.falls != falls_before) {
      const double t = now_s - t0_s;
      report.fall_times_s.push_back(t);
      std::fprintf(stderr, "robot: FELL at %.2f s (pelvis %.3f m, CoM margin %.3f m): reset to the home posture\n", t,
                   out.pelvis_z_m, out.com_margin_m);
      next_frame_sim_s = 0.0;
    }
    last_frame_id = offer_snapshot(next_frame_sim_s, frame_id, physics_ns, last_frame_id);
    const double late = static_cast<double>(start_ns - scheduled) * 1e-9;
    fill_state(tick, physics_ns, pub, out, out.controller_end_ns, late, last_frame_id, state);
    const std::size_t len = net::encode_state(state, state_key ? &*state_key : nullptr, packet);
    if (len > 0) {
      send(std::span(packet.data(), len));
      ++report.states_sent;
    }
    // the deadline: this tick's work must end before the next tick is due
    const std::int64_t end_ns = clock.now_ns();
    const double work = static_cast<double>(end_ns - start_ns) * 1e-9;
    account(data, pub, out.safety, now_s, late, work, end_ns > scheduled + dt_ns, dt);
    if (!config.log_path.empty()) {
      fill_record(now_s, t0_s, in, late, work, pub, desired, out, data, record);
      log_queue.push(record);
    }
    if (progress && now_s - t0_s >= next_progress) {
      next_progress += 1.0;
      progress(progress_snapshot());
    }
  }
}

// the tick's record for the log thread: what wbc::tick read and what it did
void RobotNode::Impl::fill_record(double now_s, double t0_s, const wbc::TickInput& in, double late_s, double work_s,
                                  const Published& pub, const Eigen::VectorXd& desired, const wbc::TickOutput& out,
                                  const wbc::RobotData& data, TickRecord& record) const {
  record.now_s = now_s;
  record.t_s = now_s - t0_s;
  record.since_last_s = in.since_last_command_s;
  record.late_s = late_s;
  record.work_s = work_s;
  record.alpha = pub.alpha;
  record.tau_f_s = pub.tau_f_s;
  record.tau_b_s = pub.tau_b_s;
  record.task = pub.task;
  record.mode = pub.mode;
  record.safety = out.safety;
  record.alive = in.commands_alive;
  record.compensated = config.compensate;
  std::copy_n(desired.data(), n, record.desired.begin());
  std::copy_n(pub.delayed.data(), n, record.delayed.begin());
  std::copy_n(out.reference.data(), n, record.reference.begin());
  std::copy_n(out.actual.data(), n, record.actual.begin());
  record.q_command = data.controller.joint_command_rad();
}

RobotReport RobotNode::Impl::progress_snapshot() {
  RobotReport r;
  std::lock_guard lock(report_mutex);
  r.ticks = report.ticks;
  r.deadline_misses = report.deadline_misses;
  r.commands_accepted = net_counters.commands_accepted.load();
  r.frames_rendered = report.frames_rendered;
  r.tau_b_s = report.tau_b_s;
  r.fell = report.fell;
  return r;
}

}  // namespace prescient::runtime
