// apps/prescient/cmd_operator.cpp: `prescient operator` — the operator process: a schedule of motions (or a live
// Xsens stream) sent to the robot through the relay at 100 Hz, the robot's state shown through the jitter buffer.
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/dataset.hpp"
#include "prescient/core/error.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/net/udp_socket.hpp"
#include "prescient/retarget/retarget.hpp"
#include "prescient/runtime/operator_node.hpp"
#include "prescient/runtime/operator_view.hpp"

namespace prescient::cli {
namespace {

std::atomic<bool> g_operator_stop{false};

void on_operator_stop(int) { g_operator_stop.store(true); }

}  // namespace

void register_operator(CLI::App& app) {
  struct Args {
    std::vector<std::string> inputs, motions;
    std::string relay = "127.0.0.1:" + std::to_string(runtime::kRelayOperatorPort);
    std::string listen = "127.0.0.1:" + std::to_string(runtime::kOperatorPort);
    std::string key_file, key_hex, mvn_listen, out = "out/operator", video_out;
    bool retarget = false, quiet = false;
    int max_motions = 0;
    double rate_hz = 0.0, reposition_s = 1.5, rest_before_s = 1.5, rest_after_s = 1.5, lead_s = 3.0, tail_s = 3.0;
    double jitter_buffer_s = 0.1, backward_delay_s = 0.75, report_s = 0.5, sync_hz = 5.0;
    double live_duration_s = 0.0, mvn_timeout_s = 2.0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "operator",
      "the operator process of the teleoperation link (issue 6): sends a schedule of motions as commands at 100 Hz\n"
      "to the relay (--relay), receives the robot's state, video and clock-sync packets on its socket (--listen),\n"
      "plays the states out through a fixed jitter buffer (tau_b,D + d after their robot stamp mapped to this\n"
      "clock) and tells the robot tau_b,D + d in a link report every 0.5 s. The schedule: --lead-s of the first\n"
      "sample, then per motion a min-jerk reposition (--reposition-s), a rest on its first sample, the motion\n"
      "resampled to 100 Hz, a rest on its last sample; then --tail-s holding the last sample while the last states\n"
      "come back. Inputs are datasets (a task folder, a folder of task folders, an index.csv): the paper's robot\n"
      "layout and plain CSVs are commanded as they are, Xsens recordings (pN.csv) with --retarget. --mvn-listen\n"
      "takes a live Xsens MVN stream instead (e.g. from 'prescient mocap-stream'), retargeted frame by frame.\n"
      "Writes OUT/operator_log.csv (one row per state shown) and OUT/operator_summary.json at the end, or on\n"
      "Ctrl-C. Progress on stderr once a second.\n"
      "example: prescient operator data/generated/multiple_tasks/test/robot --max-motions 3 --out out/op");
  cmd->add_option("inputs", a->inputs, "datasets whose motions make the schedule (in order)");
  cmd->add_flag("--retarget", a->retarget, "the inputs are Xsens segment exports (pN.csv): retarget them to robot "
                                           "references first (what 'prescient retarget' does)");
  cmd->add_option("--rate-hz", a->rate_hz, "sampling rate of headerless recordings (default: the layout's own, "
                                           "Xsens 60 Hz, paper 100 Hz)")
      ->check(rate_hz(true));
  cmd->add_option("--motions", a->motions, "the motions to play, in this order: task/id or id, comma separated")
      ->delimiter(',');
  cmd->add_option("--max-motions", a->max_motions, "play only the first N motions (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  auto* live = cmd->add_option("--mvn-listen", a->mvn_listen, "live input: receive an Xsens MVN stream at "
                                                             "a.b.c.d:PORT and retarget each frame");
  cmd->add_option("--duration", a->live_duration_s, "live input: stop this long after the first frame [s] (0: at "
                                                    "Ctrl-C or --mvn-timeout)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--mvn-timeout", a->mvn_timeout_s, "live input: stop when no frame came for this long [s]")
      ->check(CLI::Range(0.05, 3600.0))
      ->capture_default_str();
  cmd->add_option("--lead-s", a->lead_s, "the first sample held before the first motion [s] (the robot engages, "
                                         "the clocks sync)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--reposition-s", a->reposition_s, "min-jerk from the current command to a motion's first sample "
                                                     "[s]")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--rest-before-s", a->rest_before_s, "a motion's first sample held before it [s]")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--rest-after-s", a->rest_after_s, "a motion's last sample held after it [s]")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--tail-s", a->tail_s, "after the schedule (or the live stream): the last command held while the "
                                         "last states come back [s]")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--relay", a->relay, "where commands, link reports and sync requests go: the relay's operator "
                                       "side a.b.c.d:PORT")
      ->capture_default_str();
  cmd->add_option("--listen", a->listen, "this process's socket a.b.c.d:PORT (0: ephemeral)")->capture_default_str();
  auto* key_file = cmd->add_option("--key-file", a->key_file, "pre-shared key file: every packet carries an "
                                                              "HMAC-SHA256 and untagged or wrongly tagged ones are "
                                                              "dropped");
  cmd->add_option("--key", a->key_hex, "the pre-shared key as hex digits (instead of --key-file)")->excludes(key_file);
  cmd->add_option("--jitter-buffer-s", a->jitter_buffer_s, "d: how long past tau_b,D a state may arrive and still be "
                                                           "shown [s]")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--backward-delay-s", a->backward_delay_s, "tau_b,D: the relay's backward delay [s]")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--link-report-s", a->report_s, "period of the link reports to the robot [s]")
      ->check(CLI::Range(0.01, 60.0))
      ->capture_default_str();
  cmd->add_option("--sync-hz", a->sync_hz, "clock-sync requests per second toward the robot (20 Hz until 8 "
                                           "samples)")
      ->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  cmd->add_option("-o,--out", a->out, "output folder (operator_log.csv, operator_summary.json)")->capture_default_str();
  cmd->add_option("--video-out", a->video_out, "record the operator's view (its pose next to the robot's cameras as "
                 "they arrive, RTP/VP8 behind a jitter buffer of --jitter-buffer-s) to this WebM file; the frames "
                 "shown go to OUT/operator_frames.csv");
  cmd->add_flag("--quiet", a->quiet, "no progress lines");
  (void)live;
  cmd->callback([a] {
    runtime::OperatorConfig config;
    config.relay = endpoint_option("--relay", a->relay, true);
    config.listen = endpoint_option("--listen", a->listen, false);
    config.tail_s = a->tail_s;
    config.jitter_buffer_s = a->jitter_buffer_s;
    config.backward_delay_s = a->backward_delay_s;
    config.link_report_period_s = a->report_s;
    config.sync_rate_hz = a->sync_hz;
    config.progress = !a->quiet;
    if (!a->key_file.empty()) config.key = net::read_hmac_key_bytes(a->key_file);
    if (!a->key_hex.empty()) config.key = runtime::parse_hex_key("--key", a->key_hex);

    runtime::Schedule schedule;
    if (!a->mvn_listen.empty()) {
      if (!a->inputs.empty()) throw core::InputError("--mvn-listen", "give either datasets or --mvn-listen, not both");
      runtime::LiveMvnConfig lc;
      lc.listen = endpoint_option("--mvn-listen", a->mvn_listen, false);
      lc.duration_s = a->live_duration_s;
      lc.timeout_s = a->mvn_timeout_s;
      config.live = lc;
    } else {
      if (a->inputs.empty()) throw core::InputError("operator", "no input: give datasets or --mvn-listen");
      std::vector<core::Motion> motions;
      io::LoadOptions options;
      options.rate_hz = a->rate_hz;
      const retarget::RetargetModel model =
          a->retarget ? retarget::make_retarget_model(retarget::load_default_robot_home()) : retarget::RetargetModel{};
      for (const std::string& input : a->inputs) {
        std::error_code ec;
        if (!std::filesystem::exists(input, ec)) throw core::InputError(input, "not found");
        std::vector<core::Motion> loaded = a->retarget ? retarget::load_retargeted_dataset(model, input, options)
                                                       : io::load_dataset(input, options);
        for (core::Motion& m : loaded) motions.push_back(std::move(m));
      }
      motions = runtime::select_motions(std::move(motions), a->motions, a->max_motions);
      runtime::ScheduleConfig sc;
      sc.lead_s = a->lead_s;
      sc.reposition_s = a->reposition_s;
      sc.rest_before_s = a->rest_before_s;
      sc.rest_after_s = a->rest_after_s;
      sc.tail_s = a->tail_s;
      schedule = runtime::build_schedule(motions, sc);
    }
    // a socket that cannot be bound (address not on this machine, port in use) is bad input, like a malformed one
    std::unique_ptr<runtime::OperatorNode> node_ptr;
    std::unique_ptr<runtime::OperatorView> view;
    if (!a->video_out.empty()) {
      std::filesystem::create_directories(a->out);
      runtime::OperatorViewConfig vc;
      vc.video_path = a->video_out;
      vc.frames_csv = (std::filesystem::path(a->out) / "operator_frames.csv").string();
      vc.latency_ms = static_cast<int>(std::lround(a->jitter_buffer_s * 1000.0));
      const std::vector<std::string> names = config.live ? retarget::reference_signal_names() : schedule.names;
      // the node exists before any frame arrives (frames come through its receive thread)
      view = std::make_unique<runtime::OperatorView>(vc, names, [&node_ptr](std::span<double> out) {
        return node_ptr ? node_ptr->current_command(out) : 0;
      });
    }
    try {
      node_ptr = std::make_unique<runtime::OperatorNode>(config, std::move(schedule), view.get());
    } catch (const std::system_error& e) {
      throw core::InputError(config.live ? "--listen / --mvn-listen" : "--listen", e.what());
    }
    runtime::OperatorNode& node = *node_ptr;
    const runtime::Schedule& s = node.schedule();
    if (config.live) {
      std::fprintf(stderr, "operator: live MVN input on %s, %d signals, to relay %s from %s%s\n",
                   node.mvn_endpoint().to_string().c_str(), s.n_signals(), config.relay.to_string().c_str(),
                   node.local_endpoint().to_string().c_str(), config.key.empty() ? "" : " (HMAC)");
    } else {
      std::fprintf(stderr, "operator: %zu motion(s), %d signals, %.1f s, to relay %s from %s%s\n", s.motions.size(),
                   s.n_signals(), s.n_ticks() / s.rate_hz, config.relay.to_string().c_str(),
                   node.local_endpoint().to_string().c_str(), config.key.empty() ? "" : " (HMAC)");
    }
    struct sigaction action {};
    action.sa_handler = on_operator_stop;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    node.run(g_operator_stop);
    node.write_outputs(a->out);
    if (view) {
      view->finish();
      std::ofstream(std::filesystem::path(a->out) / "operator_view.json") << view->summary().dump(2) << '\n';
    }
    const nlohmann::json j = node.summary();
    std::printf("commands_sent=%llu\nmissed_periods=%llu\nstates_decoded=%llu\nstates_played=%llu\n"
                "states_rejected=%llu\nlate=%llu\nrtp_datagrams=%llu\nlog_rows=%d\n",
                j["commands"]["sent"].get<unsigned long long>(),
                j["commands"]["missed_periods"].get<unsigned long long>(),
                j["states"]["decoded"].get<unsigned long long>(), j["states"]["played"].get<unsigned long long>(),
                j["states"]["rejected_total"].get<unsigned long long>(),
                j["jitter_buffer"]["late"].get<unsigned long long>(),
                j["video"]["rtp_datagrams"].get<unsigned long long>(), node.log().n_rows());
    std::fprintf(stderr, "wrote %s/operator_log.csv and operator_summary.json%s\n", a->out.c_str(),
                 g_operator_stop.load() ? " (stopped)" : "");
  });
}

}  // namespace prescient::cli
