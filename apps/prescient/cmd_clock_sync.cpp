// apps/prescient/cmd_clock_sync.cpp: `prescient clock-sync` — serve or probe the link's NTP-style clock sync.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "commands.hpp"
#include "options.hpp"
#include "prescient/core/error.hpp"
#include "prescient/net/clock_sync.hpp"

namespace prescient::cli {
namespace {

std::atomic<bool> g_sync_stop{false};

void on_sync_stop(int) { g_sync_stop.store(true); }

}  // namespace

void register_clock_sync(CLI::App& app) {
  struct Args {
    int serve_port = -1;
    std::string to, bind = "127.0.0.1:0", key_file;
    double offset_s = 0.0, drift_ppm = 0.0, rate_hz = 20.0, duration_s = 5.0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "clock-sync",
      "the link's NTP-style clock synchronisation (four time stamps per exchange; offset and drift fitted through\n"
      "the lowest-delay samples). --serve PORT answers requests with this machine's steady clock until Ctrl-C;\n"
      "--to ADDR probes a server at --rate-hz for --duration s and prints the estimate each second. --offset and\n"
      "--drift-ppm skew the probing side's clock (to see the estimate find them): against a server on the same\n"
      "machine the printed error is the estimate's true error.\n"
      "example: prescient clock-sync --serve 9100 &  prescient clock-sync --to 127.0.0.1:9100 --offset 5 "
      "--drift-ppm 100");
  auto* serve = cmd->add_option("--serve", a->serve_port, "answer requests on this UDP port (127.0.0.1; see --bind)")
                    ->check(CLI::Range(0, 65535));
  cmd->add_option("--to", a->to, "probe the server at a.b.c.d:PORT")->excludes(serve);
  cmd->add_option("--bind", a->bind, "local address a.b.c.d:PORT (with --serve, the port is --serve's)")
      ->capture_default_str();
  cmd->add_option("--offset", a->offset_s, "probing side: add this offset to the local clock [s]")
      ->capture_default_str();
  cmd->add_option("--drift-ppm", a->drift_ppm, "probing side: make the local clock run this much fast [ppm]")
      ->check(CLI::Range(-10000.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--rate-hz", a->rate_hz, "exchanges per second")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "probe for this long [s]")
      ->check(CLI::Range(0.1, 86400.0))
      ->capture_default_str();
  cmd->add_option("--key", a->key_file, "pre-shared key file: requests and responses carry an HMAC-SHA256")
      ->check(CLI::ExistingFile);
  cmd->callback([a] {
    if (a->serve_port < 0 && a->to.empty()) throw CLI::ValidationError("clock-sync", "give --serve PORT or --to ADDR");
    std::optional<net::HmacKey> key;
    if (!a->key_file.empty()) key.emplace(net::load_hmac_key(a->key_file));
    net::HmacKey* key_ptr = key ? &*key : nullptr;
    net::Endpoint local = endpoint_option("--bind", a->bind);
    struct sigaction action {};
    action.sa_handler = on_sync_stop;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    net::SteadyClock steady;
    if (a->serve_port >= 0) {
      local.port = static_cast<std::uint16_t>(a->serve_port);
      net::UdpSocket socket(local);
      std::fprintf(stderr, "clock-sync: serving on %s%s\n", socket.local_endpoint().to_string().c_str(),
                   key_ptr ? " (HMAC)" : "");
      const std::uint64_t answered = net::serve_clock_sync(socket, steady, key_ptr, g_sync_stop);
      std::printf("answered=%llu\n", static_cast<unsigned long long>(answered));
      return;
    }
    const net::Endpoint server = endpoint_option("--to", a->to, true);
    net::SkewedClock clock(steady, std::llround(a->offset_s * 1e9), a->drift_ppm);
    net::UdpSocket socket(local);
    net::ClockSyncClient client(clock, key_ptr);
    const auto period = std::chrono::nanoseconds(std::llround(1e9 / a->rate_hz));
    const auto start = std::chrono::steady_clock::now();
    auto next = start;
    auto next_print = start + std::chrono::seconds(1);
    int exchanges = 0, samples = 0;
    const auto error_ms = [&] {
      const std::int64_t now = steady.now_ns();
      return double(client.mapping().to_remote(clock.at_base(now)) - now) * 1e-6;
    };
    const auto duration = std::chrono::duration<double>(a->duration_s);
    while (!g_sync_stop.load() && std::chrono::steady_clock::now() - start < duration) {
      ++exchanges;
      if (client.exchange(socket, server, std::chrono::milliseconds(500))) ++samples;
      if (std::chrono::steady_clock::now() >= next_print && samples > 0) {
        next_print += std::chrono::seconds(1);
        const net::ClockMapping& m = client.mapping();
        std::fprintf(stderr,
                     "clock-sync: %3d samples  offset %+.6f s  drift %+8.2f ppm  min delay %.3f ms  "
                     "error %+.4f ms\n",
                     samples, m.offset_ns * 1e-9, m.drift * 1e6, double(client.estimator().min_delay_ns()) * 1e-6,
                     error_ms());
      }
      next += period;
      std::this_thread::sleep_until(next);
    }
    if (samples == 0) throw std::runtime_error("clock-sync: no answer from " + server.to_string());
    const net::ClockMapping& m = client.mapping();
    std::printf("exchanges=%d\nsamples=%d\nrejected=%llu\noffset_s=%.9f\ndrift_ppm=%.3f\nmin_delay_ms=%.4f\n"
                "residual_rms_ms=%.4f\nerror_vs_injected_ms=%.4f\n",
                exchanges, samples, static_cast<unsigned long long>(client.rejected()), m.offset_ns * 1e-9,
                m.drift * 1e6, double(client.estimator().min_delay_ns()) * 1e-6,
                client.estimator().residual_rms_ns() * 1e-6, error_ms());
  });
}

}  // namespace prescient::cli
