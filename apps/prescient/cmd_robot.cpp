// apps/prescient/cmd_robot.cpp: `prescient robot` — the robot process of the teleoperation link.
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/core/error.hpp"
#include "prescient/promp/model_io.hpp"
#include "prescient/runtime/robot_node.hpp"

namespace prescient::cli {
namespace {

std::atomic<bool> g_robot_stop{false};
void on_robot_stop(int) { g_robot_stop.store(true); }

}  // namespace

void register_robot(CLI::App& app) {
  struct Args {
    std::string library, listen = "127.0.0.1:" + std::to_string(runtime::kRobotPort),
                         peer = "127.0.0.1:" + std::to_string(runtime::kRelayRobotPort), out = "out/robot";
    std::vector<std::string> train;
    DatasetArgs dataset;
    promp::TrainOptions train_options;
    runtime::RobotNodeConfig node;
    bool delayed = false, no_render = false;
    double backward_delay_s = 0.75, jitter_buffer_s = 0.1;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "robot",
      "the robot process: receives the operator's command packets (HMAC-checked, replay-windowed, stamps mapped\n"
      "through the link's clock sync), runs the compensator (recognition, conditioning, anticipation of\n"
      "tau_f + tau_b, blending, fallback) on its own thread, and at 100 Hz on an absolute schedule the safety\n"
      "supervisor (ramped engagement, hold after --hold-after s without commands, slow return to the home posture\n"
      "after --return-after s), the whole-body QP controller and the MuJoCo plant (1 kHz). Sends the robot's state\n"
      "at 100 Hz and its camera frames back to --peer; tau_b is taken from the operator's link reports (the\n"
      "--backward-delay and --jitter-buffer values only until the first report). Ctrl-C stops it; the report\n"
      "(deadline misses, per-stage times, packet counts, safety) goes to OUT/robot_report.json.\n"
      "example: prescient robot --train data/generated/multiple_tasks/train/robot");
  auto* lib = cmd->add_option("--library", a->library, "task library (JSON, from `prescient train`)")
                  ->check(CLI::ExistingFile);
  cmd->add_option("--train", a->train, "or learn the library at start from these dataset folders")->excludes(lib);
  add_dataset_options(*cmd, a->dataset);
  cmd->add_option("--listen", a->listen, "this process's UDP address")->capture_default_str();
  cmd->add_option("--peer", a->peer, "where state, video and clock-sync requests go (the relay's robot side)")
      ->capture_default_str();
  cmd->add_option("--key", a->node.key_file, "pre-shared key file: only packets with a valid HMAC-SHA256 count")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--delayed", a->delayed, "no compensation: execute the newest received command (the baseline)");
  cmd->add_flag("--anticipate-balance", a->node.tick.anticipate_balance,
                "also take the CoM, waist and leg references from the prediction (by default they follow the\n"
                "delayed command: the predicted squat of a misrecognised motion tipped the simulated robot over)");
  cmd->add_option("--backward-delay", a->backward_delay_s, "tau_b,D until the first link report [s]")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--jitter-buffer", a->jitter_buffer_s, "d until the first link report [s]")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--duration", a->node.duration_s, "stop after this long [s] (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--engage", a->node.tick.engage_s, "ramp to the operator's reference over this long [s]")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
  cmd->add_option("--hold-after", a->node.tick.hold_after_s, "hold when no command arrived for this long [s]")
      ->check(CLI::Range(0.02, 60.0))
      ->capture_default_str();
  cmd->add_option("--return-after", a->node.tick.return_after_s, "return to the home posture after this long [s]")
      ->check(CLI::Range(0.02, 3600.0))
      ->capture_default_str();
  cmd->add_flag("--no-render", a->no_render, "do not render the cameras");
  cmd->add_option("--fps", a->node.frame_rate_hz, "camera frames per second (simulated time)")
      ->check(CLI::Range(1.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--out", a->out, "folder for robot_report.json and robot_log.csv")->capture_default_str();
  cmd->callback([a] {
    const net::Endpoint listen = endpoint_option("--listen", a->listen);
    const net::Endpoint peer = endpoint_option("--peer", a->peer, true);
    if (a->library.empty() && a->train.empty()) throw CLI::ValidationError("robot", "give --library FILE or --train DATASET");
    const promp::TaskLibrary library =
        a->library.empty() ? promp::train(load_all(a->train, a->dataset), a->train_options) : promp::load_library(a->library);
    runtime::RobotNodeConfig cfg = a->node;
    cfg.listen = listen;
    cfg.peer = peer;
    cfg.compensate = !a->delayed;
    cfg.render = !a->no_render;
    cfg.compensator.backward_delay_s = a->backward_delay_s;
    cfg.compensator.jitter_buffer_s = a->jitter_buffer_s;
    std::filesystem::create_directories(a->out);
    cfg.log_path = (std::filesystem::path(a->out) / "robot_log.csv").string();
    runtime::RobotNode node(library, cfg);
    struct sigaction action {};
    action.sa_handler = on_robot_stop;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    std::fprintf(stderr, "robot: %zu tasks, %d signals, listening on %s, sending to %s, %s\n", library.tasks.size(),
                 library.n_signals(), node.local_endpoint().to_string().c_str(), peer.to_string().c_str(),
                 cfg.compensate ? "compensated" : "delayed (no compensation)");
    const runtime::RobotReport report = node.run(g_robot_stop, [](const runtime::RobotReport& r) {
      std::fprintf(stderr, "robot: %6.1f s, commands %llu, deadline misses %llu, frames %llu, tau_b %.3f s%s\n",
                   static_cast<double>(r.ticks) * 0.01, static_cast<unsigned long long>(r.commands_accepted),
                   static_cast<unsigned long long>(r.deadline_misses), static_cast<unsigned long long>(r.frames_rendered),
                   r.tau_b_s, r.fell ? " FELL" : "");
    });
    const std::string path = (std::filesystem::path(a->out) / "robot_report.json").string();
    const std::string tmp = path + ".tmp";
    {
      std::ofstream f(tmp);
      f << report.to_json().dump(2) << '\n';
      if (!f) throw core::InputError(tmp, "cannot write the robot report");
    }
    std::filesystem::rename(tmp, path);
    std::fprintf(stderr, "robot: %llu ticks, %llu deadline misses (%.3f %%), report %s\n",
                 static_cast<unsigned long long>(report.ticks), static_cast<unsigned long long>(report.deadline_misses),
                 report.ticks ? 100.0 * static_cast<double>(report.deadline_misses) / static_cast<double>(report.ticks) : 0.0,
                 path.c_str());
  });
}

}  // namespace prescient::cli
