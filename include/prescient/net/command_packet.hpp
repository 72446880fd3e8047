// net/command_packet.hpp: the link's binary packets (operator command, robot state, link report), versioned and
// little-endian, optionally HMAC-SHA256 authenticated, decoded with bounds checks into statuses; and the replay window.
//
// Every packet: [magic u32][version u8][flags u8][count u16][kind's fixed fields][count x f64][HMAC-SHA256, 32]
// (offsets in bytes, all little-endian). flags bit 0: an HMAC tag follows, over every byte before it. A packet's
// length must be exactly what its header says. Command (magic "PCMD", 24 + 8n bytes before the tag):
//   8 sequence u64 | 16 operator time stamp i64 [ns, operator clock] | 24 reference[n] f64
// State (magic "PSTA", 48 + 8n bytes before the tag), robot -> operator:
//   8 sequence u64 | 16 robot time stamp i64 [ns, robot clock] | 24 answered command's sequence u64 |
//   32 its operator time stamp i64 [ns] | 40 its receive time i64 [ns, robot clock] | 48 state[n] f64
// Link report (magic "PLNK", 80 bytes before the tag, no values), operator -> robot, the jitter buffer's figures so
// that the robot takes tau_b from the link rather than from a constant (Appendix III-C's RTCP-like statistics):
//   8 sequence u64 | 16 operator time stamp i64 [ns] | 24 playout delay tau_b,D + d i64 [ns] | 32 d i64 [ns] |
//   40 transit mean i64 [ns] | 48 transit std i64 [ns] | 56 frames played u64 | 64 frames late u64 |
//   72 added-latency trend f64 [s/s]
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "prescient/net/hmac.hpp"
#include "prescient/net/wire.hpp"

namespace prescient::net {

// the format version this code writes and reads
inline constexpr std::uint8_t kPacketVersion = 1;
// flags bit 0: an HMAC-SHA256 tag ends the packet
inline constexpr std::uint8_t kFlagHmac = 0x01;
// bytes of the common header (magic, version, flags, count)
inline constexpr std::size_t kHeaderBytes = 8;

inline constexpr std::uint32_t kCommandMagic = wire::magic("PCMD");
inline constexpr std::uint32_t kStateMagic = wire::magic("PSTA");
inline constexpr std::size_t kCommandFixedBytes = 24;
inline constexpr std::size_t kStateFixedBytes = 48;
inline constexpr std::uint32_t kLinkReportMagic = wire::magic("PLNK");
inline constexpr std::size_t kLinkReportBytes = 80;
inline constexpr std::size_t kMaxLinkReportBytes = kLinkReportBytes + kHmacBytes;
// the most values a packet carries (compensate::kMaxSignals references; a whole-body state)
inline constexpr int kMaxCommandValues = 64;
inline constexpr int kMaxStateValues = 256;
// the largest packets, with their tag
inline constexpr std::size_t kMaxCommandBytes = kCommandFixedBytes + 8 * kMaxCommandValues + kHmacBytes;
inline constexpr std::size_t kMaxStateBytes = kStateFixedBytes + 8 * kMaxStateValues + kHmacBytes;

// what decoding a datagram found
enum class PacketStatus : std::uint8_t {
  kOk,
  kTruncated,       // shorter than its header, or than the length its header declares
  kBadMagic,        // not this packet kind (or not a prescient packet at all)
  kUnknownVersion,  // a format version this code does not read
  kBadHeader,       // unknown flag bits, or a value count over the kind's maximum
  kBadLength,       // longer than its header declares
  kBadHmac,         // tag wrong, missing while a key is configured, or present while none is
  kNonFinite,       // a NaN or infinite value (never handed to the robot)
  kReplay,          // sequence number already seen, or older than the replay window
  kTooLarge,        // encode only: more values than the kind carries, or a buffer too small
};
inline constexpr std::size_t kPacketStatusCount = 10;

// "ok", "truncated", "bad_magic", ...
const char* to_string(PacketStatus status);

// a command as the operator sent it
struct Command {
  std::uint64_t sequence = 0;         // increasing per command
  std::int64_t operator_stamp_ns = 0; // operator clock at capture [ns]
  int count = 0;                      // values used in reference
  std::array<double, kMaxCommandValues> reference{};  // (count) retargeted reference
};

// the robot's state as it answers the newest command it had
struct RobotState {
  std::uint64_t sequence = 0;          // increasing per state frame
  std::int64_t robot_stamp_ns = 0;     // robot clock when the state was sampled [ns]
  std::uint64_t command_sequence = 0;  // the newest command received by then
  std::int64_t command_stamp_ns = 0;   // its operator time stamp [ns, operator clock]
  std::int64_t command_receive_ns = 0; // when the robot received it [ns, robot clock]
  int count = 0;                       // values used in state
  std::array<double, kMaxStateValues> state{};  // (count) robot state vector
};

// the operator's jitter-buffer figures, sent to the robot now and then
struct LinkReport {
  std::uint64_t sequence = 0;
  std::int64_t operator_stamp_ns = 0;   // operator clock when written
  std::int64_t playout_delay_ns = 0;    // tau_b,D + d: the backward delay the operator sees (what to anticipate)
  std::int64_t buffer_length_ns = 0;    // d
  std::int64_t transit_mean_ns = 0;     // backward transit as measured (mapped stamp to arrival)
  std::int64_t transit_std_ns = 0;
  std::uint64_t frames_played = 0;
  std::uint64_t frames_late = 0;        // dropped for arriving after their playout time
  double added_trend = 0.0;             // [s/s]: non-zero when the buffer's latency creeps (clock skew)

