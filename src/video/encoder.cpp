// video/encoder.cpp: the RTP/VP8 encoder pipeline, its packet queue and its encode latency.
#include "prescient/video/encoder.hpp"

#include <algorithm>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "gst.hpp"

namespace prescient::video {

using detail::steady_now_ns;

struct RtpVp8Encoder::Impl {
  EncoderConfig config;
  GstElement* pipeline = nullptr;
  GstElement* src = nullptr;
  GstElement* sink = nullptr;
  GstElement* encoder = nullptr;
  GstClockTime frame_duration_ns = 0;

  std::mutex push_mutex;  // serialises push() (timestamps, the padded row copy)
  std::int64_t first_stamp_ns = 0;
  std::int64_t last_pts_ns = -1;
  std::vector<std::uint8_t> padded;  // rows rounded up to 4 bytes, when width * 3 is not a multiple of 4

  mutable std::mutex mutex;  // guards what follows (written by the appsink's streaming thread too)
  std::condition_variable encoded;
  std::deque<std::vector<std::uint8_t>> packets;  // produced, not drained yet
  std::vector<std::vector<std::uint8_t>> spare;   // drained packets' storage, reused
  std::deque<std::int64_t> push_ns;               // steady time of each pushed frame not fully out yet
  EncoderStats stats;
  double latency_sum_ms = 0.0;
  std::string error;  // the first error the pipeline posted

  // the appsink's new-sample signal (streaming thread): one RTP packet
  static GstFlowReturn on_new_sample(GstElement* appsink, gpointer user) {
    auto* self = static_cast<Impl*>(user);
    GstSample* sample = nullptr;
    g_signal_emit_by_name(appsink, "pull-sample", &sample);
    if (!sample) return GST_FLOW_EOS;
    GstBuffer* buffer = gst_sample_get_buffer(sample);
    GstMapInfo map;
    if (buffer && gst_buffer_map(buffer, &map, GST_MAP_READ)) {
      const std::int64_t now = steady_now_ns();
      const bool marker = map.size >= 2 && (map.data[1] & 0x80u) != 0;
      {
        std::lock_guard lock(self->mutex);
        std::vector<std::uint8_t> packet;
        if (!self->spare.empty()) {
          packet = std::move(self->spare.back());
          self->spare.pop_back();
        }
        packet.assign(map.data, map.data + map.size);
        self->packets.push_back(std::move(packet));
        ++self->stats.packets_out;
        self->stats.bytes_out += static_cast<std::int64_t>(map.size);
        if (marker && !self->push_ns.empty()) {
          const double ms = static_cast<double>(now - self->push_ns.front()) * 1e-6;
          self->push_ns.pop_front();
          ++self->stats.frames_encoded;
          self->stats.latency_last_ms = ms;
          self->stats.latency_max_ms = std::max(self->stats.latency_max_ms, ms);
          self->latency_sum_ms += ms;
          self->stats.latency_mean_ms = self->latency_sum_ms / static_cast<double>(self->stats.frames_encoded);
        }
      }
      gst_buffer_unmap(buffer, &map);
      if (marker) self->encoded.notify_all();
    }
    gst_sample_unref(sample);
    return GST_FLOW_OK;
  }

  // takes the pipeline's errors off its bus; throws the first one
  void check_bus() {
    for (;;) {
      const detail::BusMessage m = detail::pop_bus(pipeline);
      if (m.kind == detail::BusMessage::kNone) break;
      if (m.kind == detail::BusMessage::kError) {
        std::lock_guard lock(mutex);
        if (error.empty()) error = m.text;
      }
    }
    std::lock_guard lock(mutex);
    if (!error.empty()) throw std::runtime_error("video encoder: " + error);
  }

