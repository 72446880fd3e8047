// net/jitter_buffer.cpp: the fixed-length playout buffer, its drops and its latency statistics.
#include "prescient/net/jitter_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace prescient::net {

void RunningStats::add(double x) {
  ++count;
  const double delta = x - mean;
  mean += delta / double(count);
  m2 += delta * (x - mean);
  min = count == 1 ? x : std::min(min, x);
  max = count == 1 ? x : std::max(max, x);
}

double RunningStats::std() const { return count > 1 ? std::sqrt(m2 / double(count - 1)) : 0.0; }

double JitterBufferStats::added_trend() const {
  const double n = double(added_s.count);
  const double den = n * sxx - sx * sx;
  return n >= 2 && den > 0.0 ? (n * sxy - sx * sy) / den : 0.0;
}

JitterBuffer::JitterBuffer(const JitterBufferConfig& config)
    : config_(config),
      delay_ns_(std::llround((config.base_delay_s + config.length_s) * 1e9)),
      slots_(std::size_t(std::max(config.capacity, 1))),
      storage_(slots_.size() * config.max_payload_bytes),
      out_(config.max_payload_bytes) {}

JitterPush JitterBuffer::push(std::uint64_t sequence, std::int64_t remote_stamp_ns, std::int64_t arrival_ns,
                              const ClockMapping& mapping, std::span<const std::uint8_t> payload) {
  ++stats_.pushed;
  if (payload.size() > config_.max_payload_bytes) {
    ++stats_.oversized;
    return JitterPush::kOversized;
  }
  if (!seen_.is_fresh(sequence)) {
    ++stats_.duplicates;
    return JitterPush::kDuplicate;
  }
  const std::int64_t local_stamp = mapping.to_local(remote_stamp_ns);
  const std::int64_t playout = local_stamp + delay_ns_;
  if (playout < arrival_ns || (played_any_ && playout < last_played_playout_ns_)) {
    seen_.accept(sequence);
    ++stats_.late;
    return JitterPush::kLate;
  }
  if (occupancy_ >= int(slots_.size())) {
    ++stats_.overflow;
    return JitterPush::kFull;
  }
  seen_.accept(sequence);
  const auto free_slot = std::find_if(slots_.begin(), slots_.end(), [](const Slot& s) { return !s.held; });
  const std::size_t index = std::size_t(free_slot - slots_.begin());
  *free_slot = Slot{true, sequence, remote_stamp_ns, arrival_ns, playout, payload.size()};
  if (!payload.empty()) {
    std::memcpy(storage_.data() + index * config_.max_payload_bytes, payload.data(), payload.size());
  }
  ++occupancy_;
  stats_.max_occupancy = std::max(stats_.max_occupancy, occupancy_);
  stats_.transit_s.add(double(arrival_ns - local_stamp) * 1e-9);
  return JitterPush::kHeld;
}

int JitterBuffer::earliest() const {
  int best = -1;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i].held && (best < 0 || slots_[i].playout_ns < slots_[std::size_t(best)].playout_ns)) best = int(i);
  }
  return best;
}

std::int64_t JitterBuffer::next_due_ns() const {
  const int i = earliest();
  return i < 0 ? -1 : slots_[std::size_t(i)].playout_ns;
}

bool JitterBuffer::pop_due(std::int64_t now_ns, PlayedFrame& frame) {
  const int i = earliest();
  if (i < 0 || slots_[std::size_t(i)].playout_ns > now_ns) return false;
  Slot& s = slots_[std::size_t(i)];
  std::memcpy(out_.data(), storage_.data() + std::size_t(i) * config_.max_payload_bytes, s.size);
  frame = PlayedFrame{s.sequence, s.remote_stamp_ns, s.arrival_ns, s.playout_ns,
                      std::span<const std::uint8_t>(out_.data(), s.size)};
  s.held = false;
  --occupancy_;
  played_any_ = true;
  last_played_playout_ns_ = s.playout_ns;
  ++stats_.played;
  const double added = double(s.playout_ns - s.arrival_ns) * 1e-9;
  if (stats_.added_s.count == 0) stats_.first_arrival_ns = s.arrival_ns;
  const double x = double(s.arrival_ns - stats_.first_arrival_ns) * 1e-9;
  stats_.added_s.add(added);
  stats_.sx += x;
  stats_.sy += added;
  stats_.sxx += x * x;
  stats_.sxy += x * added;
  stats_.playout_late_s.add(double(now_ns - s.playout_ns) * 1e-9);
  return true;
}

LinkReport make_link_report(const JitterBuffer& buffer) {
  const JitterBufferStats& s = buffer.stats();
  LinkReport r;
  r.playout_delay_ns = buffer.delay_ns();
  r.buffer_length_ns = std::llround(buffer.config().length_s * 1e9);
  r.transit_mean_ns = std::llround(s.transit_s.mean * 1e9);
  r.transit_std_ns = std::llround(s.transit_s.std() * 1e9);
  r.frames_played = s.played;
  r.frames_late = s.late;
  r.added_trend = s.added_trend();
  return r;
}

}  // namespace prescient::net