  // the backward delay to anticipate [s]
  double tau_b_s() const { return double(playout_delay_ns) * 1e-9; }
};

// sequence numbers already accepted: the newest one and a bitmap of the kWindow before it (IPsec-style sliding
// window, RFC 4303 3.4.3). No allocation. Hand-written: no Debian library offers one outside a whole IPsec/DTLS
// stack (OpenSSL's DTLS window is internal to its record layer).
class ReplayWindow {
 public:
  static constexpr std::uint64_t kWindow = 1024;
  // the sequence is new (not seen, not older than newest - kWindow + 1); does not record it
  bool is_fresh(std::uint64_t sequence) const;
  // records an accepted sequence (call after is_fresh and every other check passed)
  void accept(std::uint64_t sequence);
  void reset() { *this = ReplayWindow{}; }

 private:
  bool any_ = false;
  std::uint64_t newest_ = 0;
  std::array<std::uint64_t, kWindow / 64> seen_{};  // bit k: newest - k accepted
};

// encodes a command into out, with a tag when key is given; returns the bytes written (0 with *status = kTooLarge
// when count is over kMaxCommandValues or out is too small)
std::size_t encode_command(const Command& command, HmacKey* key, std::span<std::uint8_t> out,
                           PacketStatus* status = nullptr);
// decodes a command: every check of PacketStatus, in the order listed. The tag is checked with key (nullptr: no
// key configured); a window, when given, rejects replays and records the accepted sequence. [out] command is
// written only on kOk.
PacketStatus decode_command(std::span<const std::uint8_t> datagram, HmacKey* key, ReplayWindow* window,
                            Command& command);

// the same for the robot -> operator state packet
std::size_t encode_state(const RobotState& state, HmacKey* key, std::span<std::uint8_t> out,
                         PacketStatus* status = nullptr);
PacketStatus decode_state(std::span<const std::uint8_t> datagram, HmacKey* key, ReplayWindow* window,
                          RobotState& state);

// the same for the operator -> robot link report (a negative delay or length, or a non-finite trend, is kBadHeader
// / kNonFinite)
std::size_t encode_link_report(const LinkReport& report, HmacKey* key, std::span<std::uint8_t> out,
                               PacketStatus* status = nullptr);
PacketStatus decode_link_report(std::span<const std::uint8_t> datagram, HmacKey* key, ReplayWindow* window,
                                LinkReport& report);

// the framing shared by every packet kind (also the clock-sync packets): a header for count values, a fixed part
// of fixed_bytes (header included) and an optional tag. Returns the total length, or 0 when out is too small.
std::size_t frame_bytes(std::size_t fixed_bytes, int count, bool tagged);
void write_header(std::span<std::uint8_t> out, std::uint32_t magic, int count, bool tagged);
// appends the tag over out[0, body_bytes) when key is given; returns the total length
std::size_t seal(std::span<std::uint8_t> out, std::size_t body_bytes, HmacKey* key);
// checks magic, version, flags, count (at most max_count), exact length and tag; [out] count
PacketStatus check_frame(std::span<const std::uint8_t> datagram, std::uint32_t magic, std::size_t fixed_bytes,
                         int max_count, HmacKey* key, int& count);

}  // namespace prescient::net
