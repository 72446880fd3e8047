// tests/runtime/operator_view_test.cpp: the operator's view records the robot's frames as they decode, with their
// ids, next to the operator's pose.
#include "prescient/runtime/operator_view.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "prescient/video/encoder.hpp"
#include "prescient/video/frame.hpp"

namespace prescient::runtime {
namespace {

TEST(DrawPose, HandsAreDrawnWhereTheCommandPutsThem) {
  const std::vector<std::string> names = {"right_hand_x", "right_hand_y", "right_hand_z", "waist_z"};
  std::vector<std::uint8_t> rgb(320 * 240 * 3);
  const std::vector<double> a = {0.3, -0.2, 0.6, 0.55}, b = {0.1, -0.2, 0.9, 0.55};
  draw_pose(names, a, 320, 240, rgb);
  // side view: origin at x = 56 px, 1 px = 5 mm, ground at y = 228: the right hand's disc (red) at (116, 108)
  auto red_at = [&](int x, int y) {
    const std::size_t i = (static_cast<std::size_t>(y) * 320 + static_cast<std::size_t>(x)) * 3;
    return rgb[i] > 150 && rgb[i + 1] < 80 && rgb[i + 2] < 80;
  };
  EXPECT_TRUE(red_at(116, 108));
  EXPECT_FALSE(red_at(76, 48));
  draw_pose(names, b, 320, 240, rgb);
  EXPECT_TRUE(red_at(76, 48));
  EXPECT_FALSE(red_at(116, 108));
}

TEST(OperatorView, RecordsEveryDecodedFrameWithItsId) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "prescient_operator_view_test";
  std::filesystem::create_directories(dir);
  OperatorViewConfig cfg;
  cfg.video_path = (dir / "view.webm").string();
  cfg.frames_csv = (dir / "frames.csv").string();
  cfg.latency_ms = 20;
  const std::vector<std::string> names = {"right_hand_x", "right_hand_y", "right_hand_z"};
  int calls = 0;
  {
    OperatorView view(cfg, names, [&](std::span<double> out) {
      ++calls;
      out[0] = 0.2;
      out[1] = -0.1;
      out[2] = 0.7;
      return 3;
    });
    video::EncoderConfig ec;
    video::RtpVp8Encoder encoder(ec);
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(ec.width_px * ec.height_px * 3));
    for (int k = 1; k <= 45; ++k) {
      for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>((i / 3 + 7 * static_cast<std::size_t>(k)) % 200);
      video::stamp_frame_id(rgb, ec.width_px, ec.height_px, static_cast<std::uint64_t>(k));
      // the capture stamps of the odd frames only (as states that were lost would leave some frames without one)
      if (k % 2 == 1)
        view.on_frame_captured(static_cast<std::uint64_t>(k), std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                                  std::chrono::steady_clock::now().time_since_epoch())
                                                                  .count());
      encoder.push(rgb, k * 33'333'333LL);
      encoder.drain([&](std::span<const std::uint8_t> p) { view.on_rtp(p, 0); });
      std::this_thread::sleep_for(std::chrono::milliseconds(33));
    }
    ASSERT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
    encoder.drain([&](std::span<const std::uint8_t> p) { view.on_rtp(p, 0); });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    view.finish();
    const nlohmann::json s = view.summary();
    std::printf("[ figures ] %s\n", s.dump().c_str());
    EXPECT_GE(s["frames_shown"].get<int>(), 43);
    EXPECT_EQ(s["ids_read"].get<int>(), s["frames_shown"].get<int>());
    EXPECT_EQ(s["last_id"].get<int>(), 45);
    EXPECT_EQ(s["write_errors"].get<int>(), 0);
    // every odd frame shown has its latency from capture to display: encode + decode + a 20 ms jitter buffer
    const nlohmann::json& lat = s["capture_to_shown_s"];
    EXPECT_GE(lat["count"].get<int>(), 21);
    EXPECT_LE(lat["count"].get<int>(), 23);
    EXPECT_GT(lat["min"].get<double>(), 0.0);
    EXPECT_LT(lat["p50"].get<double>(), 1.0);
  }
  EXPECT_GE(calls, 43);
  std::ifstream f(cfg.video_path, std::ios::binary);
  unsigned char magic[4] = {};
  f.read(reinterpret_cast<char*>(magic), 4);
  EXPECT_EQ(magic[0], 0x1A);
  EXPECT_EQ(magic[1], 0x45);
  EXPECT_GT(std::filesystem::file_size(cfg.video_path), 20'000u);
  std::ifstream frames(cfg.frames_csv);
  std::string line;
  int rows = -1, previous = 0;
  bool increasing = true;
  while (std::getline(frames, line)) {
    if (++rows == 0) continue;
    const std::size_t comma = line.find(',');
    const int id = std::stoi(line.substr(comma + 1));
    const bool has_latency = line.find(',', comma + 1) + 1 < line.size();
    EXPECT_EQ(has_latency, id % 2 == 1) << line;
    increasing = increasing && id > previous;
    previous = id;
  }
  EXPECT_GE(rows, 43);
  EXPECT_TRUE(increasing);
}

}  // namespace
}  // namespace prescient::runtime