  ~Impl() {
    if (pipeline) detail::stop(pipeline);
    if (src) gst_object_unref(src);
    if (sink) gst_object_unref(sink);
    if (encoder) gst_object_unref(encoder);
    if (pipeline) gst_object_unref(pipeline);
  }
};

RtpVp8Encoder::RtpVp8Encoder(const EncoderConfig& config) : impl_(std::make_unique<Impl>()) {
  if (config.width_px <= 0 || config.height_px <= 0 || config.width_px % 2 != 0 || config.height_px % 2 != 0 ||
      !(config.fps > 0.0) || config.bitrate_kbps <= 0 || config.mtu_bytes < 100 || config.keyframe_interval < 1 ||
      config.max_backlog_frames < 1) {
    throw std::invalid_argument("video encoder: bad config (even positive sizes, fps > 0, bitrate > 0, mtu >= 100, "
                                "keyframe_interval >= 1, max_backlog_frames >= 1)");
  }
  Impl& m = *impl_;
  m.config = config;
  detail::require_elements({"appsrc", "videoconvert", "vp8enc", "rtpvp8pay", "appsink"}, "video encoder");
  int fps_n = 0, fps_d = 1;
  gst_util_double_to_fraction(config.fps, &fps_n, &fps_d);
  m.frame_duration_ns = static_cast<GstClockTime>(1e9 / config.fps);
  const std::string description =
      "appsrc name=src is-live=true format=time do-timestamp=false caps=\"video/x-raw,format=RGB,width=" +
      std::to_string(config.width_px) + ",height=" + std::to_string(config.height_px) +
      ",framerate=" + std::to_string(fps_n) + "/" + std::to_string(fps_d) +
      "\" ! videoconvert ! vp8enc name=enc deadline=1 cpu-used=" + std::to_string(config.cpu_used) +
      " end-usage=cbr target-bitrate=" + std::to_string(config.bitrate_kbps * 1000) +
      " keyframe-max-dist=" + std::to_string(config.keyframe_interval) +
      " lag-in-frames=0 error-resilient=default threads=1"
      " ! rtpvp8pay mtu=" + std::to_string(config.mtu_bytes) + " pt=" + std::to_string(kVp8PayloadType) +
      " ssrc=" + std::to_string(config.ssrc) + " picture-id-mode=15-bit"
      " ! appsink name=sink emit-signals=true sync=false async=false max-buffers=0 drop=false";
  m.pipeline = detail::launch(description, "video encoder");
  m.src = detail::element(m.pipeline, "src", "video encoder");
  m.sink = detail::element(m.pipeline, "sink", "video encoder");
  m.encoder = detail::element(m.pipeline, "enc", "video encoder");
  g_signal_connect(m.sink, "new-sample", G_CALLBACK(&Impl::on_new_sample), &m);
  detail::play(m.pipeline, "video encoder");
}

RtpVp8Encoder::~RtpVp8Encoder() = default;

const EncoderConfig& RtpVp8Encoder::config() const { return impl_->config; }

bool RtpVp8Encoder::push(std::span<const std::uint8_t> rgb, std::int64_t stamp_ns) {
  Impl& m = *impl_;
  const std::size_t row_bytes = static_cast<std::size_t>(m.config.width_px) * 3u;
  if (rgb.size() != row_bytes * static_cast<std::size_t>(m.config.height_px)) {
    throw std::invalid_argument("video encoder: push of " + std::to_string(rgb.size()) + " bytes, the config's " +
                                std::to_string(m.config.width_px) + " x " + std::to_string(m.config.height_px) +
                                " RGB frame has " +
                                std::to_string(row_bytes * static_cast<std::size_t>(m.config.height_px)));
  }
  m.check_bus();
  std::lock_guard push_lock(m.push_mutex);
  {
    std::lock_guard lock(m.mutex);
    if (static_cast<int>(m.push_ns.size()) >= m.config.max_backlog_frames) {
      ++m.stats.frames_dropped;
      return false;
    }
  }
  if (m.last_pts_ns < 0) m.first_stamp_ns = stamp_ns;
  std::int64_t pts = stamp_ns - m.first_stamp_ns;
  if (pts <= m.last_pts_ns) pts = m.last_pts_ns + 1;
  m.last_pts_ns = pts;

  std::span<const std::uint8_t> bytes = rgb;
  const std::size_t stride = static_cast<std::size_t>(detail::rgb_stride_bytes(m.config.width_px));
  if (stride != row_bytes) {
    m.padded.resize(stride * static_cast<std::size_t>(m.config.height_px));
    for (int y = 0; y < m.config.height_px; ++y) {
      std::memcpy(m.padded.data() + static_cast<std::size_t>(y) * stride,
                  rgb.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
    }
    bytes = m.padded;
  }
  {
    std::lock_guard lock(m.mutex);
    m.push_ns.push_back(steady_now_ns());
    ++m.stats.frames_pushed;
  }
  const GstFlowReturn ret = detail::push_copy(m.src, bytes, static_cast<GstClockTime>(pts), m.frame_duration_ns);
  if (ret != GST_FLOW_OK) {
    {
      std::lock_guard lock(m.mutex);
      m.push_ns.pop_back();
      --m.stats.frames_pushed;
    }
    m.check_bus();
    throw std::runtime_error(std::string("video encoder: appsrc refused the frame (") + gst_flow_get_name(ret) + ")");
  }
  return true;
}

int RtpVp8Encoder::drain(const std::function<void(std::span<const std::uint8_t>)>& sink) {
  Impl& m = *impl_;
  std::deque<std::vector<std::uint8_t>> ready;
  {
    std::lock_guard lock(m.mutex);
    ready.swap(m.packets);
  }
  for (const std::vector<std::uint8_t>& packet : ready) sink(packet);
  std::lock_guard lock(m.mutex);
  m.stats.packets_drained += static_cast<std::int64_t>(ready.size());
  for (std::vector<std::uint8_t>& packet : ready) {
    if (m.spare.size() < 64) m.spare.push_back(std::move(packet));
  }
  return static_cast<int>(ready.size());
}

bool RtpVp8Encoder::wait_encoded(std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  std::unique_lock lock(m.mutex);
  return m.encoded.wait_for(lock, timeout, [&] { return m.push_ns.empty() || !m.error.empty(); }) &&
         m.error.empty();
}

void RtpVp8Encoder::request_keyframe() {
  Impl& m = *impl_;
  // the upstream force-key-unit event of GstVideoEncoder (gst_video_event_new_upstream_force_key_unit, built by
  // hand: the video helper library is not a dependency)
  GstStructure* s = gst_structure_new("GstForceKeyUnit", "running-time", G_TYPE_UINT64, GST_CLOCK_TIME_NONE,
                                      "all-headers", G_TYPE_BOOLEAN, TRUE, "count", G_TYPE_UINT, 0u, nullptr);
  GstPad* pad = gst_element_get_static_pad(m.encoder, "src");
  gst_pad_send_event(pad, gst_event_new_custom(GST_EVENT_CUSTOM_UPSTREAM, s));
  gst_object_unref(pad);
}

EncoderStats RtpVp8Encoder::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace prescient::video
