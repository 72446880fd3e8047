// video/file_writer.cpp: the WebM (VP8) file pipeline, its back pressure and its end of stream.
#include "prescient/video/file_writer.hpp"

#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

#include "gst.hpp"

namespace prescient::video {

struct VideoFileWriter::Impl {
  std::string path;
  int width_px = 0, height_px = 0;
  double fps = 0.0;
  GstElement* pipeline = nullptr;
  GstElement* src = nullptr;
  std::int64_t frames = 0;
  bool finished = false;
  std::vector<std::uint8_t> padded;

  [[noreturn]] void fail(const std::string& what) {
    finished = true;
    detail::stop(pipeline);
    throw std::runtime_error("video file " + path + ": " + what);
  }
  void check_bus() {
    for (;;) {
      const detail::BusMessage m = detail::pop_bus(pipeline);
      if (m.kind == detail::BusMessage::kNone) return;
      if (m.kind == detail::BusMessage::kError) fail(m.text);
    }
  }
  ~Impl() {
    if (pipeline) detail::stop(pipeline);
    if (src) gst_object_unref(src);
    if (pipeline) gst_object_unref(pipeline);
  }
};

VideoFileWriter::VideoFileWriter(const std::string& path, int width_px, int height_px, double fps, int bitrate_kbps)
    : impl_(std::make_unique<Impl>()) {
  if (width_px <= 0 || height_px <= 0 || width_px % 2 != 0 || height_px % 2 != 0 || !(fps > 0.0) ||
      bitrate_kbps <= 0) {
    throw std::invalid_argument("video file " + path + ": even positive sizes, fps > 0 and bitrate > 0 needed");
  }
  Impl& m = *impl_;
  m.path = path;
  m.width_px = width_px;
  m.height_px = height_px;
  m.fps = fps;
  detail::require_elements({"appsrc", "videoconvert", "vp8enc", "webmmux", "filesink"}, "video file writer");
  int fps_n = 0, fps_d = 1;
  gst_util_double_to_fraction(fps, &fps_n, &fps_d);
  const std::string description =
      "appsrc name=src format=time caps=\"video/x-raw,format=RGB,width=" + std::to_string(width_px) +
      ",height=" + std::to_string(height_px) + ",framerate=" + std::to_string(fps_n) + "/" + std::to_string(fps_d) +
      "\" ! videoconvert ! vp8enc deadline=1 cpu-used=4 end-usage=vbr target-bitrate=" +
      std::to_string(bitrate_kbps * 1000) + " keyframe-max-dist=" + std::to_string(static_cast<int>(fps * 2.0) + 1) +
      " ! webmmux ! filesink name=file";
  m.pipeline = detail::launch(description, "video file writer");
  m.src = detail::element(m.pipeline, "src", "video file writer");
  GstElement* file = detail::element(m.pipeline, "file", "video file writer");
  g_object_set(file, "location", path.c_str(), nullptr);
  gst_object_unref(file);
  detail::play(m.pipeline, ("video file " + path).c_str());
}

VideoFileWriter::~VideoFileWriter() {
  try {
    finish();
  } catch (const std::exception&) {  // the destructor cannot report: call finish() to see errors
  }
}

void VideoFileWriter::write(std::span<const std::uint8_t> rgb, std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  const std::size_t row_bytes = static_cast<std::size_t>(m.width_px) * 3u;
  if (rgb.size() != row_bytes * static_cast<std::size_t>(m.height_px)) {
    throw std::invalid_argument("video file " + m.path + ": a frame of " + std::to_string(rgb.size()) +
                                " bytes, " + std::to_string(m.width_px) + " x " + std::to_string(m.height_px) +
                                " RGB needs " + std::to_string(row_bytes * static_cast<std::size_t>(m.height_px)));
  }
  if (m.finished) throw std::runtime_error("video file " + m.path + ": write after finish");
  // back pressure: wait while a few frames are still queued in front of the encoder
  const std::size_t stride = static_cast<std::size_t>(detail::rgb_stride_bytes(m.width_px));
  const guint64 limit = 4u * stride * static_cast<std::size_t>(m.height_px);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    m.check_bus();
    guint64 queued = 0;
    g_object_get(m.src, "current-level-bytes", &queued, nullptr);
    if (queued < limit) break;
    if (std::chrono::steady_clock::now() > deadline) m.fail("the encoder did not take a frame within the timeout");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::span<const std::uint8_t> bytes = rgb;
  if (stride != row_bytes) {
    m.padded.resize(stride * static_cast<std::size_t>(m.height_px));
    for (int y = 0; y < m.height_px; ++y) {
      std::memcpy(m.padded.data() + static_cast<std::size_t>(y) * stride,
                  rgb.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
    }
    bytes = m.padded;
  }
  const auto pts = static_cast<GstClockTime>(static_cast<double>(m.frames) * 1e9 / m.fps);
  const auto next = static_cast<GstClockTime>(static_cast<double>(m.frames + 1) * 1e9 / m.fps);
  const GstFlowReturn ret = detail::push_copy(m.src, bytes, pts, next - pts);
  if (ret != GST_FLOW_OK) {
    m.check_bus();
    m.fail(std::string("appsrc refused the frame (") + gst_flow_get_name(ret) + ")");
  }
  ++m.frames;
}

void VideoFileWriter::finish(std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  if (m.finished) return;
  m.finished = true;
  GstFlowReturn ret = GST_FLOW_OK;
  g_signal_emit_by_name(m.src, "end-of-stream", &ret);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0)) m.fail("no end of stream within the timeout");
    const detail::BusMessage msg = detail::pop_bus(m.pipeline, left);
    if (msg.kind == detail::BusMessage::kEos) break;
    if (msg.kind == detail::BusMessage::kError) m.fail(msg.text);
  }
  detail::stop(m.pipeline);
}

std::int64_t VideoFileWriter::frames() const { return impl_->frames; }

}  // namespace prescient::video
