// video/encoder_test.cpp: the encoder's packets are RTP/VP8 of the configured stream (one marker per frame, 90 kHz
// timestamps from the frame stamps, at most mtu bytes), keyframes at the start and on request, refused sizes and
// configs, a bounded backlog, and push / drain from two threads.
#include "prescient/video/encoder.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <stdexcept>
#include <thread>
#include <vector>

#include "prescient/video/decoder.hpp"
#include "video/pattern.hpp"
#include "video/rtp.hpp"

namespace prescient::video {
namespace {

using testing::parse;
using testing::pattern;
using testing::RtpVp8Packet;

constexpr std::int64_t kFrameNs = 33'333'333;

std::vector<std::vector<std::uint8_t>> drain_all(RtpVp8Encoder& encoder) {
  std::vector<std::vector<std::uint8_t>> packets;
  encoder.drain([&](std::span<const std::uint8_t> p) { packets.emplace_back(p.begin(), p.end()); });
  return packets;
}

TEST(RtpVp8Encoder, PacketsAreRtpVp8OfTheConfiguredStream) {
  EncoderConfig config;
  RtpVp8Encoder encoder(config);
  std::vector<std::vector<std::uint8_t>> packets;
  for (int i = 0; i < 10; ++i) {
    EXPECT_TRUE(encoder.push(pattern(640, 240, i, std::uint64_t(i)), 5'000'000'000 + i * kFrameNs));
    ASSERT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
    for (auto& p : drain_all(encoder)) packets.push_back(std::move(p));
  }
  int markers = 0;
  std::vector<std::uint32_t> frame_timestamps;
  for (std::size_t k = 0; k < packets.size(); ++k) {
    ASSERT_TRUE(is_well_formed_rtp(packets[k]));
    const std::optional<RtpVp8Packet> p = parse(packets[k]);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->payload_type, kVp8PayloadType);
    EXPECT_EQ(p->ssrc, config.ssrc);
    EXPECT_LE(packets[k].size(), std::size_t(config.mtu_bytes));
    if (k > 0) {
      EXPECT_EQ(p->sequence, std::uint16_t(parse(packets[k - 1])->sequence + 1));
    }
    if (p->marker) {
      ++markers;
      frame_timestamps.push_back(p->timestamp);
    }
  }
  EXPECT_EQ(markers, 10);
  for (std::size_t k = 1; k < frame_timestamps.size(); ++k) {
    EXPECT_NEAR(double(frame_timestamps[k] - frame_timestamps[k - 1]), 3000.0, 1.0);  // 90 kHz / 30 fps
  }
  const EncoderStats s = encoder.stats();
  EXPECT_EQ(s.frames_pushed, 10);
  EXPECT_EQ(s.frames_encoded, 10);
  EXPECT_EQ(s.packets_out, std::int64_t(packets.size()));
  EXPECT_EQ(s.packets_drained, s.packets_out);
  EXPECT_GT(s.latency_mean_ms, 0.0);
  std::printf("encoder: 10 frames 640x240 -> %lld packets, %lld bytes (%.0f bytes/frame), latency mean %.2f ms, "
              "max %.2f ms\n",
              static_cast<long long>(s.packets_out), static_cast<long long>(s.bytes_out), double(s.bytes_out) / 10.0,
              s.latency_mean_ms, s.latency_max_ms);
}

TEST(RtpVp8Encoder, FirstFrameAndRequestedFramesAreKeyframes) {
  EncoderConfig config;
  config.keyframe_interval = 1000;
  RtpVp8Encoder encoder(config);
  std::vector<bool> keyframe;  // per frame
  std::vector<int> packets;    // per frame
  auto push_one = [&](int i) {
    ASSERT_TRUE(encoder.push(pattern(640, 240, i, std::uint64_t(i)), i * kFrameNs));
    ASSERT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
    const auto drained = drain_all(encoder);
    packets.push_back(int(drained.size()));
    for (const auto& packet : drained) {
      const std::optional<RtpVp8Packet> p = parse(packet);
      ASSERT_TRUE(p);
      if (p->start_of_frame) keyframe.push_back(p->keyframe);
    }
  };
  for (int i = 0; i < 5; ++i) push_one(i);
  encoder.request_keyframe();
  for (int i = 5; i < 8; ++i) push_one(i);
  ASSERT_EQ(keyframe.size(), 8u);
  EXPECT_TRUE(keyframe[0]);
  for (int i = 1; i < 5; ++i) EXPECT_FALSE(keyframe[std::size_t(i)]) << i;
  EXPECT_TRUE(keyframe[5] || keyframe[6]);  // the request lands on the next frame or the one after
  std::printf("packets per frame (K: keyframe):");
  for (std::size_t i = 0; i < packets.size(); ++i) std::printf(" %d%s", packets[i], keyframe[i] ? "K" : "");
  std::printf("\n");
}

TEST(RtpVp8Encoder, RefusesWrongSizesAndBadConfigs) {
  RtpVp8Encoder encoder(EncoderConfig{});
  std::vector<std::uint8_t> small(320 * 240 * 3);
  EXPECT_THROW(encoder.push(small, 0), std::invalid_argument);
  EXPECT_EQ(encoder.stats().frames_pushed, 0);
  EncoderConfig odd;
  odd.width_px = 641;
  EXPECT_THROW(RtpVp8Encoder{odd}, std::invalid_argument);
  EncoderConfig no_rate;
  no_rate.fps = 0.0;
  EXPECT_THROW(RtpVp8Encoder{no_rate}, std::invalid_argument);
}

TEST(RtpVp8Encoder, DropsFramesBeyondTheBacklog) {
  EncoderConfig config;
  config.max_backlog_frames = 2;
  RtpVp8Encoder encoder(config);
  const std::vector<std::uint8_t> rgb = pattern(640, 240, 0, 1);
  int accepted = 0;
  for (int i = 0; i < 20; ++i) accepted += encoder.push(rgb, i * kFrameNs) ? 1 : 0;
  ASSERT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
  const EncoderStats s = encoder.stats();
  EXPECT_EQ(s.frames_pushed, accepted);
  EXPECT_EQ(s.frames_pushed + s.frames_dropped, 20);
  EXPECT_GT(s.frames_dropped, 0);  // 20 pushes in well under one encode time each
  EXPECT_EQ(s.frames_encoded, s.frames_pushed);
}

TEST(RtpVp8Encoder, PushAndDrainFromTwoThreads) {
  RtpVp8Encoder encoder(EncoderConfig{});
  std::atomic<bool> done{false};
  std::vector<std::vector<std::uint8_t>> packets;
  std::thread sender([&] {
    while (!done.load()) {
      encoder.drain([&](std::span<const std::uint8_t> p) { packets.emplace_back(p.begin(), p.end()); });
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  std::vector<std::vector<std::uint8_t>> frames;
  for (int i = 0; i < 4; ++i) frames.push_back(pattern(640, 240, i, std::uint64_t(i)));
  int pushed = 0;
  for (int i = 0; i < 60; ++i) {
    pushed += encoder.push(frames[std::size_t(i % 4)], i * kFrameNs) ? 1 : 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
  done.store(true);
  sender.join();
  encoder.drain([&](std::span<const std::uint8_t> p) { packets.emplace_back(p.begin(), p.end()); });
  int markers = 0;
  for (const auto& p : packets) markers += parse(p)->marker ? 1 : 0;
  EXPECT_EQ(markers, pushed);
  EXPECT_EQ(std::int64_t(packets.size()), encoder.stats().packets_out);
  for (std::size_t k = 1; k < packets.size(); ++k) {
    ASSERT_EQ(parse(packets[k])->sequence, std::uint16_t(parse(packets[k - 1])->sequence + 1)) << "in order";
  }
}

}  // namespace
}  // namespace prescient::video
