// runtime/operator_view.cpp: the operator's recorded view.
#include "prescient/runtime/operator_view.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include "prescient/runtime/latency_series.hpp"
#include "prescient/video/decoder.hpp"
#include "prescient/video/file_writer.hpp"
#include "prescient/video/frame.hpp"

namespace prescient::runtime {

namespace {

// a few drawing primitives on an RGB buffer: hand-written, because a stick figure does not justify a 2-D graphics
// library (cairo) as a dependency of the operator process
struct Canvas {
  std::span<std::uint8_t> rgb;
  int w, h;
  void pixel(int x, int y, const std::array<std::uint8_t, 3>& c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)) * 3;
    rgb[i] = c[0];
    rgb[i + 1] = c[1];
    rgb[i + 2] = c[2];
  }
  void disc(double cx, double cy, double r, const std::array<std::uint8_t, 3>& c) {
    for (int y = static_cast<int>(cy - r); y <= static_cast<int>(cy + r); ++y)
      for (int x = static_cast<int>(cx - r); x <= static_cast<int>(cx + r); ++x)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) pixel(x, y, c);
  }
  void line(double x0, double y0, double x1, double y1, double width, const std::array<std::uint8_t, 3>& c) {
    const double len = std::hypot(x1 - x0, y1 - y0);
    const int steps = std::max(1, static_cast<int>(len));
    for (int k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      disc(x0 + t * (x1 - x0), y0 + t * (y1 - y0), width / 2.0, c);
    }
  }
};

int index_of(const std::vector<std::string>& names, const char* name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

}  // namespace

void draw_pose(const std::vector<std::string>& names, std::span<const double> v, int w, int h,
               std::span<std::uint8_t> rgb) {
  std::fill(rgb.begin(), rgb.end(), std::uint8_t{245});
  Canvas c{rgb, w, h};
  const double px_per_m = 1.0 / 0.005;
  const int half = w / 2;
  const double ground = h - 12.0;
  auto get = [&](const char* n, double fallback) {
    const int i = index_of(names, n);
    return i >= 0 && i < static_cast<int>(v.size()) && std::isfinite(v[static_cast<std::size_t>(i)]) ? v[static_cast<std::size_t>(i)] : fallback;
  };
  const double waist = get("waist_z", 0.6), com_x = get("com_x", 0.0), com_y = get("com_y", 0.0);
  const double rx = get("right_hand_x", 0.2), ry = get("right_hand_y", -0.15), rz = get("right_hand_z", 0.6);
  const double lx = get("left_hand_x", 0.2), ly = get("left_hand_y", 0.15), lz = get("left_hand_z", 0.6);
  const std::array<std::uint8_t, 3> grey{150, 150, 150}, body{40, 40, 40}, right{214, 39, 40}, left{31, 119, 180},
      com{44, 160, 44};
  for (int view = 0; view < 2; ++view) {
    const double ox = view == 0 ? half * 0.35 : half + half * 0.5;  // origin of the robot frame on screen
    // side view: screen x = x forward; front view: screen x = -y (the robot's left to the viewer's right)
    auto sx = [&](double x, double y) { return ox + (view == 0 ? x : -y) * px_per_m; };
    auto sy = [&](double z) { return ground - z * px_per_m; };
    c.line(view == 0 ? 4 : half + 4, ground, view == 0 ? half - 4 : w - 4, ground, 2, grey);
    const double shoulder_z = waist + 0.30, head_z = waist + 0.45;
    c.line(sx(0, 0), sy(0.0), sx(0, 0), sy(waist), 4, grey);           // legs
    c.line(sx(0, 0), sy(waist), sx(0, 0), sy(shoulder_z), 6, body);     // trunk
    c.disc(sx(0, 0), sy(head_z), 0.06 * px_per_m, body);                // head
    const double sy_r = view == 0 ? 0.0 : -0.11, sy_l = view == 0 ? 0.0 : 0.11;
    c.line(sx(0, sy_r), sy(shoulder_z), sx(rx, ry), sy(rz), 3, right);
    c.line(sx(0, sy_l), sy(shoulder_z), sx(lx, ly), sy(lz), 3, left);
    c.disc(sx(rx, ry), sy(rz), 5, right);
    c.disc(sx(lx, ly), sy(lz), 5, left);
    c.disc(sx(com_x, com_y), ground, 4, com);  // CoM ground projection
  }
}

struct OperatorView::Impl {
  OperatorViewConfig config;
  std::vector<std::string> names;
  std::function<int(std::span<double>)> current;
  video::RtpVp8Decoder decoder;
  video::VideoFileWriter writer;
  std::ofstream frames;
  std::thread thread;
  std::atomic<bool> stop{false};
  bool finished = false;
  mutable std::mutex stats_mutex;
  std::uint64_t shown = 0, ids_read = 0, ids_missing = 0, write_errors = 0;
  std::int64_t last_id = -1;
  std::string error;
  // the capture stamps of recent frames by id (receive thread writes, view thread reads): a ring, id % size
  static constexpr std::size_t kStamps = 1024;
  mutable std::mutex stamps_mutex;
  std::array<std::pair<std::uint64_t, std::int64_t>, kStamps> stamps{};
  LatencySeries capture_to_shown;  // under stats_mutex

