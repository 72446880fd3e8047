// apps/prescient/cmd_mocap_stream.cpp: `prescient mocap-stream` / `mocap-receive` — Xsens MVN frames over UDP.
#include <signal.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"
#include "prescient/io/xsens.hpp"
#include "prescient/mocap/mvn_protocol.hpp"
#include "prescient/mocap/mvn_receiver.hpp"
#include "prescient/mocap/recording.hpp"
#include "prescient/mocap/stream.hpp"
#include "prescient/net/udp_socket.hpp"

namespace prescient::cli {
namespace {

// set by SIGINT / SIGTERM: both commands stop, print their summary and (mocap-receive) write their file
std::atomic<bool> g_stop{false};

void on_stop_signal(int) { g_stop.store(true); }

// installs on_stop_signal without SA_RESTART, so that sleeps and polls return early on Ctrl-C
void install_stop_handler() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// a monotonic time [s]
double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// the received frames as "time,sample_counter,time_code_ms,<segment columns>[,<joint columns>][,com_x..]"; time is
// the receive time since the first frame [s]
core::Trajectory frames_to_trajectory(const std::string& path, const std::vector<mocap::BodyFrame>& frames,
                                      const std::vector<double>& receive_s, const mocap::ReceiverConfig& config) {
  core::Trajectory t;
  t.source = path;
  const auto add = [&](std::string name, std::string unit) {
    t.names.push_back(std::move(name));
    t.units.push_back(std::move(unit));
  };
  add("sample_counter", "1");
  add("time_code_ms", "ms");
  for (const std::string_view segment : io::kXsensSegments) {
    for (const char* suffix : {"_x", "_y", "_z"}) add(std::string(segment) + suffix, "m");
    for (const char* suffix : {"_qw", "_qx", "_qy", "_qz"}) add(std::string(segment) + suffix, "1");
  }
  if (config.expect_joint_angles) {
    for (const std::string_view joint : io::kXsensJoints) {
      for (const char* suffix : {"_x", "_y", "_z"}) add(std::string(joint) + suffix, "deg");
    }
  }
  if (config.expect_com) {
    for (const char* name : {"com_x", "com_y", "com_z"}) add(name, "m");
  }
  const Eigen::Index n = static_cast<Eigen::Index>(frames.size());
  t.time_s.resize(n);
  t.values.resize(n, t.n_signals());
  for (Eigen::Index i = 0; i < n; ++i) {
    const mocap::BodyFrame& f = frames[static_cast<std::size_t>(i)];
    double time = receive_s[static_cast<std::size_t>(i)] - receive_s.front();
    if (i > 0 && time <= t.time_s(i - 1)) time = t.time_s(i - 1) + 1e-9;  // strictly increasing, as CSVs must be
    t.time_s(i) = time;
    int c = 0;
    t.values(i, c++) = f.sample_counter;
    t.values(i, c++) = f.time_code_ms;
    for (int s = 0; s < mocap::kSegmentCount; ++s) {
      for (int k = 0; k < 3; ++k) t.values(i, c++) = f.segment_position_m(k, s);
      for (int k = 0; k < 4; ++k) t.values(i, c++) = f.segment_orientation_wxyz(k, s);
    }
    if (config.expect_joint_angles) {
      for (int j = 0; j < mocap::kJointCount; ++j) {
        for (int k = 0; k < 3; ++k) t.values(i, c++) = f.joint_angle_deg(k, j);
      }
    }
    if (config.expect_com) {
      for (int k = 0; k < 3; ++k) t.values(i, c++) = f.com_position_m(k);
    }
  }
  return t;
}

// the first and last time code of the frames received [ms]: since the start of the recording from MVN (and
// mocap-stream), since midnight from some other senders; both are taken as they are
struct TimeCodes {
  bool any = false;
  std::uint32_t first_ms = 0, last_ms = 0;
  void add(std::uint32_t ms) {
    if (!any) first_ms = ms;
    any = true;
    last_ms = ms;
  }
};

void print_receiver_counts(const mocap::ReceiverCounts& counts, const TimeCodes& time_codes, double span_s) {
  const auto u = [](std::uint64_t n) { return static_cast<unsigned long long>(n); };
  std::printf("datagrams=%llu\naccepted=%llu\nframes=%llu\nframes_dropped=%llu\nrejected=%llu\n",
              u(counts.datagrams), u(counts.accepted), u(counts.frames_completed), u(counts.frames_dropped),
              u(counts.rejected_total()));
  for (std::size_t r = 1; r < mocap::kDatagramStatusCount; ++r) {
    if (counts.rejected[r] > 0) {
      std::printf("rejected_%s=%llu\n", mocap::to_string(static_cast<mocap::DatagramStatus>(r)), u(counts.rejected[r]));
    }
  }
  // which header layouts the accepted datagrams had, e.g. "header_layouts=current,legacy"
  std::string layouts;
  for (std::size_t l = 0; l < mocap::kHeaderLayoutCount; ++l) {
    if (counts.accepted_by_layout[l] == 0) continue;
    if (!layouts.empty()) layouts += ',';
    layouts += mocap::to_string(static_cast<mocap::HeaderLayout>(l));
  }
  std::printf("header_layouts=%s\n", layouts.empty() ? "none" : layouts.c_str());
  for (std::size_t l = 0; l < mocap::kHeaderLayoutCount; ++l) {
    std::printf("accepted_%s_header=%llu\n", mocap::to_string(static_cast<mocap::HeaderLayout>(l)),
                u(counts.accepted_by_layout[l]));
  }
  std::printf("parts_after_frame=%llu\nitems_skipped=%llu\n", u(counts.parts_after_frame),
              u(counts.items_skipped_total()));
  for (std::size_t r = 0; r < mocap::kSkippedItemCount; ++r) {
    if (counts.items_skipped[r] > 0) {
      std::printf("items_skipped_%s=%llu\n", mocap::to_string(static_cast<mocap::SkippedItem>(r)),
                  u(counts.items_skipped[r]));
    }
  }
  std::printf("logs_suppressed=%llu\n", u(counts.logs_suppressed));
  if (time_codes.any) {
    std::printf("time_code_first_ms=%u\ntime_code_last_ms=%u\n", time_codes.first_ms, time_codes.last_ms);
  }
  const double rate = counts.frames_completed > 1 && span_s > 0.0
                          ? static_cast<double>(counts.frames_completed - 1) / span_s
                          : 0.0;
  std::printf("span_s=%.3f\nframe_rate_hz=%.3f\n", span_s, rate);
}

}  // namespace

void register_mocap_stream(CLI::App& app) {
  struct Args {
    std::string recording, joints, to = "127.0.0.1:9763", bind = "0.0.0.0:0";
    std::string layout = "current";
    double rate_hz = 60.0, speed = 1.0;
    bool loop = false, quiet = false;
    long long frames = -1;
    int character = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "mocap-stream",
      "play an Xsens MVN recording (a pN.csv segment export) in real time as MVN network-streaming datagrams\n"
      "(MXTP02 pose per frame, MXTP20 joint angles with --joints; no MXTP24: the exports hold no centre of mass)\n"
      "to a UDP address, as MVN's network streamer would. The time code is ms since the start of the recording.\n"
      "Prints progress and a summary (frames, datagrams, bytes, achieved rate). Ctrl-C stops.");
  cmd->add_option("recording", a->recording, "segment export pN.csv (23 segments x 7 columns, no header)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--to", a->to, "destination a.b.c.d:port (MVN's default port is 9763)")->capture_default_str();
  cmd->add_option("--rate-hz", a->rate_hz, "sampling rate of the recording")
      ->check(rate_hz(false))
      ->capture_default_str();
  cmd->add_option("--speed", a->speed, "playback speed, x real time")
      ->check(CLI::Range(0.001, 10000.0))
      ->capture_default_str();
  cmd->add_flag("--loop", a->loop, "start over at the end (sample counter and time code keep increasing)");
  cmd->add_option("--joints", a->joints, "joint-angle export N.csv of the same take (22 joints x 3), mapped onto "
                                         "the segment frames by normalised time")
      ->check(CLI::ExistingFile);
  cmd->add_option("--frames", a->frames, "stop after this many frames (default: the recording, or forever with "
                                         "--loop)");
  cmd->add_option("--character", a->character, "character ID of the header")
      ->check(CLI::Range(0, 255))
      ->capture_default_str();
  cmd->add_option("--bind", a->bind, "local address to send from")->capture_default_str();
  cmd->add_option("--mvn-layout", a->layout,
                  "datagram layout, to test a receiver against other MVN versions: current (one datagram per\n"
                  "message), legacy-header (pre-2019: header bytes 17-23 zero), ergonomic-joints (MXTP20 with 28\n"
                  "items), finger-part (MXTP02 then a second datagram of 40 finger segments), mixed (frame by\n"
                  "frame, each of these and all at once)")
      ->check(CLI::IsMember({"current", "legacy-header", "ergonomic-joints", "finger-part", "mixed"}))
      ->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "no progress lines");
  cmd->callback([a] {
    const net::Endpoint to = endpoint_option("--to", a->to);
    const net::Endpoint local = endpoint_option("--bind", a->bind);
    const mocap::Recording recording = mocap::load_recording(a->recording, a->rate_hz, a->joints);
    net::UdpSocket socket(local);
    mocap::StreamOptions options;
    options.speed = a->speed;
    options.loop = a->loop;
    options.max_frames = a->frames;
    options.character_id = static_cast<std::uint8_t>(a->character);
    options.layout = *mocap::parse_stream_layout(a->layout);  // checked by IsMember
    std::fprintf(stderr, "mocap-stream: %s (%d frames, %.2f s%s) to %s at %g Hz x %g%s, %s layout\n",
                 a->recording.c_str(), recording.n_frames(), recording.duration_s(),
                 recording.has_joint_angles() ? ", joint angles" : "", to.to_string().c_str(), a->rate_hz, a->speed,
                 a->loop ? ", looping" : "", a->layout.c_str());
    install_stop_handler();
    mocap::MonotonicClock clock;
    const auto progress = [&](const mocap::StreamStats& s) {
      if (a->quiet) return;
      std::fprintf(stderr, "mocap-stream: %7.1f s  %8lld frames  %9lld datagrams  %7.2f Hz\n", s.elapsed_s,
                   static_cast<long long>(s.frames), static_cast<long long>(s.datagrams), s.achieved_rate_hz());
    };
    const mocap::StreamStats s = mocap::stream_recording(recording, options, socket, to, clock, &g_stop, progress);
    std::printf("frames=%lld\ndatagrams=%lld\nbytes=%lld\nelapsed_s=%.3f\ntarget_rate_hz=%.3f\n"
                "achieved_rate_hz=%.3f\ndatagrams_per_s=%.1f\nlate_frames=%lld\nmax_lateness_ms=%.3f\n",
                static_cast<long long>(s.frames), static_cast<long long>(s.datagrams),
                static_cast<long long>(s.bytes), s.elapsed_s, a->rate_hz * a->speed, s.achieved_rate_hz(),
                s.datagrams_per_s(), static_cast<long long>(s.late_frames), s.max_lateness_s * 1e3);
    if (s.invalid_frames > 0) std::printf("invalid_frames=%lld\n", static_cast<long long>(s.invalid_frames));
  });
}

