// apps/prescient/cmd_relay.cpp: `prescient relay` — the user-space link emulator between operator and robot.
#include <signal.h>

#include <atomic>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/io/csv.hpp"
#include "prescient/core/error.hpp"
#include "prescient/net/relay.hpp"

namespace prescient::cli {
namespace {

std::atomic<bool> g_relay_stop{false};

void on_relay_stop(int) { g_relay_stop.store(true); }

// "START:LEN" in seconds, both finite and >= 0, LEN > 0
net::Outage outage_option(const std::string& text) {
  const std::size_t colon = text.find(':');
  const auto number = [&](std::string_view s, double& v) {
    const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), v);
    return error == std::errc() && end == s.data() + s.size() && std::isfinite(v);
  };
  net::Outage o;
  if (colon == std::string::npos || !number(std::string_view(text).substr(0, colon), o.start_s) ||
      !number(std::string_view(text).substr(colon + 1), o.length_s) || o.start_s < 0.0 || o.length_s <= 0.0) {
    throw core::InputError("--outage", "expected START:LEN in seconds (START >= 0, LEN > 0), got '" + text + "'");
  }
  return o;
}

void print_direction(const char* name, const net::DirectionReport& d) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("%s_received=%llu\n%s_sent=%llu\n%s_lost=%llu\n%s_duplicated=%llu\n%s_outage_dropped=%llu\n"
              "%s_reordered=%llu\n%s_sync_packets=%llu\n",
              name, u(d.received), name, u(d.sent), name, u(d.lost), name, u(d.duplicated), name,
              u(d.outage_dropped), name, u(d.reordered), name, u(d.sync_packets));
  if (d.forged > 0) std::printf("%s_forged=%llu\n", name, u(d.forged));
  if (d.oversized + d.pool_full + d.no_destination + d.send_errors > 0) {
    std::printf("%s_oversized=%llu\n%s_pool_full=%llu\n%s_no_destination=%llu\n%s_send_errors=%llu\n", name,
                u(d.oversized), name, u(d.pool_full), name, u(d.no_destination), name, u(d.send_errors));
  }
  if (d.delay_s.count > 0) {
    std::printf("%s_delay_mean_ms=%.3f\n%s_delay_std_ms=%.3f\n%s_release_late_mean_ms=%.3f\n"
                "%s_release_late_max_ms=%.3f\n",
                name, d.delay_s.mean * 1e3, name, d.delay_s.std() * 1e3, name, d.release_late_s.mean * 1e3, name,
                d.release_late_s.max * 1e3);
  }
}

}  // namespace

