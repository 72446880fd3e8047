// net/relay.hpp: a user-space network emulator between operator and robot (the kernel's netem is not always
// available): forward packets delayed by tau_f,D + N(0, sigma) (S5, S6) with loss, duplication, reordering (by the
// jitter itself) and outage windows; the backward stream delayed by a constant (S7); seeded; counts and a report.
//
//   operator --> [listen_operator]  relay  [listen_robot] --> to_robot      (forward: jittered, lossy)
//   operator <--                    relay                 <-- robot         (backward: constant delay)
// Forward packets leave from the robot-side socket and backward ones from the operator-side socket, so each end
// answers the address it received from. Clock-sync packets (PSYQ / PSYR) cross undelayed and lossless unless
// delay_sync is set (an asymmetric emulated delay would bias the two-way exchange by half its asymmetry); outages
// cut them too. One thread: a timer queue (a min-heap on release time) and ppoll() on both sockets, timeouts in ns.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <queue>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "prescient/core/random.hpp"
#include "prescient/net/jitter_buffer.hpp"
#include "prescient/net/udp_socket.hpp"

namespace prescient::net {

// the link is down over [start_s, start_s + length_s) after the relay starts: everything is dropped both ways
struct Outage {
  double start_s = 0.0;
  double length_s = 0.0;
};

// the emulated link (fixed once the relay is built)
struct LinkConfig {
  double forward_delay_s = 0.75;       // tau_f,D
  double forward_jitter_s = 0.1;       // sigma of the Gaussian jitter (S6: 2/15 tau_f,D by default in the CLI)
  double loss = 0.0;                   // probability that a forward packet is lost
  double duplicate = 0.0;              // probability that a forward packet is delivered twice (own delay each)
  double backward_delay_s = 0.75;      // tau_b: constant
  std::vector<Outage> outages;
  bool delay_sync = false;             // delay clock-sync packets like the rest
  std::uint64_t seed = 1;
  // forged command packets injected towards the robot per second (an attacker on the link): well-formed, tagged
  // with HMAC-SHA256 under a fresh random key each, sequence just above the newest real command seen (so an
  // accepted forgery would also lock real commands out of the replay window), random finite references. Drawn
  // from their own stream: forging does not change the real packets' fates.
  double forge_rate_hz = 0.0;
};

// what happens to one packet
struct Fate {
  int copies = 0;                  // 0 (lost or in an outage), 1, or 2 (duplicated)
  double delay_s[2] = {0.0, 0.0};  // each copy's delay
  bool in_outage = false;
  bool lost = false;
};

// the relay's decisions without sockets: seeded, the n-th forward packet's fate depends only on the seed, n and
// its arrival time (clock-sync packets excluded: they draw nothing unless delay_sync; every forward packet draws
// the same four numbers: loss, delay, duplicate, duplicate's delay;
// a delay below zero is clamped to zero, as in compensate::simulate_link)
class LinkEmulator {
 public:
  explicit LinkEmulator(const LinkConfig& config);
  // a forward packet arriving t_s after the start
  Fate forward(double t_s);
  // a backward packet
  Fate backward(double t_s) const;
  // a clock-sync packet (either way): undelayed unless delay_sync
  Fate sync(double t_s, bool forward_direction);
  bool in_outage(double t_s) const;
  const LinkConfig& config() const { return config_; }

