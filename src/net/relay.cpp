// net/relay.cpp: the link emulator's draws, the relay's timer queue over ppoll(), and its JSON report.
#include "prescient/net/relay.hpp"

#include <poll.h>
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <system_error>

#include "prescient/core/error.hpp"
#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"

namespace prescient::net {

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

bool is_sync_packet(std::span<const std::uint8_t> datagram) {
  if (datagram.size() < 4) return false;
  const std::uint32_t magic = wire::get_u32(datagram, 0);
  return magic == kSyncRequestMagic || magic == kSyncResponseMagic;
}

nlohmann::json stats_json(const RunningStats& s) {
  return {{"count", s.count}, {"mean_s", s.mean}, {"std_s", s.std()}, {"min_s", s.min}, {"max_s", s.max}};
}

nlohmann::json direction_json(const DirectionReport& d) {
  return {{"received", d.received},         {"sent", d.sent},
          {"lost", d.lost},                 {"duplicated", d.duplicated},
          {"outage_dropped", d.outage_dropped}, {"oversized", d.oversized},
          {"pool_full", d.pool_full},       {"no_destination", d.no_destination},
          {"sync_packets", d.sync_packets}, {"reordered", d.reordered},
          {"send_errors", d.send_errors},   {"forged", d.forged},
          {"delay", stats_json(d.delay_s)},
          {"release_late", stats_json(d.release_late_s)}};
}

}  // namespace

LinkEmulator::LinkEmulator(const LinkConfig& config) : config_(config), rng_(config.seed) {}

bool LinkEmulator::in_outage(double t_s) const {
  return std::any_of(config_.outages.begin(), config_.outages.end(),
                     [&](const Outage& o) { return t_s >= o.start_s && t_s < o.start_s + o.length_s; });
}

Fate LinkEmulator::forward(double t_s) {
  // the same four draws for every packet, whatever its fate
  const double u_loss = rng_.uniform();
  const double delay = std::max(0.0, config_.forward_delay_s + config_.forward_jitter_s * rng_.normal());
  const double u_dup = rng_.uniform();
  const double dup_delay = std::max(0.0, config_.forward_delay_s + config_.forward_jitter_s * rng_.normal());
  Fate fate;
  if (in_outage(t_s)) {
    fate.in_outage = true;
    return fate;
  }
  if (u_loss < config_.loss) {
    fate.lost = true;
    return fate;
  }
  fate.copies = u_dup < config_.duplicate ? 2 : 1;
  fate.delay_s[0] = delay;
  fate.delay_s[1] = dup_delay;
  return fate;
}

Fate LinkEmulator::backward(double t_s) const {
  Fate fate;
  if (in_outage(t_s)) {
    fate.in_outage = true;
    return fate;
  }
  fate.copies = 1;
  fate.delay_s[0] = config_.backward_delay_s;
  return fate;
}

Fate LinkEmulator::sync(double t_s, bool forward_direction) {
  if (config_.delay_sync) return forward_direction ? forward(t_s) : backward(t_s);
  Fate fate;
  fate.in_outage = in_outage(t_s);
  fate.copies = fate.in_outage ? 0 : 1;
  return fate;
}

Relay::Relay(const RelayConfig& config)
    : config_(config),
      link_(config.link),
      operator_socket_(config.listen_operator),
      robot_socket_(config.listen_robot),
      operator_address_(config.to_operator),
      pool_(std::size_t(std::max(config.pool_slots, 1)) * config.slot_bytes),
      scratch_(config.slot_bytes + 1),
      forge_rng_(config.link.seed ^ 0x9e3779b97f4a7c15ULL) {
  config_.pool_slots = std::max(config_.pool_slots, 1);
  free_slots_.reserve(std::size_t(config_.pool_slots));
  for (int i = config_.pool_slots; i-- > 0;) free_slots_.push_back(i);
  std::vector<InFlight> storage;
  storage.reserve(std::size_t(config_.pool_slots));
  queue_ = decltype(queue_)(std::greater<InFlight>(), std::move(storage));
  // a long delay queues many datagrams in the kernel before the relay reads them: ask for room
  operator_socket_.set_receive_buffer_bytes(4 << 20);
  robot_socket_.set_receive_buffer_bytes(4 << 20);
  if (!config_.trace_path.empty()) {
    trace_.reset(std::fopen(config_.trace_path.c_str(), "w"));
    if (!trace_) {
      throw core::InputError(config_.trace_path, std::string("cannot write the trace: ") + std::strerror(errno));
    }
    std::fputs("direction,arrival_index,kind,sequence,bytes,fate,received_s,release_s,sent_s\n", trace_.get());
  }
}

