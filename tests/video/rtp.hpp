// video/rtp.hpp: the tests' reading of RTP/VP8 packets (RFC 3550 header, RFC 7741 payload descriptor).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

namespace prescient::video::testing {

struct RtpVp8Packet {
  bool marker = false;
  int payload_type = 0;
  std::uint16_t sequence = 0;
  std::uint32_t timestamp = 0;
  std::uint32_t ssrc = 0;
  bool start_of_frame = false;  // VP8 descriptor S bit with partition index 0
  bool keyframe = false;        // only meaningful at the start of a frame: the VP8 header's P bit is 0
};

// nullopt when the packet is too short for the fixed header and the VP8 descriptor (no CSRC, no extension)
inline std::optional<RtpVp8Packet> parse(std::span<const std::uint8_t> p) {
  if (p.size() < 13 || (p[0] >> 6) != 2 || (p[0] & 0x1F) != 0) return std::nullopt;
  RtpVp8Packet out;
  out.marker = (p[1] & 0x80) != 0;
  out.payload_type = p[1] & 0x7F;
  out.sequence = static_cast<std::uint16_t>((p[2] << 8) | p[3]);
  out.timestamp = (std::uint32_t(p[4]) << 24) | (std::uint32_t(p[5]) << 16) | (std::uint32_t(p[6]) << 8) | p[7];
  out.ssrc = (std::uint32_t(p[8]) << 24) | (std::uint32_t(p[9]) << 16) | (std::uint32_t(p[10]) << 8) | p[11];
  std::size_t i = 12;
  const std::uint8_t d = p[i++];
  out.start_of_frame = (d & 0x10) != 0 && (d & 0x07) == 0;
  if (d & 0x80) {  // X: extension byte
    if (i >= p.size()) return std::nullopt;
    const std::uint8_t x = p[i++];
    if (x & 0x80) {  // I: picture id, 7 or 15 bits
      if (i >= p.size()) return std::nullopt;
      i += (p[i] & 0x80) ? 2 : 1;
    }
    if (x & 0x40) ++i;           // L: TL0PICIDX
    if (x & (0x20 | 0x10)) ++i;  // T / K: TID, Y, KEYIDX
  }
  if (i >= p.size()) return std::nullopt;
  out.keyframe = out.start_of_frame && (p[i] & 0x01) == 0;
  return out;
}

}  // namespace prescient::video::testing