void register_mocap_receive(CLI::App& app) {
  struct Args {
    int port = mocap::kDefaultMvnPort;
    std::string bind = "0.0.0.0", out;
    long long count = 0;
    double timeout_s = 0.0;
    int character = 0, max_logs_per_s = 5, receive_buffer_bytes = 4 << 20;
    bool expect_joints = false, expect_com = false, quiet = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "mocap-receive",
      "receive Xsens MVN network-streaming datagrams (from MVN or 'prescient mocap-stream'), assemble them into\n"
      "body frames and report what arrived: frames, datagrams accepted and rejected by reason, frame rate.\n"
      "Ctrl-C stops.");
  cmd->add_option("--port", a->port, "UDP port to listen on")->required()->check(CLI::Range(0, 65535));
  cmd->add_option("--bind", a->bind, "local IPv4 address to listen on")->capture_default_str();
  cmd->add_option("--count", a->count, "stop after this many frames (0: until Ctrl-C or --timeout)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--timeout", a->timeout_s, "stop after this many seconds without a datagram (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--out", a->out, "write the frames as CSV (time = receive time since the first frame [s], "
                                   "sample_counter, time_code_ms, then 161 segment columns; kept in memory until "
                                   "the end, about 2 kB per frame)");
  cmd->add_option("--character", a->character, "character ID to receive")
      ->check(CLI::Range(0, 255))
      ->capture_default_str();
  cmd->add_flag("--expect-joints", a->expect_joints, "assemble MXTP20 joint angles too (a frame waits for them)");
  cmd->add_flag("--expect-com", a->expect_com, "assemble MXTP24 centre of mass too (a frame waits for it)");
  cmd->add_option("--max-logs-per-s", a->max_logs_per_s, "rejected datagrams logged per second at most")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--receive-buffer", a->receive_buffer_bytes, "kernel receive buffer to ask for [bytes]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "no progress lines");
  cmd->callback([a] {
    const std::optional<std::uint32_t> address = net::parse_ipv4(a->bind);
    if (!address) throw core::InputError("--bind", "expected an IPv4 address a.b.c.d, got '" + a->bind + "'");
    mocap::ReceiverConfig config;
    config.character_id = static_cast<std::uint8_t>(a->character);
    config.expect_joint_angles = a->expect_joints;
    config.expect_com = a->expect_com;
    config.max_logs_per_s = a->max_logs_per_s;
    mocap::MvnReceiver receiver(config);
    net::UdpSocket socket(net::Endpoint{*address, static_cast<std::uint16_t>(a->port)});
    const int granted = socket.set_receive_buffer_bytes(a->receive_buffer_bytes);
    std::fprintf(stderr, "mocap-receive: listening on %s (receive buffer %d bytes)\n",
                 socket.local_endpoint().to_string().c_str(), granted);
    install_stop_handler();

    // one byte more than the largest valid datagram, so that an oversized one is seen as such
    std::vector<std::uint8_t> buffer(mocap::kMaxDatagramBytes + 1);
    std::vector<mocap::BodyFrame> frames;
    std::vector<double> receive_s;
    mocap::BodyFrame frame;
    TimeCodes time_codes;
    double first_s = -1.0, last_s = -1.0, last_datagram_s = monotonic_s(), last_progress_s = monotonic_s();
    while (!g_stop.load() && (a->count <= 0 || static_cast<long long>(receiver.counts().frames_completed) < a->count)) {
      const net::Received r = socket.receive(buffer, std::chrono::milliseconds(200));
      const double now = monotonic_s();
      if (r.ok()) {
        last_datagram_s = now;
        const mocap::PushResult result =
            receiver.push(std::span<const std::uint8_t>(buffer.data(), r.size_bytes), now, frame);
        if (result.frame_ready) {
          time_codes.add(frame.time_code_ms);
          if (first_s < 0.0) first_s = now;
          last_s = now;
          if (!a->out.empty()) {
            frames.push_back(frame);
            receive_s.push_back(now);
          }
        }
      } else if (a->timeout_s > 0.0 && now - last_datagram_s >= a->timeout_s) {
        std::fprintf(stderr, "mocap-receive: nothing for %.1f s, stopping\n", a->timeout_s);
        break;
      }
      if (!a->quiet && now - last_progress_s >= 1.0) {
        last_progress_s = now;
        const mocap::ReceiverCounts& c = receiver.counts();
        std::fprintf(stderr, "mocap-receive: %8llu frames  %9llu datagrams  %7llu rejected\n",
                     static_cast<unsigned long long>(c.frames_completed),
                     static_cast<unsigned long long>(c.datagrams),
                     static_cast<unsigned long long>(c.rejected_total()));
      }
    }
    print_receiver_counts(receiver.counts(), time_codes, first_s >= 0.0 ? last_s - first_s : 0.0);
    if (!a->out.empty()) {
      if (frames.empty()) throw core::InputError(a->out, "no frame received, nothing written");
      io::write_csv(a->out, frames_to_trajectory(a->out, frames, receive_s, config));
      std::fprintf(stderr, "wrote %s (%zu frames)\n", a->out.c_str(), frames.size());
    }
  });
}

}  // namespace prescient::cli