void Relay::trace(bool forward, std::uint64_t arrival_index, std::span<const std::uint8_t> datagram, const char* fate,
                  std::int64_t received_ns, std::int64_t release_ns, std::int64_t sent_ns) {
  if (!trace_) return;
  const char* kind = "other";
  bool has_sequence = datagram.size() >= 16;
  const std::uint32_t magic = datagram.size() >= 4 ? wire::get_u32(datagram, 0) : 0;
  if (magic == kCommandMagic) kind = "command";
  else if (magic == kStateMagic) kind = "state";
  else if (magic == kLinkReportMagic) kind = "link_report";
  else if (magic == kSyncRequestMagic) kind = "sync_request";
  else if (magic == kSyncResponseMagic) kind = "sync_response";
  else has_sequence = false;
  const auto seconds = [&](std::int64_t t) { return double(t - start_ns_) * 1e-9; };
  std::fprintf(trace_.get(), "%s,%llu,%s,", forward ? "forward" : "backward",
               static_cast<unsigned long long>(arrival_index), kind);
  if (has_sequence) std::fprintf(trace_.get(), "%llu", static_cast<unsigned long long>(wire::get_u64(datagram, 8)));
  std::fprintf(trace_.get(), ",%zu,%s,%.6f,", datagram.size(), fate, seconds(received_ns));
  if (release_ns != 0) std::fprintf(trace_.get(), "%.6f", seconds(release_ns));
  std::fputc(',', trace_.get());
  if (sent_ns != 0) std::fprintf(trace_.get(), "%.6f", seconds(sent_ns));
  std::fputc('\n', trace_.get());
}

void Relay::schedule(std::span<const std::uint8_t> datagram, bool forward, std::int64_t now_ns) {
  DirectionReport& d = forward ? report_.forward : report_.backward;
  ++d.received;
  const std::uint64_t arrival = arrivals_[forward ? 0 : 1]++;
  const double t_s = double(now_ns - start_ns_) * 1e-9;
  const bool sync = is_sync_packet(datagram);
  // the fate is drawn before any drop for size, so that a packet's fate depends on the seed and its index only
  const Fate fate = sync ? link_.sync(t_s, forward) : forward ? link_.forward(t_s) : link_.backward(t_s);
  if (sync) ++d.sync_packets;
  if (datagram.size() > config_.slot_bytes) {
    ++d.oversized;
    trace(forward, arrival, datagram, "oversized", now_ns, 0, 0);
    return;
  }
  if (fate.in_outage) {
    ++d.outage_dropped;
    trace(forward, arrival, datagram, "outage", now_ns, 0, 0);
  }
  if (fate.lost) {
    ++d.lost;
    trace(forward, arrival, datagram, "lost", now_ns, 0, 0);
  }
  if (fate.copies == 2) ++d.duplicated;
  for (int c = 0; c < fate.copies; ++c) {
    if (free_slots_.empty()) {
      ++d.pool_full;
      trace(forward, arrival, datagram, "pool_full", now_ns, 0, 0);
      continue;
    }
    const int slot = free_slots_.back();
    free_slots_.pop_back();
    std::memcpy(pool_.data() + std::size_t(slot) * config_.slot_bytes, datagram.data(), datagram.size());
    const std::int64_t release = now_ns + std::llround(fate.delay_s[c] * 1e9);
    queue_.push(InFlight{release, order_++, arrival, now_ns, slot, std::uint32_t(datagram.size()), forward, sync});
    if (!sync) d.delay_s.add(fate.delay_s[c]);
  }
  report_.max_in_flight = std::max<std::uint64_t>(report_.max_in_flight, queue_.size());
}

