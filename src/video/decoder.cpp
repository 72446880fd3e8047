// video/decoder.cpp: the RTP/VP8 decoder pipeline, RTP header checks, the queue of decoded frames.
#include "prescient/video/decoder.hpp"

#include <algorithm>
#include <cstring>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "gst.hpp"

namespace prescient::video {

bool is_well_formed_rtp(std::span<const std::uint8_t> packet) {
  constexpr std::size_t kFixedHeaderBytes = 12;
  if (packet.size() < kFixedHeaderBytes) return false;
  if ((packet[0] >> 6) != 2) return false;
  const bool padding = (packet[0] & 0x20u) != 0;
  const bool extension = (packet[0] & 0x10u) != 0;
  const std::size_t csrc_count = packet[0] & 0x0Fu;
  std::size_t header = kFixedHeaderBytes + 4 * csrc_count;
  if (extension) {
    if (packet.size() < header + 4) return false;
    const std::size_t words = (std::size_t(packet[header + 2]) << 8) | packet[header + 3];
    header += 4 + 4 * words;
  }
  std::size_t padding_bytes = 0;
  if (padding) {
    padding_bytes = packet.back();
    if (padding_bytes == 0) return false;
  }
  return packet.size() > header + padding_bytes;  // a non-empty payload
}

namespace {
constexpr std::uint64_t kMaxQueuedBytes = 4u << 20;  // in front of the jitter buffer
}  // namespace

struct RtpVp8Decoder::Impl {
  DecoderConfig config;
  GstElement* pipeline = nullptr;
  GstElement* src = nullptr;
  GstElement* sink = nullptr;

  std::mutex push_mutex;  // serialises push_rtp() (and the restart after an error)

  mutable std::mutex mutex;  // guards what follows (written by the appsink's streaming thread too)
  std::deque<Frame> ready;   // decoded, not popped yet
  std::vector<Frame> spare;  // storage of popped and dropped frames, reused
  DecoderStats stats;
  bool have_sequence = false;
  std::uint16_t highest_sequence = 0;
  bool loss_seen = false;                  // since the last keyframe request
  std::int64_t first_packet_ns = -1;       // steady clock
  std::int64_t last_request_ns = -1;

  // the appsink's new-sample signal (streaming thread): one decoded RGB frame
  static GstFlowReturn on_new_sample(GstElement* appsink, gpointer user) {
    auto* self = static_cast<Impl*>(user);
    GstSample* sample = nullptr;
    g_signal_emit_by_name(appsink, "pull-sample", &sample);
    if (!sample) return GST_FLOW_EOS;
    GstBuffer* buffer = gst_sample_get_buffer(sample);
    GstCaps* caps = gst_sample_get_caps(sample);
    int width = 0, height = 0;
    if (caps && gst_caps_get_size(caps) > 0) {
      const GstStructure* s = gst_caps_get_structure(caps, 0);
      gst_structure_get_int(s, "width", &width);
      gst_structure_get_int(s, "height", &height);
    }
    GstMapInfo map;
    const std::size_t stride = static_cast<std::size_t>(detail::rgb_stride_bytes(width));
    const std::size_t row_bytes = static_cast<std::size_t>(width) * 3u;
    if (buffer && width > 0 && height > 0 && gst_buffer_map(buffer, &map, GST_MAP_READ)) {
      if (map.size >= stride * static_cast<std::size_t>(height - 1) + row_bytes) {
        Frame frame;
        {
          std::lock_guard lock(self->mutex);
          if (!self->spare.empty()) {
            frame = std::move(self->spare.back());
            self->spare.pop_back();
          }
        }
        frame.width_px = width;
        frame.height_px = height;
        frame.rgb.resize(row_bytes * static_cast<std::size_t>(height));
        for (int y = 0; y < height; ++y) {
          std::memcpy(frame.rgb.data() + static_cast<std::size_t>(y) * row_bytes,
                      map.data + static_cast<std::size_t>(y) * stride, row_bytes);
        }
        std::lock_guard lock(self->mutex);
        self->ready.push_back(std::move(frame));
        ++self->stats.frames_out;
        while (static_cast<int>(self->ready.size()) > self->config.max_ready_frames) {
          self->spare.push_back(std::move(self->ready.front()));
          self->ready.pop_front();
          ++self->stats.frames_dropped;
        }
      }
      gst_buffer_unmap(buffer, &map);
    }
    gst_sample_unref(sample);
    return GST_FLOW_OK;
  }

  // takes the pipeline's messages off its bus: warnings are counted, an error is counted and restarts the pipeline
  void check_bus() {
    bool restart = false;
    for (;;) {
      const detail::BusMessage m = detail::pop_bus(pipeline);
      if (m.kind == detail::BusMessage::kNone) break;
      std::lock_guard lock(mutex);
      if (m.kind == detail::BusMessage::kError) {
        ++stats.errors;
        restart = true;
      } else if (m.kind == detail::BusMessage::kWarning) {
        ++stats.warnings;
      }
      if (!m.text.empty()) stats.last_error = m.text;
    }
    if (restart) {
      detail::stop(pipeline);
      try {
        detail::play(pipeline, "video decoder");
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex);
        ++stats.errors;
        stats.last_error = e.what();
      }
    }
  }

