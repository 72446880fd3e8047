// video/bench.cpp: the video stream's per-frame benchmarks.
#include "prescient/video/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>

#include <time.h>

#include "prescient/video/decoder.hpp"
#include "prescient/video/encoder.hpp"
#include "prescient/video/frame.hpp"

namespace prescient::video {
namespace {

using Clock = std::chrono::steady_clock;

// frame t of a moving colour pattern (what the tests use too), id stamped
std::vector<std::uint8_t> moving_pattern(int w, int h, int t) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3u);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + std::size_t(x)) * 3u;
      const double u = 0.05 * (x - 3 * t), v = 0.07 * (y - 2 * t);
      p[0] = static_cast<std::uint8_t>(128.0 + 90.0 * std::sin(u) * std::cos(v));
      p[1] = static_cast<std::uint8_t>(128.0 + 90.0 * std::sin(0.5 * u + v));
      p[2] = static_cast<std::uint8_t>(128.0 + 90.0 * std::cos(0.3 * u - 0.6 * v));
    }
  }
  stamp_frame_id(rgb, w, h, std::uint64_t(t));
  return rgb;
}

core::BenchRecord record(std::string name, std::vector<double> us, std::string note) {
  std::sort(us.begin(), us.end());
  core::BenchRecord r;
  r.name = std::move(name);
  r.n = static_cast<int>(us.size());
  r.median_us = us.empty() ? 0.0 : us[us.size() / 2];
  r.p99_us = us.empty() ? 0.0 : us[std::min(us.size() - 1, static_cast<std::size_t>(0.99 * double(us.size())))];
  r.note = std::move(note);
  return r;
}

// CPU time of the whole process (every GStreamer thread) [ms]
double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

double us_since(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

}  // namespace

std::vector<core::BenchRecord> run_video_benchmarks(bool quick) {
  const int n = quick ? 20 : 300;
  constexpr int kW = 640, kH = 240, kPatterns = 30;
  std::vector<std::vector<std::uint8_t>> frames;
  for (int t = 0; t < kPatterns; ++t) frames.push_back(moving_pattern(kW, kH, t));
  std::vector<core::BenchRecord> out;

  // encode: push alone, and push -> last packet out, a frame at a time (30 fps pacing is not needed: one frame
  // is in flight at a time)
  EncoderConfig config;
  RtpVp8Encoder encoder(config);
  std::vector<std::vector<std::vector<std::uint8_t>>> packets_of_frame;  // for the decoder
  std::vector<double> push_us, encode_us;
  std::int64_t stamp_ns = 0;
  const int warmup = 10;
  double cpu_start_ms = 0.0;
  for (int i = 0; i < warmup + n; ++i) {
    if (i == warmup) cpu_start_ms = process_cpu_ms();
    const Clock::time_point t0 = Clock::now();
    encoder.push(frames[std::size_t(i % kPatterns)], stamp_ns);
    const double pushed = us_since(t0);
    if (!encoder.wait_encoded(std::chrono::seconds(5))) throw std::runtime_error("video bench: encoder timeout");
    const double encoded = us_since(t0);
    stamp_ns += 33'333'333;
    std::vector<std::vector<std::uint8_t>> packets;
    encoder.drain([&](std::span<const std::uint8_t> p) { packets.emplace_back(p.begin(), p.end()); });
    packets_of_frame.push_back(std::move(packets));
    if (i >= warmup) {
      push_us.push_back(pushed);
      encode_us.push_back(encoded);
    }
  }
  const double encode_cpu_ms = (process_cpu_ms() - cpu_start_ms) / n;
  const EncoderStats es = encoder.stats();
  char note[200];
  std::snprintf(note, sizeof note, "push() of a 640x240 RGB frame (copy into a GstBuffer), returns before encoding");
  out.push_back(record("video_push_640x240", push_us, note));
  std::snprintf(note, sizeof note,
                "push -> last RTP packet out: videoconvert + vp8enc (realtime, cpu-used 8) + rtpvp8pay; "
                "%.2f ms CPU/frame, %.0f B/frame, %.1f packets/frame at %d kbps",
                encode_cpu_ms, double(es.bytes_out) / double(es.frames_encoded),
                double(es.packets_out) / double(es.frames_encoded), config.bitrate_kbps);
  out.push_back(record("video_encode_640x240", encode_us, note));

  // decode: the first packet of a frame in -> its RGB frame popped
  DecoderConfig decoder_config;
  decoder_config.latency_ms = 0;
  decoder_config.max_ready_frames = 4;
  RtpVp8Decoder decoder(decoder_config);
  std::vector<double> decode_us;
  Frame frame;
  for (std::size_t i = 0; i < packets_of_frame.size(); ++i) {
    if (i == std::size_t(warmup)) cpu_start_ms = process_cpu_ms();
    const Clock::time_point t0 = Clock::now();
    for (const auto& p : packets_of_frame[i]) decoder.push_rtp(p);
    bool got = false;
    while (!(got = decoder.pop(frame)) && Clock::now() - t0 < std::chrono::seconds(2)) {
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    const double us = us_since(t0);
    if (got && i >= std::size_t(warmup)) decode_us.push_back(us);
  }
  const double decode_cpu_ms = (process_cpu_ms() - cpu_start_ms) / n;
  std::snprintf(note, sizeof note,
                "first RTP packet in -> RGB frame popped: rtpjitterbuffer (latency 0) + rtpvp8depay + vp8dec + "
                "videoconvert (polled every 0.1 ms); %.2f ms CPU/frame",
                decode_cpu_ms);
  out.push_back(record("video_decode_640x240", decode_us, note));

  std::vector<std::uint8_t> stamped = frames[0];
  std::uint64_t id = 0;
  out.push_back(core::measure(
      "video_frame_id", quick ? 200 : 20000,
      [&] {
        stamp_frame_id(stamped, kW, kH, ++id);
        if (read_frame_id(stamped, kW, kH) != id) throw std::runtime_error("video bench: id strip mismatch");
      },
      10, "stamp + read + check the 256x24 id strip"));

  const std::vector<std::uint8_t> camera(320u * 240u * 3u, 90);
  const ImageView parts[] = {{camera, 320, 240}, {camera, 320, 240}};
  Frame composed;
  out.push_back(core::measure("video_side_by_side", quick ? 200 : 5000, [&] { side_by_side(parts, composed); }, 10,
                              "two 320x240 cameras into one 640x240 frame"));
  return out;
}

}  // namespace prescient::video