void Relay::receive_from(UdpSocket& socket, bool forward, std::int64_t now_ns) {
  // a bounded number per call, so that releases are not starved by a flood
  for (int i = 0; i < 256; ++i) {
    const Received r = socket.try_receive(scratch_);
    if (!r.ok()) return;
    if (forward) operator_address_ = config_.to_operator.port != 0 ? config_.to_operator : r.from;
    // a datagram longer than the scratch (slot_bytes + 1) reads as slot_bytes + 1 bytes: schedule counts it as
    // oversized after drawing its fate, like any other
    schedule(std::span<const std::uint8_t>(scratch_.data(), r.size_bytes), forward, now_ns);
    if (forward && !is_sync_packet(std::span<const std::uint8_t>(scratch_.data(), r.size_bytes))) {
      remember_command(std::span<const std::uint8_t>(scratch_.data(), r.size_bytes));
    }
  }
}

void Relay::remember_command(std::span<const std::uint8_t> datagram) {
  if (datagram.size() < kCommandFixedBytes || wire::get_u32(datagram, 0) != kCommandMagic) return;
  last_command_sequence_ = wire::get_u64(datagram, 8);
  last_command_stamp_ns_ = wire::get_i64(datagram, 16);
  last_command_count_ = std::min<int>(wire::get_u16(datagram, 6), kMaxCommandValues);
}

void Relay::inject_forged() {
  std::array<std::uint8_t, 16> guess{};
  for (std::uint8_t& g : guess) g = static_cast<std::uint8_t>(forge_rng_.next());
  HmacKey key{std::span<const std::uint8_t>(guess)};
  Command c;
  c.sequence = last_command_sequence_ + 1 + forge_rng_.next() % 8;
  c.operator_stamp_ns = last_command_stamp_ns_ + 10'000'000;
  c.count = last_command_count_;
  for (int i = 0; i < c.count; ++i) c.reference[std::size_t(i)] = 2.0 * forge_rng_.uniform() - 1.0;
  std::array<std::uint8_t, kMaxCommandBytes> out{};
  const std::size_t n = encode_command(c, &key, out);
  try {
    robot_socket_.send_to(std::span<const std::uint8_t>(out.data(), n), config_.to_robot);
    ++report_.forward.forged;
  } catch (const std::system_error&) {
    ++report_.forward.send_errors;
  }
}

void Relay::release(const InFlight& item, std::int64_t now_ns) {
  const int dir = item.forward ? 0 : 1;
  DirectionReport& d = item.forward ? report_.forward : report_.backward;
  const std::span<const std::uint8_t> datagram(pool_.data() + std::size_t(item.slot) * config_.slot_bytes,
                                               item.size);
  const Endpoint to = item.forward ? config_.to_robot : operator_address_;
  const char* fate = "sent";
  if (!item.forward && to.port == 0) {
    ++d.no_destination;
    fate = "no_destination";
  } else {
    try {
      (item.forward ? robot_socket_ : operator_socket_).send_to(datagram, to);
      ++d.sent;
    } catch (const std::system_error&) {
      ++d.send_errors;  // e.g. no route: counted, the relay goes on
      fate = "send_error";
    }
  }
  trace(item.forward, item.arrival_index, datagram, fate, item.received_ns, item.release_ns, steady_ns());
  if (released_any_[dir] && item.arrival_index < newest_released_[dir]) ++d.reordered;
  newest_released_[dir] = released_any_[dir] ? std::max(newest_released_[dir], item.arrival_index) : item.arrival_index;
  released_any_[dir] = true;
  if (!item.sync) d.release_late_s.add(double(now_ns - item.release_ns) * 1e-9);
  free_slots_.push_back(item.slot);
}

