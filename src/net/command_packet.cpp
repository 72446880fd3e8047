// net/command_packet.cpp: encode and checked decode of command, state and link-report packets; the replay window.
#include "prescient/net/command_packet.hpp"

#include <algorithm>
#include <cmath>

namespace prescient::net {

const char* to_string(PacketStatus status) {
  switch (status) {
    case PacketStatus::kOk: return "ok";
    case PacketStatus::kTruncated: return "truncated";
    case PacketStatus::kBadMagic: return "bad_magic";
    case PacketStatus::kUnknownVersion: return "unknown_version";
    case PacketStatus::kBadHeader: return "bad_header";
    case PacketStatus::kBadLength: return "bad_length";
    case PacketStatus::kBadHmac: return "bad_hmac";
    case PacketStatus::kNonFinite: return "non_finite";
    case PacketStatus::kReplay: return "replay";
    case PacketStatus::kTooLarge: return "too_large";
  }
  return "unknown";
}

bool ReplayWindow::is_fresh(std::uint64_t sequence) const {
  if (!any_ || sequence > newest_) return true;
  const std::uint64_t age = newest_ - sequence;
  if (age >= kWindow) return false;
  return (seen_[age / 64] >> (age % 64) & 1u) == 0;
}

void ReplayWindow::accept(std::uint64_t sequence) {
  if (!any_) {
    any_ = true;
    newest_ = sequence;
    seen_.fill(0);
    seen_[0] = 1;
    return;
  }
  if (sequence > newest_) {
    const std::uint64_t shift = sequence - newest_;
    if (shift >= kWindow) {
      seen_.fill(0);
    } else {
      // shift the bitmap towards older ages by `shift` bits
      const std::size_t words = static_cast<std::size_t>(shift / 64);
      const unsigned bits = static_cast<unsigned>(shift % 64);
      for (std::size_t i = seen_.size(); i-- > 0;) {
        std::uint64_t v = 0;
        if (i >= words) {
          v = seen_[i - words] << bits;
          if (bits != 0 && i >= words + 1) v |= seen_[i - words - 1] >> (64 - bits);
        }
        seen_[i] = v;
      }
    }
    newest_ = sequence;
    seen_[0] |= 1u;
    return;
  }
  const std::uint64_t age = newest_ - sequence;
  if (age < kWindow) seen_[age / 64] |= std::uint64_t{1} << (age % 64);
}

std::size_t frame_bytes(std::size_t fixed_bytes, int count, bool tagged) {
  return fixed_bytes + 8 * static_cast<std::size_t>(count) + (tagged ? kHmacBytes : 0);
}

void write_header(std::span<std::uint8_t> out, std::uint32_t magic, int count, bool tagged) {
  wire::put_u32(out, 0, magic);
  out[4] = kPacketVersion;
  out[5] = tagged ? kFlagHmac : 0;
  wire::put_u16(out, 6, static_cast<std::uint16_t>(count));
}

std::size_t seal(std::span<std::uint8_t> out, std::size_t body_bytes, HmacKey* key) {
  if (key == nullptr) return body_bytes;
  key->compute(out.first(body_bytes), out.subspan(body_bytes).first<kHmacBytes>());
  return body_bytes + kHmacBytes;
}

PacketStatus check_frame(std::span<const std::uint8_t> datagram, std::uint32_t magic, std::size_t fixed_bytes,
                         int max_count, HmacKey* key, int& count) {
  // the magic is checked on what is there, so that a short datagram of another protocol reads as bad_magic
  if (datagram.size() < 4) return PacketStatus::kTruncated;
  if (wire::get_u32(datagram, 0) != magic) return PacketStatus::kBadMagic;
  if (datagram.size() < kHeaderBytes) return PacketStatus::kTruncated;
  if (datagram[4] != kPacketVersion) return PacketStatus::kUnknownVersion;
  const std::uint8_t flags = datagram[5];
  if ((flags & ~kFlagHmac) != 0) return PacketStatus::kBadHeader;
  const int n = wire::get_u16(datagram, 6);
  if (n > max_count) return PacketStatus::kBadHeader;
  const bool tagged = (flags & kFlagHmac) != 0;
  const std::size_t expected = frame_bytes(fixed_bytes, n, tagged);
  if (datagram.size() < expected) return PacketStatus::kTruncated;
  if (datagram.size() > expected) return PacketStatus::kBadLength;
  if (tagged != (key != nullptr)) return PacketStatus::kBadHmac;
  if (tagged) {
    const std::size_t body = expected - kHmacBytes;
    if (!key->verify(datagram.first(body), datagram.subspan(body).first<kHmacBytes>())) return PacketStatus::kBadHmac;
  }
  count = n;
  return PacketStatus::kOk;
}

namespace {

// the values of a checked frame at offset `at`, all finite
bool read_values(std::span<const std::uint8_t> datagram, std::size_t at, int count, double* out) {
  for (int i = 0; i < count; ++i) {
    const double v = wire::get_f64(datagram, at + 8 * static_cast<std::size_t>(i));
    if (!std::isfinite(v)) return false;
    out[i] = v;
  }
  return true;
}

// encodes when it fits: header, caller's fixed fields, values, tag
template <class WriteFixed>
std::size_t encode_frame(std::uint32_t magic, std::size_t fixed_bytes, int max_count, int count, const double* values,
                         HmacKey* key, std::span<std::uint8_t> out, PacketStatus* status, WriteFixed write_fixed) {
  const bool tagged = key != nullptr;
  if (count < 0 || count > max_count || out.size() < frame_bytes(fixed_bytes, count, tagged)) {
    if (status != nullptr) *status = PacketStatus::kTooLarge;
    return 0;
  }
  write_header(out, magic, count, tagged);
  write_fixed(out);
  for (int i = 0; i < count; ++i) wire::put_f64(out, fixed_bytes + 8 * static_cast<std::size_t>(i), values[i]);
  if (status != nullptr) *status = PacketStatus::kOk;
  return seal(out, frame_bytes(fixed_bytes, count, false), key);
}

}  // namespace

std::size_t encode_command(const Command& command, HmacKey* key, std::span<std::uint8_t> out, PacketStatus* status) {
  return encode_frame(kCommandMagic, kCommandFixedBytes, kMaxCommandValues, command.count, command.reference.data(),
                      key, out, status, [&](std::span<std::uint8_t> o) {
                        wire::put_u64(o, 8, command.sequence);
                        wire::put_i64(o, 16, command.operator_stamp_ns);
                      });
}

PacketStatus decode_command(std::span<const std::uint8_t> datagram, HmacKey* key, ReplayWindow* window,
                            Command& command) {
  int count = 0;
  const PacketStatus framed = check_frame(datagram, kCommandMagic, kCommandFixedBytes, kMaxCommandValues, key, count);
  if (framed != PacketStatus::kOk) return framed;
  // values land in a scratch first, so that a rejected packet leaves the caller's command as it was
  std::array<double, kMaxCommandValues> values;
  if (!read_values(datagram, kCommandFixedBytes, count, values.data())) return PacketStatus::kNonFinite;
  const std::uint64_t sequence = wire::get_u64(datagram, 8);
  if (window != nullptr) {
    if (!window->is_fresh(sequence)) return PacketStatus::kReplay;
    window->accept(sequence);
  }
  command.sequence = sequence;
  command.operator_stamp_ns = wire::get_i64(datagram, 16);
  command.count = count;
  std::copy(values.begin(), values.begin() + count, command.reference.begin());
  return PacketStatus::kOk;
}

std::size_t encode_state(const RobotState& state, HmacKey* key, std::span<std::uint8_t> out, PacketStatus* status) {
  return encode_frame(kStateMagic, kStateFixedBytes, kMaxStateValues, state.count, state.state.data(), key, out,
                      status, [&](std::span<std::uint8_t> o) {
                        wire::put_u64(o, 8, state.sequence);
                        wire::put_i64(o, 16, state.robot_stamp_ns);
                        wire::put_u64(o, 24, state.command_sequence);
                        wire::put_i64(o, 32, state.command_stamp_ns);
                        wire::put_i64(o, 40, state.command_receive_ns);
                      });
}

PacketStatus decode_state(std::span<const std::uint8_t> datagram, HmacKey* key, ReplayWindow* window,
                          RobotState& state) {
  int count = 0;
  const PacketStatus framed = check_frame(datagram, kStateMagic, kStateFixedBytes, kMaxStateValues, key, count);
  if (framed != PacketStatus::kOk) return framed;
  std::array<double, kMaxStateValues> values;
  if (!read_values(datagram, kStateFixedBytes, count, values.data())) return PacketStatus::kNonFinite;
  const std::uint64_t sequence = wire::get_u64(datagram, 8);
  if (window != nullptr) {
    if (!window->is_fresh(sequence)) return PacketStatus::kReplay;
    window->accept(sequence);
  }
  state.sequence = sequence;
  state.robot_stamp_ns = wire::get_i64(datagram, 16);
  state.command_sequence = wire::get_u64(datagram, 24);
  state.command_stamp_ns = wire::get_i64(datagram, 32);
  state.command_receive_ns = wire::get_i64(datagram, 40);
  state.count = count;
  std::copy(values.begin(), values.begin() + count, state.state.begin());
  return PacketStatus::kOk;
}

std::size_t encode_link_report(const LinkReport& report, HmacKey* key, std::span<std::uint8_t> out,
                               PacketStatus* status) {
  return encode_frame(kLinkReportMagic, kLinkReportBytes, 0, 0, nullptr, key, out, status,
                      [&](std::span<std::uint8_t> o) {
                        wire::put_u64(o, 8, report.sequence);
                        wire::put_i64(o, 16, report.operator_stamp_ns);
                        wire::put_i64(o, 24, report.playout_delay_ns);
                        wire::put_i64(o, 32, report.buffer_length_ns);
                        wire::put_i64(o, 40, report.transit_mean_ns);
                        wire::put_i64(o, 48, report.transit_std_ns);
                        wire::put_u64(o, 56, report.frames_played);
                        wire::put_u64(o, 64, report.frames_late);
                        wire::put_f64(o, 72, report.added_trend);
                      });
}

PacketStatus decode_link_report(std::span<const std::uint8_t> datagram, HmacKey* key, ReplayWindow* window,
                                LinkReport& report) {
  int count = 0;
  const PacketStatus framed = check_frame(datagram, kLinkReportMagic, kLinkReportBytes, 0, key, count);
  if (framed != PacketStatus::kOk) return framed;
  LinkReport r;
  r.sequence = wire::get_u64(datagram, 8);
  r.operator_stamp_ns = wire::get_i64(datagram, 16);
  r.playout_delay_ns = wire::get_i64(datagram, 24);
  r.buffer_length_ns = wire::get_i64(datagram, 32);
  r.transit_mean_ns = wire::get_i64(datagram, 40);
  r.transit_std_ns = wire::get_i64(datagram, 48);
  r.frames_played = wire::get_u64(datagram, 56);
  r.frames_late = wire::get_u64(datagram, 64);
  r.added_trend = wire::get_f64(datagram, 72);
  if (!std::isfinite(r.added_trend)) return PacketStatus::kNonFinite;
  if (r.playout_delay_ns < 0 || r.buffer_length_ns < 0 || r.buffer_length_ns > r.playout_delay_ns ||
      r.transit_std_ns < 0) {
    return PacketStatus::kBadHeader;
  }
  if (window != nullptr) {
    if (!window->is_fresh(r.sequence)) return PacketStatus::kReplay;
    window->accept(r.sequence);
  }
  report = r;
  return PacketStatus::kOk;
}

}  // namespace prescient::net