void register_relay(CLI::App& app) {
  struct Args {
    std::string listen_op = "0", to_robot, listen_robot = "0", to_op, report, trace;
    double tau_f_s = 0.75, sigma_s = -1.0, loss = 0.0, dup = 0.0, tau_b_s = -1.0, duration_s = 0.0, forge_hz = 0.0;
    std::vector<std::string> outages;
    std::uint64_t seed = 1;
    bool delay_sync = false, quiet = false;
    int pool = 8192, max_datagram = 2048;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "relay",
      "a user-space network emulator between operator and robot on UDP (the paper's netem link, Appendix III-B):\n"
      "forward packets (operator -> robot) are delayed by tau_f,D + N(0, sigma) (S5, S6), lost, duplicated and\n"
      "reordered by the jitter itself; the backward stream (robot -> operator) is delayed by a constant tau_b\n"
      "(S7). Outage windows cut both ways. Clock-sync packets cross undelayed (see --delay-sync). Seeded: the n-th\n"
      "forward packet's fate depends only on --seed and n. Forward packets leave from the --listen-robot socket\n"
      "and backward ones from the --listen-op socket, so operator and robot talk to the relay as to each other.\n"
      "Prints the bound ports at start, progress each second, and a summary; --report writes the JSON report.\n"
      "Ctrl-C stops (packets in flight are still delivered).\n"
      "example: prescient relay --listen-op 9001 --to-robot 127.0.0.1:9002 --listen-robot 9003 --tau-f 0.75");
  cmd->add_option("--listen-op", a->listen_op, "where the operator sends: PORT (127.0.0.1) or a.b.c.d:PORT; 0 picks "
                                               "a free port")
      ->capture_default_str();
  cmd->add_option("--to-robot", a->to_robot, "the robot's command port a.b.c.d:PORT")->required();
  cmd->add_option("--listen-robot", a->listen_robot, "where the robot sends its state and video: PORT or "
                                                     "a.b.c.d:PORT; 0 picks a free port")
      ->capture_default_str();
  cmd->add_option("--to-op", a->to_op, "the operator's receive port a.b.c.d:PORT (default: the address the "
                                       "operator's packets come from)");
  cmd->add_option("--tau-f", a->tau_f_s, "tau_f,D: deterministic forward delay [s]")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--sigma", a->sigma_s, "forward jitter standard deviation [s] (default 2/15 tau_f,D, S6)")
      ->check(CLI::Range(0.0, 60.0));
  cmd->add_option("--loss", a->loss, "probability that a forward packet is lost")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--dup", a->dup, "probability that a forward packet is delivered twice (own delay each copy)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--tau-b", a->tau_b_s, "constant backward delay [s] (default tau_f,D, S9)")
      ->check(CLI::Range(0.0, 60.0));
  cmd->add_option("--outage", a->outages, "START:LEN [s after the relay starts]: the link is down both ways "
                                          "(repeatable)");
  cmd->add_option("--forge-rate", a->forge_hz, "inject this many forged command packets per second towards the "
                                               "robot (HMAC under random keys, sequences just ahead of the real "
                                               "ones): the robot must reject them all")
      ->check(CLI::Range(0.0, 100000.0))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "seed of the delay, loss and duplicate draws")->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "stop after this many seconds (0: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--delay-sync", a->delay_sync, "delay and drop clock-sync packets like the others (by default they "
                                               "cross at once: an asymmetric delay biases the sync by half of it)");
  cmd->add_option("--max-in-flight", a->pool, "datagrams held at most; more are counted and dropped")
      ->check(CLI::Range(16, 1 << 20))
      ->capture_default_str();
  cmd->add_option("--max-datagram", a->max_datagram, "largest datagram relayed [bytes]; longer ones are counted "
                                                     "and dropped")
      ->check(CLI::Range(64, 65507))
      ->capture_default_str();
  cmd->add_option("--report", a->report, "write the JSON report (configuration, counts, delay statistics) here");
  cmd->add_option("--trace", a->trace, "write every datagram's fate as CSV here (direction, arrival_index, kind, "
                                       "sequence, bytes, fate, received_s, release_s, sent_s)");
  cmd->add_flag("--quiet", a->quiet, "no progress lines");
  cmd->callback([a] {
    net::RelayConfig config;
    config.listen_operator = listen_option("--listen-op", a->listen_op);
    config.to_robot = endpoint_option("--to-robot", a->to_robot, true);
    config.listen_robot = listen_option("--listen-robot", a->listen_robot);
    if (!a->to_op.empty()) config.to_operator = endpoint_option("--to-op", a->to_op, true);
    config.link.forward_delay_s = a->tau_f_s;
    config.link.forward_jitter_s = a->sigma_s >= 0.0 ? a->sigma_s : 2.0 / 15.0 * a->tau_f_s;
    config.link.loss = a->loss;
    config.link.duplicate = a->dup;
    config.link.backward_delay_s = a->tau_b_s >= 0.0 ? a->tau_b_s : a->tau_f_s;
    for (const std::string& o : a->outages) config.link.outages.push_back(outage_option(o));
    config.link.delay_sync = a->delay_sync;
    config.link.seed = a->seed;
    config.link.forge_rate_hz = a->forge_hz;
    config.pool_slots = a->pool;
    config.trace_path = a->trace;
    config.slot_bytes = static_cast<std::size_t>(a->max_datagram);
    net::Relay relay(config);
    std::fprintf(stderr,
                 "relay: operator -> %s -> robot %s, robot -> %s -> operator %s\n"
                 "relay: tau_f,D %.3f s, sigma %.4f s, loss %.3f, dup %.3f, tau_b %.3f s, %zu outage(s), seed %llu\n",
                 relay.operator_endpoint().to_string().c_str(), config.to_robot.to_string().c_str(),
                 relay.robot_endpoint().to_string().c_str(),
                 config.to_operator.port != 0 ? config.to_operator.to_string().c_str() : "(learned)",
                 config.link.forward_delay_s, config.link.forward_jitter_s, config.link.loss, config.link.duplicate,
                 config.link.backward_delay_s, config.link.outages.size(),
                 static_cast<unsigned long long>(config.link.seed));
    struct sigaction action {};
    action.sa_handler = on_relay_stop;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    const auto progress = [&](const net::RelayReport& r) {
      if (a->quiet) return;
      std::fprintf(stderr, "relay: %7.1f s  forward %8llu in %8llu out  backward %8llu in %8llu out\n", r.elapsed_s,
                   static_cast<unsigned long long>(r.forward.received), static_cast<unsigned long long>(r.forward.sent),
                   static_cast<unsigned long long>(r.backward.received),
                   static_cast<unsigned long long>(r.backward.sent));
    };
    relay.run(g_relay_stop, a->duration_s, true, progress);
    const net::RelayReport& r = relay.report();
    std::printf("elapsed_s=%.3f\nmax_in_flight=%llu\n", r.elapsed_s, static_cast<unsigned long long>(r.max_in_flight));
    print_direction("forward", r.forward);
    print_direction("backward", r.backward);
    if (!a->report.empty()) {
      nlohmann::json j = net::to_json(r, config);
      j["config"]["listen_operator"] = relay.operator_endpoint().to_string();
      j["config"]["listen_robot"] = relay.robot_endpoint().to_string();
      core::write_file_atomic(a->report, j.dump(2) + "\n");
      std::fprintf(stderr, "wrote %s\n", a->report.c_str());
    }
  });
}

}  // namespace prescient::cli
