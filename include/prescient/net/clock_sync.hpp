// net/clock_sync.hpp: NTP-style clock synchronisation on the link: four-time-stamp request/response packets, and a
// robust estimate of the offset and drift between two clocks (a line through the lowest-delay samples).
//
//   client (local clock)            server (remote clock)
//     t1 = now  --- request ------>  t2 = now at receive
//     t4 = now  <-- response ------  t3 = now at send      (t1, t2, t3 echoed; RFC 5905's on-wire exchange)
//   offset = ((t2 - t1) + (t3 - t4)) / 2 at local time (t1 + t4) / 2, round-trip delay = (t4 - t1) - (t3 - t2)
//
// Each side that needs the other's time runs a client: the robot maps operator stamps to its clock for S8
// (tau_f = t_recv - stamp), the operator maps robot stamps to its clock for the jitter buffer. A sample's offset is
// wrong by half the asymmetry of its two legs, so the estimator keeps only the lowest-delay samples of its window
// (queueing spikes make both the delay and the asymmetry large) and fits offset(t) = a + b t through them (b: drift).
// Asymmetric emulated delays bias any two-way exchange: run the exchange on the plain link (the relay passes sync
// packets undelayed by default).
//
// Packets (framing of command_packet.hpp): request "PSYQ" 8 id u64 | 16 t1 i64; response "PSYR" 8 id u64 |
// 16 t1 i64 | 24 t2 i64 | 32 t3 i64 (all [ns]), each with an optional HMAC-SHA256 tag.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/net/udp_socket.hpp"

namespace prescient::net {

// a clock read in nanoseconds (injected: tests run a skewed one, no global time hacks)
class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now_ns() const = 0;
};

// std::chrono::steady_clock (CLOCK_MONOTONIC): each machine's own time line, with an arbitrary origin
class SteadyClock final : public Clock {
 public:
  std::int64_t now_ns() const override;
};

// a clock that runs off another one: base + offset + drift x (base - base at construction)
class SkewedClock final : public Clock {
 public:
  SkewedClock(const Clock& base, std::int64_t offset_ns, double drift_ppm);
  std::int64_t now_ns() const override;
  // the time this clock shows when base shows base_ns (the truth a test compares against)
  std::int64_t at_base(std::int64_t base_ns) const;

 private:
  const Clock& base_;
  std::int64_t offset_ns_;
  double drift_;
  std::int64_t origin_ns_;
};

// local time -> remote time: remote = local + offset_ns + drift x (local - reference_ns)
struct ClockMapping {
  bool valid = false;            // false until the first sample: then both directions are the identity
  std::int64_t reference_ns = 0; // local time the fit is centred on
  double offset_ns = 0.0;        // remote - local at reference_ns
  double drift = 0.0;            // d(remote - local) / d(local), e.g. 1e-4 for 100 ppm

  std::int64_t to_remote(std::int64_t local_ns) const;
  std::int64_t to_local(std::int64_t remote_ns) const;
};

// one exchange's four time stamps [ns]: t1, t4 on the local clock, t2, t3 on the remote clock
struct SyncSample {
  std::int64_t t1_ns = 0, t2_ns = 0, t3_ns = 0, t4_ns = 0;
  // round trip minus the server's hold time
  std::int64_t delay_ns() const { return (t4_ns - t1_ns) - (t3_ns - t2_ns); }
  // remote - local, at local time midpoint_ns()
  double offset_ns() const { return 0.5 * (double(t2_ns - t1_ns) + double(t3_ns - t4_ns)); }
  std::int64_t midpoint_ns() const { return t1_ns + (t4_ns - t1_ns) / 2; }
};

// the estimator's parameters
struct ClockSyncConfig {
  int window = 128;            // samples kept (the newest); at most kMaxWindow
  double keep_fraction = 0.3;  // share of the window, lowest delays first, the fit goes through
  int min_keep = 4;            // ... but at least this many
  double min_span_s = 1.0;     // below this span of kept samples the drift is not fitted (held at 0 or previous)
  static constexpr int kMaxWindow = 1024;
};

// offset and drift from a window of exchanges; fixed storage, no allocation after construction
class ClockSyncEstimator {
 public:
  explicit ClockSyncEstimator(const ClockSyncConfig& config = {});
  // adds an exchange (refused, false, when its stamps are inconsistent: t4 < t1, t3 < t2, or negative delay) and
  // refits the mapping
  bool add(const SyncSample& sample);
  const ClockMapping& mapping() const { return mapping_; }
  // samples in the window
  int size() const { return count_; }
  // the lowest delay in the window and that of the last sample [ns]
  std::int64_t min_delay_ns() const;
  std::int64_t last_delay_ns() const { return last_delay_ns_; }
  // how far the fit's kept samples sit from the line, root mean square [ns]
  double residual_rms_ns() const { return residual_rms_ns_; }

 private:
  void refit();

  ClockSyncConfig config_;
  std::array<SyncSample, ClockSyncConfig::kMaxWindow> ring_{};
  std::array<int, ClockSyncConfig::kMaxWindow> order_{};  // scratch: window indices by delay
  int count_ = 0, next_ = 0;
  std::int64_t last_delay_ns_ = 0;
  double residual_rms_ns_ = 0.0;
  ClockMapping mapping_;
};

inline constexpr std::uint32_t kSyncRequestMagic = wire::magic("PSYQ");
inline constexpr std::uint32_t kSyncResponseMagic = wire::magic("PSYR");
inline constexpr std::size_t kSyncRequestBytes = 24;
inline constexpr std::size_t kSyncResponseBytes = 40;
inline constexpr std::size_t kMaxSyncBytes = kSyncResponseBytes + kHmacBytes;

// the server's side: answers one request datagram received at t2_ns (remote clock), stamping t3 from clock just
// before encoding; returns the response's length (0 when the request was rejected, *status says why)
std::size_t answer_sync_request(std::span<const std::uint8_t> request, std::int64_t t2_ns, const Clock& clock,
                                HmacKey* key, std::span<std::uint8_t> out, PacketStatus* status = nullptr);

// the client's side: stamps requests, checks responses (a response must answer a request it sent, once) and feeds
// the estimator
class ClockSyncClient {
 public:
  ClockSyncClient(const Clock& clock, HmacKey* key, const ClockSyncConfig& config = {});
  // [out] a request stamped t1 = now; returns its length
  std::size_t make_request(std::span<std::uint8_t> out);
  // a response received at t4_ns (local clock): kOk when it was a valid answer to an outstanding request
  PacketStatus on_response(std::span<const std::uint8_t> datagram, std::int64_t t4_ns);
  // one exchange over a socket: request to server, wait up to timeout for its answer (other datagrams are counted
  // as rejected); true when a sample was added
  bool exchange(UdpSocket& socket, const Endpoint& server, std::chrono::milliseconds timeout);

  const ClockMapping& mapping() const { return estimator_.mapping(); }
  const ClockSyncEstimator& estimator() const { return estimator_; }
  std::uint64_t rejected() const { return rejected_; }

 private:
  const Clock& clock_;
  HmacKey* key_;
  ClockSyncEstimator estimator_;
  std::uint64_t next_id_ = 1;
  ReplayWindow answered_;
  std::uint64_t rejected_ = 0;
};

// the server's loop: answers requests on socket until stop is set (polls every poll_ms); returns requests answered
std::uint64_t serve_clock_sync(UdpSocket& socket, const Clock& clock, HmacKey* key, const std::atomic<bool>& stop,
                               int poll_ms = 20);

}  // namespace prescient::net
