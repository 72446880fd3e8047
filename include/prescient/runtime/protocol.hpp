// runtime/protocol.hpp: what the operator and robot processes say to each other on top of net's packets — the
// default ports, the layout of the robot's state vector, the stage time stamps that travel with every state
// packet, and how RTP video datagrams are told apart from prescient packets on the same socket.
//
//   operator (--listen :47100)  --commands, link reports, sync-->  relay (:47101 | :47102)  --> robot (:47103)
//   operator                    <--state, RTP video, sync------   relay                    <-- robot
//
// One UDP socket per process end carries everything; a datagram's first bytes say what it is: prescient packets
// start with their magic ("PCMD", "PSTA", "PLNK", "PSYQ", "PSYR", little-endian u32), RTP (RFC 3550) starts with
// version 2 in the top bits of byte 0 (0x80..0xBF) — no prescient magic starts with such a byte.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "prescient/net/command_packet.hpp"
#include "prescient/net/hmac.hpp"
#include "prescient/wbc/safety.hpp"

namespace prescient::runtime {

// default loopback ports (every process takes them as flags)
inline constexpr std::uint16_t kOperatorPort = 47100;       // the operator's socket
inline constexpr std::uint16_t kRelayOperatorPort = 47101;  // the relay's operator side (the operator sends here)
inline constexpr std::uint16_t kRelayRobotPort = 47102;     // the relay's robot side (the robot sends here)
inline constexpr std::uint16_t kRobotPort = 47103;          // the robot's socket

// what a datagram is, from its first bytes
enum class DatagramKind : std::uint8_t {
  kCommand, kState, kLinkReport, kSyncRequest, kSyncResponse, kKeyframeRequest, kRtp, kUnknown
};
DatagramKind classify(std::span<const std::uint8_t> datagram);
const char* to_string(DatagramKind kind);

// the operator's video decoder lost a packet (or saw no frame for a while): the robot's encoder should send a
// keyframe now rather than at its next periodic one. "PKEY", operator -> robot, the framing of net's packets:
//   8 sequence u64, then the optional HMAC-SHA256 tag (16 bytes before it)
inline constexpr std::uint32_t kKeyframeRequestMagic = net::wire::magic("PKEY");
inline constexpr std::size_t kKeyframeRequestBytes = 16;
inline constexpr std::size_t kMaxKeyframeRequestBytes = kKeyframeRequestBytes + net::kHmacBytes;
std::size_t encode_keyframe_request(std::uint64_t sequence, net::HmacKey* key, std::span<std::uint8_t> out);
// every check of net::check_frame, the replay window when given; [out] sequence only on kOk
net::PacketStatus decode_keyframe_request(std::span<const std::uint8_t> datagram, net::HmacKey* key,
                                          net::ReplayWindow* window, std::uint64_t& sequence);

// the robot's safety supervisor state (wbc/safety.hpp), sent with every state packet
using wbc::SafetyState;
using wbc::to_string;

// the values after the signals in a state packet (StateLayout::meta), in this order
enum Meta : int {
  kMetaMode = 0,            // compensate::Mode as a number
  kMetaTask,                // recognised task index (-1: none)
  kMetaAlpha,               // speed factor
  kMetaTauF,                // robot's running estimate of tau_f [s]
  kMetaTauB,                // tau_b the compensator anticipates [s] (from the operator's link reports)
  kMetaSafety,              // SafetyState as a number
  kMetaCompensated,         // 1 when this robot runs the compensator's reference, 0 when it runs the delayed command
  kMetaFrameId,             // id of the newest camera frame rendered at or before this state (-1: none yet)
  // stage time stamps of the command this state answers, robot clock, seconds relative to the state's
  // robot_stamp_ns (negative: before it); 0 when unknown (no prediction yet: a packet never carries a NaN)
  kMetaCompensatorStart,    // the control tick began
  kMetaCompensatorEnd,      // compensator done
  kMetaControllerEnd,       // QP done, joint targets set
  kMetaPhysicsEnd,          // the plant stepped the tick (state sampled: the state's stamp is this)
  kMetaTickLate,            // how late the tick started against its schedule [s]
  kMetaDeadlineMisses,      // ticks so far whose work ended after their deadline
  kMetaTicks,               // ticks so far
  kMetaCount
};

// the column name of a Meta value in logs: "mode", "task", "alpha", "tau_f_s", ..., "ticks" (the enumerator without
// kMeta, snake case, _s where the value is in seconds); "unknown" out of range
const char* meta_name(int meta);

// the state vector: the robot's measured signals (the command's signals, same names and order), the reference it
// tracked, the newest received (delayed) command, then the Meta values. 3N + kMetaCount values (N <= 80).
struct StateLayout {
  int n_signals = 0;
  int actual() const { return 0; }
  int reference() const { return n_signals; }
  int delayed() const { return 2 * n_signals; }
  int meta() const { return 3 * n_signals; }
  int count() const { return 3 * n_signals + kMetaCount; }
};

}  // namespace prescient::runtime
