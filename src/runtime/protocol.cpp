// runtime/protocol.cpp: telling the link's datagrams apart.
#include "prescient/runtime/protocol.hpp"

#include "prescient/net/clock_sync.hpp"
#include "prescient/net/command_packet.hpp"

namespace prescient::runtime {

DatagramKind classify(std::span<const std::uint8_t> datagram) {
  if (datagram.size() >= 12 && (datagram[0] & 0xC0u) == 0x80u) return DatagramKind::kRtp;  // RTP v2 header: 12 bytes
  if (datagram.size() < 4) return DatagramKind::kUnknown;
  const std::uint32_t magic = net::wire::get_u32(datagram, 0);
  if (magic == net::kCommandMagic) return DatagramKind::kCommand;
  if (magic == net::kStateMagic) return DatagramKind::kState;
  if (magic == net::kLinkReportMagic) return DatagramKind::kLinkReport;
  if (magic == net::kSyncRequestMagic) return DatagramKind::kSyncRequest;
  if (magic == net::kSyncResponseMagic) return DatagramKind::kSyncResponse;
  if (magic == kKeyframeRequestMagic) return DatagramKind::kKeyframeRequest;
  return DatagramKind::kUnknown;
}

const char* to_string(DatagramKind kind) {
  switch (kind) {
    case DatagramKind::kCommand: return "command";
    case DatagramKind::kState: return "state";
    case DatagramKind::kLinkReport: return "link_report";
    case DatagramKind::kSyncRequest: return "sync_request";
    case DatagramKind::kSyncResponse: return "sync_response";
    case DatagramKind::kKeyframeRequest: return "keyframe_request";
    case DatagramKind::kRtp: return "rtp";
    case DatagramKind::kUnknown: break;
  }
  return "unknown";
}

std::size_t encode_keyframe_request(std::uint64_t sequence, net::HmacKey* key, std::span<std::uint8_t> out) {
  const std::size_t total = net::frame_bytes(kKeyframeRequestBytes, 0, key != nullptr);
  if (total == 0 || out.size() < total) return 0;
  net::write_header(out, kKeyframeRequestMagic, 0, key != nullptr);
  net::wire::put_u64(out, 8, sequence);
  return net::seal(out, kKeyframeRequestBytes, key);
}

net::PacketStatus decode_keyframe_request(std::span<const std::uint8_t> datagram, net::HmacKey* key,
                                          net::ReplayWindow* window, std::uint64_t& sequence) {
  int count = 0;
  const net::PacketStatus st = net::check_frame(datagram, kKeyframeRequestMagic, kKeyframeRequestBytes, 0, key, count);
  if (st != net::PacketStatus::kOk) return st;
  const std::uint64_t seq = net::wire::get_u64(datagram, 8);
  if (window) {
    if (!window->is_fresh(seq)) return net::PacketStatus::kReplay;
    window->accept(seq);
  }
  sequence = seq;
  return net::PacketStatus::kOk;
}

const char* meta_name(int meta) {
  switch (meta) {
    case kMetaMode: return "mode";
    case kMetaTask: return "task";
    case kMetaAlpha: return "alpha";
    case kMetaTauF: return "tau_f_s";
    case kMetaTauB: return "tau_b_s";
    case kMetaSafety: return "safety";
    case kMetaCompensated: return "compensated";
    case kMetaFrameId: return "frame_id";
    case kMetaCompensatorStart: return "compensator_start_s";
    case kMetaCompensatorEnd: return "compensator_end_s";
    case kMetaControllerEnd: return "controller_end_s";
    case kMetaPhysicsEnd: return "physics_end_s";
    case kMetaTickLate: return "tick_late_s";
    case kMetaDeadlineMisses: return "deadline_misses";
    case kMetaTicks: return "ticks";
    default: break;
  }
  return "unknown";
}

}  // namespace prescient::runtime