  ~Impl() {
    if (pipeline) detail::stop(pipeline);
    if (src) gst_object_unref(src);
    if (sink) gst_object_unref(sink);
    if (pipeline) gst_object_unref(pipeline);
  }
};

RtpVp8Decoder::RtpVp8Decoder(const DecoderConfig& config) : impl_(std::make_unique<Impl>()) {
  if (config.latency_ms < 0 || config.max_ready_frames < 1 || config.payload_type < 0 || config.payload_type > 127) {
    throw std::invalid_argument("video decoder: bad config (latency_ms >= 0, max_ready_frames >= 1, payload type "
                                "0..127)");
  }
  Impl& m = *impl_;
  m.config = config;
  detail::require_elements({"appsrc", "rtpjitterbuffer", "rtpvp8depay", "vp8dec", "videoconvert", "appsink"},
                           "video decoder");
  const std::string description =
      "appsrc name=src is-live=true format=time do-timestamp=true "
      "caps=\"application/x-rtp,media=(string)video,clock-rate=(int)90000,encoding-name=(string)VP8,payload=(int)" +
      std::to_string(config.payload_type) +
      "\" ! rtpjitterbuffer name=jitter latency=" + std::to_string(config.latency_ms) +
      " ! rtpvp8depay ! vp8dec max-errors=-1 ! videoconvert ! video/x-raw,format=RGB"
      " ! appsink name=sink emit-signals=true max-buffers=0 drop=false sync=false async=false";
  m.pipeline = detail::launch(description, "video decoder");
  m.src = detail::element(m.pipeline, "src", "video decoder");
  m.sink = detail::element(m.pipeline, "sink", "video decoder");
  g_signal_connect(m.sink, "new-sample", G_CALLBACK(&Impl::on_new_sample), &m);
  detail::play(m.pipeline, "video decoder");
}

RtpVp8Decoder::~RtpVp8Decoder() = default;

const DecoderConfig& RtpVp8Decoder::config() const { return impl_->config; }

void RtpVp8Decoder::push_rtp(std::span<const std::uint8_t> packet) {
  Impl& m = *impl_;
  std::lock_guard push_lock(m.push_mutex);
  {
    std::lock_guard lock(m.mutex);
    ++m.stats.packets_in;
    if (!is_well_formed_rtp(packet)) {
      ++m.stats.malformed;
      return;
    }
    const int payload_type = packet[1] & 0x7F;
    const std::uint32_t ssrc = (std::uint32_t(packet[8]) << 24) | (std::uint32_t(packet[9]) << 16) |
                               (std::uint32_t(packet[10]) << 8) | std::uint32_t(packet[11]);
    if (payload_type != m.config.payload_type || (m.config.ssrc != 0 && ssrc != m.config.ssrc)) {
      ++m.stats.foreign;
      return;
    }
    const auto sequence = static_cast<std::uint16_t>((packet[2] << 8) | packet[3]);
    if (!m.have_sequence) {
      m.have_sequence = true;
      m.highest_sequence = sequence;
      m.first_packet_ns = detail::steady_now_ns();
    } else {
      const auto ahead = static_cast<std::int16_t>(static_cast<std::uint16_t>(sequence - m.highest_sequence));
      if (ahead > 0) {  // a packet behind the highest (reordered, duplicated) changes nothing
        if (ahead > 1) {
          m.stats.packets_missing += ahead - 1;
          m.loss_seen = true;
        }
        m.highest_sequence = sequence;
      }
    }
  }
  m.check_bus();
  guint64 queued = 0;
  g_object_get(m.src, "current-level-bytes", &queued, nullptr);
  if (queued > kMaxQueuedBytes) {
    std::lock_guard lock(m.mutex);
    ++m.stats.backlog_dropped;
    return;
  }
  detail::push_copy(m.src, packet, GST_CLOCK_TIME_NONE, GST_CLOCK_TIME_NONE);
}

bool RtpVp8Decoder::pop(Frame& out) {
  Impl& m = *impl_;
  std::lock_guard lock(m.mutex);
  if (m.ready.empty()) return false;
  std::swap(out, m.ready.front());
  m.spare.push_back(std::move(m.ready.front()));
  m.ready.pop_front();
  ++m.stats.frames_popped;
  return true;
}

bool RtpVp8Decoder::take_keyframe_request() {
  Impl& m = *impl_;
  std::lock_guard lock(m.mutex);
  const std::int64_t now = detail::steady_now_ns();
  const std::int64_t interval_ns = std::int64_t(m.config.keyframe_request_interval_ms) * 1'000'000;
  if (m.last_request_ns >= 0 && now - m.last_request_ns < interval_ns) return false;
  const bool no_frame_yet = m.first_packet_ns >= 0 && m.stats.frames_out == 0 && now - m.first_packet_ns >= interval_ns;
  if (!m.loss_seen && !no_frame_yet) return false;
  m.loss_seen = false;
  m.last_request_ns = now;
  ++m.stats.keyframe_requests;
  return true;
}

DecoderStats RtpVp8Decoder::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace prescient::video
