// video/decoder_test.cpp: frames through encoder -> RTP -> jitter buffer -> decoder come out complete, in order,
// with their ids and close to the source; with 5% packet loss the stream goes on and no id is wrong; garbage is
// counted and dropped; the delay from a frame's last packet to pop().
#include "prescient/video/decoder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <random>
#include <thread>
#include <vector>

#include "prescient/video/encoder.hpp"
#include "prescient/video/frame.hpp"
#include "video/pattern.hpp"
#include "video/rtp.hpp"

namespace prescient::video {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::uint64_t kFirstId = 1000;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct StreamResult {
  int frames_sent = 0;
  int packets_sent = 0;
  int packets_lost = 0;
  int packets_lost_at_the_ends = 0;   // before the first delivered packet or after the last: no gap shows them
  int popped = 0;
  int unreadable = 0;                 // popped frames whose id strip failed its check
  int popped_last_second = 0;         // popped after the last 30 frames began (readable or not)
  std::vector<std::uint64_t> ids;     // read ids, in pop order
  std::vector<double> psnr_db;        // of each read frame against the source of its id
  std::vector<double> delay_ms;       // push_rtp of the frame's last packet -> pop, per read frame
  EncoderStats encoder;
  DecoderStats decoder;
};

// n frames at 30 fps (real time) through encoder and decoder; each packet is lost with probability loss
// (keyframe_feedback: the decoder's keyframe requests reach the encoder at once)
StreamResult run_stream(int n, double loss, std::uint64_t seed, const DecoderConfig& decoder_config,
                        bool keyframe_feedback = false) {
  RtpVp8Encoder encoder(EncoderConfig{});
  // keep every decoded frame for the count: on a loaded machine the pipeline's start (and a stall) hands out
  // bursts of more than the default 8
  DecoderConfig config = decoder_config;
  config.max_ready_frames = 1000;
  RtpVp8Decoder decoder(config);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StreamResult r;
  std::vector<std::vector<std::uint8_t>> sources;
  std::map<std::uint64_t, Clock::time_point> last_packet_at;
  Frame frame;
  bool delivered_one = false;
  int lost_since_delivered = 0;  // lost packets since the last delivered one
  auto pop_all = [&] {
    while (decoder.pop(frame)) {
      const Clock::time_point now = Clock::now();
      ++r.popped;
      if (r.frames_sent > n - 30) ++r.popped_last_second;
      const std::optional<std::uint64_t> id = read_frame_id(frame.rgb, frame.width_px, frame.height_px);
      if (!id) {
        ++r.unreadable;
        continue;
      }
      r.ids.push_back(*id);
      if (*id >= kFirstId && *id < kFirstId + std::uint64_t(n) &&
          frame.rgb.size() == sources[*id - kFirstId].size()) {
        r.psnr_db.push_back(psnr_db(sources[*id - kFirstId], frame.rgb));
        if (last_packet_at.count(*id)) r.delay_ms.push_back(ms_between(last_packet_at[*id], now));
      }
    }
  };
  // the sources first, so that the timed loop only pushes and pops (a slow build, e.g. the sanitizers', keeps up)
  for (int i = 0; i < n; ++i) sources.push_back(testing::pattern(640, 240, i, kFirstId + std::uint64_t(i)));
  const Clock::time_point start = Clock::now();
  for (int i = 0; i < n; ++i) {
    const Clock::time_point due = start + std::chrono::microseconds(33'333 * i);
    while (Clock::now() < due) {
      pop_all();
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    const std::uint64_t id = kFirstId + std::uint64_t(i);
    EXPECT_TRUE(encoder.push(sources[std::size_t(i)], std::int64_t(i) * 33'333'333));
    EXPECT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
    ++r.frames_sent;
    encoder.drain([&](std::span<const std::uint8_t> packet) {
      ++r.packets_sent;
      if (u(rng) < loss) {
        ++r.packets_lost;
        if (delivered_one) {
          ++lost_since_delivered;
        } else {
          ++r.packets_lost_at_the_ends;
        }
        return;
      }
      delivered_one = true;
      lost_since_delivered = 0;
      decoder.push_rtp(packet);
      if (testing::parse(packet)->marker) last_packet_at[id] = Clock::now();
    });
    if (keyframe_feedback && decoder.take_keyframe_request()) encoder.request_keyframe();
    pop_all();  // also when behind the 30 fps schedule
  }
  // the tail: the jitter buffer's latency plus decoding
  const Clock::time_point end = Clock::now() + std::chrono::milliseconds(decoder_config.latency_ms + 1500);
  while (Clock::now() < end) {
    pop_all();
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  pop_all();
  r.packets_lost_at_the_ends += lost_since_delivered;
  r.encoder = encoder.stats();
  r.decoder = decoder.stats();
  return r;
}

void print(const char* name, const StreamResult& r) {
  std::printf("%s: %d frames, %d packets (%d lost, %d of them at the ends) -> %d popped, %d unreadable, %zu ids; PSNR min %.1f median "
              "%.1f dB; last packet -> pop median %.1f max %.1f ms; %.0f bytes/frame; decoder warnings %lld errors "
              "%lld\n",
              name, r.frames_sent, r.packets_sent, r.packets_lost, r.packets_lost_at_the_ends, r.popped, r.unreadable, r.ids.size(),
              r.psnr_db.empty() ? 0.0 : *std::min_element(r.psnr_db.begin(), r.psnr_db.end()), median(r.psnr_db),
              median(r.delay_ms), r.delay_ms.empty() ? 0.0 : *std::max_element(r.delay_ms.begin(), r.delay_ms.end()),
              double(r.encoder.bytes_out) / std::max(1, r.frames_sent), static_cast<long long>(r.decoder.warnings),
              static_cast<long long>(r.decoder.errors));
  std::printf("  decoder: %lld frames out, %lld dropped from the ready queue, %lld packets missing, %lld keyframe "
              "requests; ids (delay ms):",
              static_cast<long long>(r.decoder.frames_out), static_cast<long long>(r.decoder.frames_dropped),
              static_cast<long long>(r.decoder.packets_missing), static_cast<long long>(r.decoder.keyframe_requests));
  for (std::size_t k = 0; k < r.ids.size(); ++k) {
    std::printf(" %llu(%.0f)", static_cast<unsigned long long>(r.ids[k] - kFirstId),
                k < r.delay_ms.size() ? r.delay_ms[k] : -1.0);
  }
  std::printf("\n");
  if (!r.decoder.last_error.empty()) std::printf("  last decoder message: %s\n", r.decoder.last_error.c_str());
}

// ids in pop order are increasing and each names a frame that was sent
void expect_ids_valid(const StreamResult& r) {
  for (std::size_t k = 0; k < r.ids.size(); ++k) {
    EXPECT_GE(r.ids[k], kFirstId);
    EXPECT_LT(r.ids[k], kFirstId + std::uint64_t(r.frames_sent));
    if (k > 0) {
      EXPECT_GT(r.ids[k], r.ids[k - 1]) << "pop " << k;
    }
  }
}

TEST(RtpVp8Decoder, DeliversEveryFrameWithItsIdCloseToTheSource) {
  DecoderConfig config;
  config.latency_ms = 100;
  const StreamResult r = run_stream(90, 0.0, 1, config);
  print("lossless", r);
  EXPECT_GE(r.popped, 86);  // >= 95% of 90
  EXPECT_EQ(r.unreadable, 0);
  EXPECT_EQ(int(r.ids.size()), r.popped);
  expect_ids_valid(r);
  ASSERT_FALSE(r.psnr_db.empty());
  EXPECT_GT(*std::min_element(r.psnr_db.begin(), r.psnr_db.end()), 25.0);
  EXPECT_EQ(r.decoder.malformed, 0);
  EXPECT_EQ(r.decoder.errors, 0);
  EXPECT_EQ(r.decoder.frames_dropped, 0);
  // the jitter buffer holds the stream's first packet for its latency; then, in order and nothing missing, a frame
  // is out well before it
  ASSERT_FALSE(r.delay_ms.empty());
  EXPECT_GT(r.delay_ms.front(), 0.8 * config.latency_ms);
  EXPECT_LT(median(r.delay_ms), double(config.latency_ms));
}

TEST(RtpVp8Decoder, GoesOnThroughPacketLossAndNeverReadsAWrongId) {
  // no feedback: a lost packet spoils the frames up to the next periodic keyframe (every 30 frames), a lost
  // keyframe stops the stream up to the next one; the spoilt strips fail their check
  DecoderConfig config;
  config.latency_ms = 100;
  const StreamResult r = run_stream(150, 0.05, 20261213, config);
  print("5% loss", r);
  EXPECT_GT(r.packets_lost, 0);
  // the decoder sees a loss as a gap in the sequence numbers: one at the stream's very start or end makes none (the
  // packet count, hence where the draws fall, depends on the encoder's timing)
  EXPECT_EQ(r.decoder.packets_missing, r.packets_lost - r.packets_lost_at_the_ends);
  expect_ids_valid(r);
  EXPECT_EQ(r.decoder.errors, 0);
  EXPECT_GT(r.ids.size(), 5u);
  EXPECT_GT(r.popped_last_second, 0);  // still decoding in the last second
}

TEST(RtpVp8Decoder, KeyframeRequestsShortenTheLossDamage) {
  DecoderConfig config;
  config.latency_ms = 100;
  config.keyframe_request_interval_ms = 100;
  const StreamResult r = run_stream(150, 0.05, 20261213, config, true);
  print("5% loss, keyframe requests", r);
  EXPECT_GT(r.packets_lost, 0);
  expect_ids_valid(r);
  EXPECT_GT(r.decoder.keyframe_requests, 0);
  EXPECT_GT(r.ids.size(), 75u);  // more than half the frames read back
  ASSERT_FALSE(r.ids.empty());
  EXPECT_GE(r.ids.back(), kFirstId + std::uint64_t(r.frames_sent - 30));
}

TEST(RtpVp8Decoder, CountsAndDropsGarbage) {
  RtpVp8Decoder decoder(DecoderConfig{});
  std::mt19937 rng(5);
  for (int i = 0; i < 3000; ++i) {
    std::vector<std::uint8_t> bytes(rng() % 1500);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
    decoder.push_rtp(bytes);
  }
  DecoderStats s = decoder.stats();
  EXPECT_EQ(s.packets_in, 3000);
  EXPECT_EQ(s.malformed + s.foreign, 3000);  // random bytes: never version 2 with our SSRC and payload type
  EXPECT_GT(s.malformed, 2000);
  Frame frame;
  EXPECT_FALSE(decoder.pop(frame));
  // well-formed headers of the right stream carrying random VP8 payloads: vp8dec refuses them, nothing stops
  for (int i = 0; i < 300; ++i) {
    std::vector<std::uint8_t> bytes(20 + rng() % 1000);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
    bytes[0] = 0x80;
    bytes[1] = static_cast<std::uint8_t>(kVp8PayloadType | ((i % 3 == 2) ? 0x80 : 0));
    bytes[2] = static_cast<std::uint8_t>(i >> 8);
    bytes[3] = static_cast<std::uint8_t>(i);
    const std::uint32_t ts = std::uint32_t(i / 3) * 3000u, ssrc = DecoderConfig{}.ssrc;
    for (int k = 0; k < 4; ++k) {
      bytes[std::size_t(4 + k)] = static_cast<std::uint8_t>(ts >> (24 - 8 * k));
      bytes[std::size_t(8 + k)] = static_cast<std::uint8_t>(ssrc >> (24 - 8 * k));
    }
    decoder.push_rtp(bytes);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  while (decoder.pop(frame)) {
    EXPECT_EQ(read_frame_id(frame.rgb, frame.width_px, frame.height_px), std::nullopt);
  }
  s = decoder.stats();
  EXPECT_EQ(s.packets_in, 3300);
  std::printf("garbage: %lld malformed, %lld foreign, %lld frames out of random VP8, warnings %lld, errors %lld\n",
              static_cast<long long>(s.malformed), static_cast<long long>(s.foreign),
              static_cast<long long>(s.frames_out), static_cast<long long>(s.warnings),
              static_cast<long long>(s.errors));
}

TEST(RtpVp8Decoder, RecoversAfterGarbage) {
  // a real stream after garbage with the right header (random sequence numbers, timestamps, VP8 payloads): with
  // keyframe requests, frames come out with their ids soon
  RtpVp8Encoder encoder(EncoderConfig{});
  RtpVp8Decoder decoder(DecoderConfig{});
  std::mt19937 rng(9);
  for (int i = 0; i < 50; ++i) {
    std::vector<std::uint8_t> bytes(200);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
    bytes[0] = 0x80;
    bytes[1] = kVp8PayloadType;
    for (int k = 0; k < 4; ++k) bytes[std::size_t(8 + k)] = static_cast<std::uint8_t>(DecoderConfig{}.ssrc >> (24 - 8 * k));
    decoder.push_rtp(bytes);
  }
  int read = 0;
  std::uint64_t last_id = 0;
  Frame frame;
  auto pop_all = [&] {
    while (decoder.pop(frame)) {
      if (const auto id = read_frame_id(frame.rgb, frame.width_px, frame.height_px)) {
        ++read;
        last_id = *id;
      }
    }
  };
  for (int i = 0; i < 45; ++i) {
    ASSERT_TRUE(encoder.push(testing::pattern(640, 240, i, kFirstId + std::uint64_t(i)), i * 33'333'333));
    ASSERT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
    encoder.drain([&](std::span<const std::uint8_t> p) { decoder.push_rtp(p); });
    if (decoder.take_keyframe_request()) encoder.request_keyframe();
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
    pop_all();
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  pop_all();
  std::printf("after garbage: %d of 45 frames read, the last %llu, warnings %lld errors %lld\n", read,
              static_cast<unsigned long long>(last_id - kFirstId),
              static_cast<long long>(decoder.stats().warnings), static_cast<long long>(decoder.stats().errors));
  EXPECT_GE(read, 30);
}

TEST(RtpVp8Decoder, KeepsTheNewestFramesWhenNotPopped) {
  RtpVp8Encoder encoder(EncoderConfig{});
  DecoderConfig config;
  config.max_ready_frames = 3;
  config.latency_ms = 20;
  RtpVp8Decoder decoder(config);
  for (int i = 0; i < 12; ++i) {
    ASSERT_TRUE(encoder.push(testing::pattern(640, 240, i, kFirstId + std::uint64_t(i)), i * 33'333'333));
    ASSERT_TRUE(encoder.wait_encoded(std::chrono::seconds(5)));
    encoder.drain([&](std::span<const std::uint8_t> p) { decoder.push_rtp(p); });
  }
  const Clock::time_point end = Clock::now() + std::chrono::seconds(5);
  while (decoder.stats().frames_out < 12 && Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(decoder.stats().frames_out, 12);
  std::vector<std::uint64_t> ids;
  Frame frame;
  while (decoder.pop(frame)) ids.push_back(read_frame_id(frame.rgb, frame.width_px, frame.height_px).value_or(0));
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{kFirstId + 9, kFirstId + 10, kFirstId + 11}));
  EXPECT_EQ(decoder.stats().frames_dropped, 9);
  EXPECT_EQ(frame.width_px, 640);
  EXPECT_EQ(frame.height_px, 240);
}

TEST(RtpHeader, WellFormedChecksTheDeclaredLengths) {
  std::vector<std::uint8_t> p(20, 0);
  p[0] = 0x80;
  EXPECT_TRUE(is_well_formed_rtp(p));
  EXPECT_FALSE(is_well_formed_rtp(std::span<const std::uint8_t>(p.data(), 12)));  // no payload
  p[0] = 0x40;
  EXPECT_FALSE(is_well_formed_rtp(p));  // version 1
  p[0] = 0x82;                          // two CSRCs: 20 bytes of header
  EXPECT_FALSE(is_well_formed_rtp(p));
  p[0] = 0x90;  // extension of 0 words at byte 12: 16 bytes of header, 4 of payload
  EXPECT_TRUE(is_well_formed_rtp(p));
  p[15] = 5;  // 5 words: past the end
  EXPECT_FALSE(is_well_formed_rtp(p));
  p[0] = 0xA0;  // padding of p.back() bytes
  p[19] = 7;
  EXPECT_TRUE(is_well_formed_rtp(p));
  p[19] = 8;  // padding eats the whole payload
  EXPECT_FALSE(is_well_formed_rtp(p));
  p[19] = 0;
  EXPECT_FALSE(is_well_formed_rtp(p));
}

}  // namespace
}  // namespace prescient::video
