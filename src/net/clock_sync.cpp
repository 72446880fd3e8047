// net/clock_sync.cpp: the sync packets, the lowest-delay line fit of offset and drift, client and server.
#include "prescient/net/clock_sync.hpp"

#include <algorithm>
#include <cmath>

namespace prescient::net {

std::int64_t SteadyClock::now_ns() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

SkewedClock::SkewedClock(const Clock& base, std::int64_t offset_ns, double drift_ppm)
    : base_(base), offset_ns_(offset_ns), drift_(drift_ppm * 1e-6), origin_ns_(base.now_ns()) {}

std::int64_t SkewedClock::at_base(std::int64_t base_ns) const {
  return base_ns + offset_ns_ + std::llround(drift_ * double(base_ns - origin_ns_));
}

std::int64_t SkewedClock::now_ns() const { return at_base(base_.now_ns()); }

std::int64_t ClockMapping::to_remote(std::int64_t local_ns) const {
  if (!valid) return local_ns;
  return local_ns + std::llround(offset_ns + drift * double(local_ns - reference_ns));
}

std::int64_t ClockMapping::to_local(std::int64_t remote_ns) const {
  if (!valid) return remote_ns;
  // remote - reference = (local - reference) (1 + drift) + offset
  return reference_ns + std::llround((double(remote_ns - reference_ns) - offset_ns) / (1.0 + drift));
}

ClockSyncEstimator::ClockSyncEstimator(const ClockSyncConfig& config) : config_(config) {
  config_.window = std::clamp(config_.window, 2, ClockSyncConfig::kMaxWindow);
  config_.min_keep = std::clamp(config_.min_keep, 1, config_.window);
}

bool ClockSyncEstimator::add(const SyncSample& sample) {
  if (sample.t4_ns < sample.t1_ns || sample.t3_ns < sample.t2_ns || sample.delay_ns() < 0) return false;
  ring_[std::size_t(next_)] = sample;
  next_ = (next_ + 1) % config_.window;
  count_ = std::min(count_ + 1, config_.window);
  last_delay_ns_ = sample.delay_ns();
  refit();
  return true;
}

std::int64_t ClockSyncEstimator::min_delay_ns() const {
  std::int64_t best = 0;
  for (int i = 0; i < count_; ++i) {
    const std::int64_t d = ring_[std::size_t(i)].delay_ns();
    if (i == 0 || d < best) best = d;
  }
  return best;
}

void ClockSyncEstimator::refit() {
  for (int i = 0; i < count_; ++i) order_[std::size_t(i)] = i;
  const int keep = std::min(count_, std::max(config_.min_keep, int(std::ceil(config_.keep_fraction * count_))));
  const auto delay = [&](int i) { return ring_[std::size_t(i)].delay_ns(); };
  std::nth_element(order_.begin(), order_.begin() + (keep - 1), order_.begin() + count_,
                   [&](int a, int b) { return delay(a) < delay(b); });
  // centred least squares of offset against local time, relative to the newest sample (doubles keep ns exactly
  // over the spans involved); a two-parameter line in closed form, no solver needed
  const std::int64_t origin = ring_[std::size_t((next_ + config_.window - 1) % config_.window)].midpoint_ns();
  double sx = 0.0, sy = 0.0, min_x = 0.0, max_x = 0.0;
  for (int k = 0; k < keep; ++k) {
    const SyncSample& s = ring_[std::size_t(order_[std::size_t(k)])];
    const double x = double(s.midpoint_ns() - origin);
    sx += x;
    sy += s.offset_ns();
    min_x = k == 0 ? x : std::min(min_x, x);
    max_x = k == 0 ? x : std::max(max_x, x);
  }
  const double mx = sx / keep, my = sy / keep;
  double sxx = 0.0, sxy = 0.0;
  for (int k = 0; k < keep; ++k) {
    const SyncSample& s = ring_[std::size_t(order_[std::size_t(k)])];
    const double dx = double(s.midpoint_ns() - origin) - mx;
    sxx += dx * dx;
    sxy += dx * (s.offset_ns() - my);
  }
  double drift = mapping_.drift;  // held (0 at first) until the kept samples span enough time
  if (keep >= 3 && (max_x - min_x) >= config_.min_span_s * 1e9 && sxx > 0.0) drift = sxy / sxx;
  double ss = 0.0;
  for (int k = 0; k < keep; ++k) {
    const SyncSample& s = ring_[std::size_t(order_[std::size_t(k)])];
    const double r = s.offset_ns() - (my + drift * (double(s.midpoint_ns() - origin) - mx));
    ss += r * r;
  }
  residual_rms_ns_ = std::sqrt(ss / keep);
  mapping_.valid = true;
  mapping_.reference_ns = origin + std::llround(mx);
  mapping_.offset_ns = my;
  mapping_.drift = drift;
}

std::size_t answer_sync_request(std::span<const std::uint8_t> request, std::int64_t t2_ns, const Clock& clock,
                                HmacKey* key, std::span<std::uint8_t> out, PacketStatus* status) {
  int count = 0;
  PacketStatus s = check_frame(request, kSyncRequestMagic, kSyncRequestBytes, 0, key, count);
  if (s == PacketStatus::kOk && out.size() < frame_bytes(kSyncResponseBytes, 0, key != nullptr)) {
    s = PacketStatus::kTooLarge;
  }
  if (status != nullptr) *status = s;
  if (s != PacketStatus::kOk) return 0;
  write_header(out, kSyncResponseMagic, 0, key != nullptr);
  wire::put_u64(out, 8, wire::get_u64(request, 8));
  wire::put_i64(out, 16, wire::get_i64(request, 16));
  wire::put_i64(out, 24, t2_ns);
  wire::put_i64(out, 32, clock.now_ns());
  return seal(out, kSyncResponseBytes, key);
}

ClockSyncClient::ClockSyncClient(const Clock& clock, HmacKey* key, const ClockSyncConfig& config)
    : clock_(clock), key_(key), estimator_(config) {}

std::size_t ClockSyncClient::make_request(std::span<std::uint8_t> out) {
  if (out.size() < frame_bytes(kSyncRequestBytes, 0, key_ != nullptr)) return 0;
  write_header(out, kSyncRequestMagic, 0, key_ != nullptr);
  wire::put_u64(out, 8, next_id_++);
  wire::put_i64(out, 16, clock_.now_ns());
  return seal(out, kSyncRequestBytes, key_);
}

PacketStatus ClockSyncClient::on_response(std::span<const std::uint8_t> datagram, std::int64_t t4_ns) {
  int count = 0;
  PacketStatus s = check_frame(datagram, kSyncResponseMagic, kSyncResponseBytes, 0, key_, count);
  const std::uint64_t id = s == PacketStatus::kOk ? wire::get_u64(datagram, 8) : 0;
  // an answer to a request not sent yet, or answered already, is a replay
  if (s == PacketStatus::kOk && (id == 0 || id >= next_id_ || !answered_.is_fresh(id))) s = PacketStatus::kReplay;
  SyncSample sample;
  if (s == PacketStatus::kOk) {
    sample.t1_ns = wire::get_i64(datagram, 16);
    sample.t2_ns = wire::get_i64(datagram, 24);
    sample.t3_ns = wire::get_i64(datagram, 32);
    sample.t4_ns = t4_ns;
    if (!estimator_.add(sample)) s = PacketStatus::kBadHeader;  // inconsistent stamps
  }
  if (s != PacketStatus::kOk) {
    ++rejected_;
    return s;
  }
  answered_.accept(id);
  return s;
}

bool ClockSyncClient::exchange(UdpSocket& socket, const Endpoint& server, std::chrono::milliseconds timeout) {
  std::array<std::uint8_t, kMaxSyncBytes + 1> buffer{};
  const std::size_t n = make_request(buffer);
  const std::uint64_t id = next_id_ - 1;
  socket.send_to(std::span<const std::uint8_t>(buffer.data(), n), server);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    const Received r = socket.receive(buffer, left);
    if (!r.ok()) {
      if (r.status == ReceiveStatus::kTimeout) return false;
      continue;
    }
    const std::int64_t t4 = clock_.now_ns();
    const std::span<const std::uint8_t> datagram(buffer.data(), r.size_bytes);
    const bool ours = r.size_bytes >= 16 && wire::get_u64(datagram, 8) == id;
    if (on_response(datagram, t4) == PacketStatus::kOk && ours) return true;
  }
}

std::uint64_t serve_clock_sync(UdpSocket& socket, const Clock& clock, HmacKey* key, const std::atomic<bool>& stop,
                               int poll_ms) {
  std::array<std::uint8_t, kMaxSyncBytes + 1> in{};
  std::array<std::uint8_t, kMaxSyncBytes> out{};
  std::uint64_t answered = 0;
  while (!stop.load(std::memory_order_relaxed)) {
    const Received r = socket.receive(in, std::chrono::milliseconds(poll_ms));
    if (!r.ok()) continue;
    const std::int64_t t2 = clock.now_ns();
    const std::size_t n = answer_sync_request(std::span<const std::uint8_t>(in.data(), r.size_bytes), t2, clock, key,
                                              out);
    if (n == 0) continue;
    socket.send_to(std::span<const std::uint8_t>(out.data(), n), r.from);
    ++answered;
  }
  return answered;
}

}  // namespace prescient::net