 private:
  LinkConfig config_;
  core::PortableRandom rng_;
};

// the sockets: ports 0 ask for ephemeral ports (read them back with Relay::operator_endpoint / robot_endpoint)
struct RelayConfig {
  Endpoint listen_operator{kLoopbackAddress, 0};
  Endpoint to_robot;
  Endpoint listen_robot{kLoopbackAddress, 0};
  Endpoint to_operator;          // port 0: the source of the latest operator datagram
  LinkConfig link;
  // a CSV of every datagram's fate, written as the relay goes (empty: none): direction, arrival_index, kind
  // (command / state / link_report / sync_request / sync_response / other), sequence (of prescient packets,
  // unverified), bytes, fate (sent / lost / outage / oversized / pool_full / no_destination / send_error),
  // received_s, release_s, sent_s (steady clock since the relay started; start_steady_ns in the JSON report)
  std::string trace_path;
  int pool_slots = 8192;         // datagrams in flight at most
  std::size_t slot_bytes = 2048; // largest datagram relayed; longer ones are counted and dropped
};

// one direction's counts
struct DirectionReport {
  std::uint64_t received = 0;
  std::uint64_t sent = 0;            // copies sent
  std::uint64_t lost = 0;            // dropped by the loss draw
  std::uint64_t duplicated = 0;      // packets sent twice
  std::uint64_t outage_dropped = 0;
  std::uint64_t oversized = 0;       // longer than slot_bytes
  std::uint64_t pool_full = 0;       // dropped: pool_slots in flight
  std::uint64_t no_destination = 0;  // backward, before any operator datagram told where the operator is
  std::uint64_t sync_packets = 0;    // clock-sync packets (undelayed unless delay_sync)
  std::uint64_t reordered = 0;       // copies sent after a copy of a later-arriving packet
  std::uint64_t send_errors = 0;
  std::uint64_t forged = 0;          // forward: forged packets injected (forge_rate_hz)
  RunningStats delay_s;              // drawn delays of the copies sent (sync packets excluded)
  RunningStats release_late_s;       // actual send time - scheduled release time
};

struct RelayReport {
  double elapsed_s = 0.0;
  std::int64_t start_steady_ns = 0;  // the relay's start on this machine's steady clock (CLOCK_MONOTONIC)
  DirectionReport forward, backward;
  std::uint64_t max_in_flight = 0;
};

nlohmann::json to_json(const RelayReport& report, const RelayConfig& config);

class Relay {
 public:
  // binds both sockets (throws std::system_error naming the address when a bind fails)
  explicit Relay(const RelayConfig& config);
  Endpoint operator_endpoint() const { return operator_socket_.local_endpoint(); }
  Endpoint robot_endpoint() const { return robot_socket_.local_endpoint(); }

  // relays until stop is set or duration_s has passed (<= 0: no limit); packets still in flight at the end are
  // sent when flush is set, else dropped. progress, when given, is called about once a second (on this thread,
  // with the report so far). Call once, on one thread; the report is complete when it returns.
  void run(const std::atomic<bool>& stop, double duration_s = 0.0, bool flush = true,
           const std::function<void(const RelayReport&)>& progress = {});
  const RelayReport& report() const { return report_; }
  const RelayConfig& config() const { return config_; }
  // when run() started (steady clock [ns]; outage windows count from it)
  std::int64_t start_ns() const { return start_ns_; }

 private:
  struct InFlight {
    std::int64_t release_ns;
    std::uint64_t order;          // tie-break: FIFO among equal release times
    std::uint64_t arrival_index;  // per direction
    std::int64_t received_ns;
    int slot;
    std::uint32_t size;
    bool forward;
    bool sync;
    bool operator>(const InFlight& o) const {
      return release_ns != o.release_ns ? release_ns > o.release_ns : order > o.order;
    }
  };
  void receive_from(UdpSocket& socket, bool forward, std::int64_t now_ns);
  void schedule(std::span<const std::uint8_t> datagram, bool forward, std::int64_t now_ns);
  void release(const InFlight& item, std::int64_t now_ns);
  void remember_command(std::span<const std::uint8_t> datagram);
  void inject_forged();
  void trace(bool forward, std::uint64_t arrival_index, std::span<const std::uint8_t> datagram, const char* fate,
             std::int64_t received_ns, std::int64_t release_ns, std::int64_t sent_ns);

  RelayConfig config_;
  LinkEmulator link_;
  UdpSocket operator_socket_, robot_socket_;
  Endpoint operator_address_;
  std::vector<std::uint8_t> pool_;  // (pool_slots x slot_bytes)
  std::vector<int> free_slots_;
  std::priority_queue<InFlight, std::vector<InFlight>, std::greater<InFlight>> queue_;
  std::vector<std::uint8_t> scratch_;
  std::int64_t start_ns_ = 0;
  std::uint64_t order_ = 0, arrivals_[2] = {0, 0}, newest_released_[2] = {0, 0};
  bool released_any_[2] = {false, false};
  // forging: its own random stream, and what the newest real command looked like
  core::PortableRandom forge_rng_;
  std::uint64_t last_command_sequence_ = 0;
  std::int64_t last_command_stamp_ns_ = 0;
  int last_command_count_ = 16;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> trace_{nullptr, &std::fclose};
  RelayReport report_;
};

}  // namespace prescient::net