  Impl(const OperatorViewConfig& c, std::vector<std::string> n, std::function<int(std::span<double>)> cur)
      : config(c),
        names(std::move(n)),
        current(std::move(cur)),
        decoder(video::DecoderConfig{c.camera_width_px, c.camera_height_px, c.latency_ms}),
        writer(c.video_path, c.pose_width_px + c.camera_width_px, c.camera_height_px, c.fps),
        frames(c.frames_csv) {
    if (!frames) throw std::runtime_error("cannot write " + c.frames_csv);
    frames << "shown_ns,frame_id,capture_to_shown_s\n";
    thread = std::thread([this] { loop(); });
  }

  void loop() {
    video::Frame decoded, pose, out;
    pose.width_px = config.pose_width_px;
    pose.height_px = config.camera_height_px;
    pose.rgb.assign(static_cast<std::size_t>(pose.width_px) * static_cast<std::size_t>(pose.height_px) * 3, 0);
    std::vector<double> command(names.size(), 0.0);
    while (!stop.load()) {
      if (!decoder.pop(decoded)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        continue;
      }
      const std::int64_t shown_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::steady_clock::now().time_since_epoch()).count();
      const std::optional<std::uint64_t> id = video::read_frame_id(decoded.rgb, decoded.width_px, decoded.height_px);
      const int n = current(command);
      draw_pose(names, std::span<const double>(command.data(), static_cast<std::size_t>(n)), pose.width_px,
                pose.height_px, pose.rgb);
      const std::array<video::ImageView, 2> parts{video::view(pose), video::view(decoded)};
      video::side_by_side(parts, out);
      try {
        if (out.width_px == config.pose_width_px + config.camera_width_px && out.height_px == config.camera_height_px)
          writer.write(out.rgb);
      } catch (const std::exception& e) {
        std::lock_guard lock(stats_mutex);
        ++write_errors;
        error = e.what();
      }
      double latency_s = std::numeric_limits<double>::quiet_NaN();
      if (id) {
        std::lock_guard lock(stamps_mutex);
        const auto& [stamped_id, captured_ns] = stamps[static_cast<std::size_t>(*id % kStamps)];
        if (stamped_id == *id && captured_ns != 0) latency_s = static_cast<double>(shown_ns - captured_ns) * 1e-9;
      }
      frames << shown_ns << ',' << (id ? static_cast<std::int64_t>(*id) : -1) << ',';
      if (std::isfinite(latency_s)) frames << latency_s;
      frames << '\n';
      std::lock_guard lock(stats_mutex);
      capture_to_shown.add(latency_s);
      ++shown;
      if (id) {
        ++ids_read;
        last_id = static_cast<std::int64_t>(*id);
      } else {
        ++ids_missing;
      }
    }
  }
};

OperatorView::OperatorView(const OperatorViewConfig& config, std::vector<std::string> names,
                           std::function<int(std::span<double>)> current_command)
    : impl_(std::make_unique<Impl>(config, std::move(names), std::move(current_command))) {}

OperatorView::~OperatorView() {
  try {
    finish();
  } catch (const std::exception&) {
  }
}

void OperatorView::on_rtp(std::span<const std::uint8_t> datagram, std::int64_t) { impl_->decoder.push_rtp(datagram); }

bool OperatorView::take_keyframe_request() { return impl_->decoder.take_keyframe_request(); }

void OperatorView::on_frame_captured(std::uint64_t frame_id, std::int64_t captured_ns) {
  std::lock_guard lock(impl_->stamps_mutex);
  impl_->stamps[static_cast<std::size_t>(frame_id % Impl::kStamps)] = {frame_id, captured_ns};
}

void OperatorView::finish() {
  Impl& m = *impl_;
  if (m.finished) return;
  m.finished = true;
  m.stop.store(true);
  if (m.thread.joinable()) m.thread.join();
  m.frames.close();
  m.writer.finish();
}

nlohmann::json OperatorView::summary() const {
  const Impl& m = *impl_;
  const video::DecoderStats d = m.decoder.stats();
  std::lock_guard lock(m.stats_mutex);
  return {{"frames_shown", m.shown},
          {"ids_read", m.ids_read},
          {"ids_unreadable", m.ids_missing},
          {"last_id", m.last_id},
          {"capture_to_shown_s", m.capture_to_shown.to_json()},
          {"write_errors", m.write_errors},
          {"error", m.error},
          {"decoder",
           {{"packets_in", d.packets_in}, {"malformed", d.malformed}, {"foreign", d.foreign},
            {"packets_missing", d.packets_missing}, {"keyframe_requests", d.keyframe_requests},
            {"frames_out", d.frames_out}, {"frames_dropped", d.frames_dropped}, {"errors", d.errors},
            {"last_error", d.last_error}}},
          {"video_path", m.config.video_path}};
}

}  // namespace prescient::runtime