void Relay::run(const std::atomic<bool>& stop, double duration_s, bool flush,
                const std::function<void(const RelayReport&)>& progress) {
  // the kernel may defer a timer wake-up by this thread's slack (50 us by default): ask for 1 us
  ::prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);
  start_ns_ = steady_ns();
  report_.start_steady_ns = start_ns_;
  const std::int64_t end_ns = duration_s > 0.0 ? start_ns_ + std::llround(duration_s * 1e9) : INT64_MAX;
  std::array<pollfd, 2> fds{pollfd{operator_socket_.native_handle(), POLLIN, 0},
                            pollfd{robot_socket_.native_handle(), POLLIN, 0}};
  constexpr std::int64_t kMaxWaitNs = 50'000'000;  // the stop flag is looked at every 50 ms at least
  std::int64_t next_progress_ns = start_ns_ + 1'000'000'000;
  const bool forging = config_.link.forge_rate_hz > 0.0;
  const std::int64_t forge_period_ns =
      forging ? std::max<std::int64_t>(1, std::llround(1e9 / config_.link.forge_rate_hz)) : 0;
  std::int64_t next_forge_ns = start_ns_ + forge_period_ns;
  while (!stop.load(std::memory_order_relaxed)) {
    std::int64_t now = steady_ns();
    if (now >= end_ns) break;
    if (progress && now >= next_progress_ns) {
      next_progress_ns += 1'000'000'000;
      report_.elapsed_s = double(now - start_ns_) * 1e-9;
      progress(report_);
    }
    std::int64_t wait = std::min(kMaxWaitNs, end_ns - now);
    if (!queue_.empty()) wait = std::clamp<std::int64_t>(queue_.top().release_ns - now, 0, wait);
    if (forging) wait = std::clamp<std::int64_t>(next_forge_ns - now, 0, wait);
    const timespec timeout{time_t(wait / 1'000'000'000), long(wait % 1'000'000'000)};
    for (pollfd& p : fds) p.revents = 0;
    const int ready = ::ppoll(fds.data(), fds.size(), &timeout, nullptr);
    if (ready < 0 && errno != EINTR) throw std::system_error(errno, std::generic_category(), "relay: ppoll");
    now = steady_ns();
    if (ready > 0) {
      if (fds[0].revents != 0) receive_from(operator_socket_, true, now);
      if (fds[1].revents != 0) receive_from(robot_socket_, false, now);
    }
    now = steady_ns();
    while (!queue_.empty() && queue_.top().release_ns <= now) {
      const InFlight item = queue_.top();
      queue_.pop();
      release(item, now);
    }
    for (; forging && next_forge_ns <= now; next_forge_ns += forge_period_ns) inject_forged();
  }
  if (flush) {
    // what is still in flight leaves at its time (without receiving more)
    while (!queue_.empty()) {
      const std::int64_t now = steady_ns();
      const std::int64_t wait = queue_.top().release_ns - now;
      if (wait > 0) {
        const timespec t{time_t(wait / 1'000'000'000), long(wait % 1'000'000'000)};
        ::clock_nanosleep(CLOCK_MONOTONIC, 0, &t, nullptr);
        continue;
      }
      const InFlight item = queue_.top();
      queue_.pop();
      release(item, steady_ns());
    }
  }
  report_.elapsed_s = double(steady_ns() - start_ns_) * 1e-9;
  if (trace_) std::fflush(trace_.get());
}

nlohmann::json to_json(const RelayReport& report, const RelayConfig& config) {
  const LinkConfig& l = config.link;
  nlohmann::json outages = nlohmann::json::array();
  for (const Outage& o : l.outages) outages.push_back({{"start_s", o.start_s}, {"length_s", o.length_s}});
  return {{"config",
           {{"listen_operator", config.listen_operator.to_string()},
            {"to_robot", config.to_robot.to_string()},
            {"listen_robot", config.listen_robot.to_string()},
            {"to_operator", config.to_operator.port != 0 ? config.to_operator.to_string() : "learned"},
            {"tau_f_s", l.forward_delay_s},
            {"sigma_s", l.forward_jitter_s},
            {"loss", l.loss},
            {"duplicate", l.duplicate},
            {"tau_b_s", l.backward_delay_s},
            {"outages", outages},
            {"delay_sync", l.delay_sync},
            {"seed", l.seed},
            {"forge_rate_hz", l.forge_rate_hz}}},
          {"elapsed_s", report.elapsed_s},
          {"start_steady_ns", report.start_steady_ns},
          {"max_in_flight", report.max_in_flight},
          {"forward", direction_json(report.forward)},
          {"backward", direction_json(report.backward)}};
}

}  // namespace prescient::net
