// video/frame_test.cpp: the id strip reads back what was stamped and rejects unstamped or damaged strips;
// side-by-side composition; PSNR.
#include "prescient/video/frame.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "video/pattern.hpp"

namespace prescient::video {
namespace {

std::vector<std::uint8_t> gray(int w, int h, std::uint8_t value) {
  return std::vector<std::uint8_t>(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3u, value);
}

TEST(FrameId, StampedIdReadsBack) {
  std::mt19937_64 rng(7);
  for (std::uint64_t id : {std::uint64_t{0}, std::uint64_t{1}, ~std::uint64_t{0}, std::uint64_t{0x8000000000000000u},
                           rng(), rng(), rng()}) {
    std::vector<std::uint8_t> rgb = gray(640, 240, 128);
    stamp_frame_id(rgb, 640, 240, id);
    EXPECT_EQ(read_frame_id(rgb, 640, 240), id);
  }
  // the smallest image that holds the strip
  std::vector<std::uint8_t> small = gray(kIdStripWidthPx, kIdStripHeightPx, 0);
  stamp_frame_id(small, kIdStripWidthPx, kIdStripHeightPx, 42);
  EXPECT_EQ(read_frame_id(small, kIdStripWidthPx, kIdStripHeightPx), 42u);
}

TEST(FrameId, StampTouchesOnlyTheStrip) {
  std::vector<std::uint8_t> rgb = gray(320, 240, 77);
  stamp_frame_id(rgb, 320, 240, 123456789);
  for (int y = 0; y < 240; ++y) {
    for (int x = 0; x < 320; ++x) {
      if (x < kIdStripWidthPx && y < kIdStripHeightPx) continue;
      ASSERT_EQ(rgb[(std::size_t(y) * 320 + std::size_t(x)) * 3], 77) << x << "," << y;
    }
  }
}

TEST(FrameId, UnstampedImagesReadNothing) {
  for (std::uint8_t v : {std::uint8_t{0}, std::uint8_t{128}, std::uint8_t{255}}) {
    EXPECT_EQ(read_frame_id(gray(640, 240, v), 640, 240), std::nullopt) << int(v);
  }
  std::mt19937 rng(3);
  std::vector<std::uint8_t> noise = gray(640, 240, 0);
  for (int trial = 0; trial < 20; ++trial) {
    for (auto& b : noise) b = static_cast<std::uint8_t>(rng() & 1u ? 255 : 0);
    EXPECT_EQ(read_frame_id(noise, 640, 240), std::nullopt);
  }
  // a moving pattern without a stamp: its corner is whatever the scene is
  for (int t = 0; t < 30; ++t) {
    EXPECT_EQ(read_frame_id(testing::pattern(640, 240, t, 0, false), 640, 240), std::nullopt);
  }
}

TEST(FrameId, DamagedStripIsRejected) {
  std::vector<std::uint8_t> rgb = gray(640, 240, 128);
  stamp_frame_id(rgb, 640, 240, 0xDEADBEEF);
  // every single flipped block (id or check bit) fails the check
  for (int i = 0; i < kIdStripColumns * kIdStripRows; ++i) {
    std::vector<std::uint8_t> damaged = rgb;
    const int x0 = (i % kIdStripColumns) * kIdBlockPx, y0 = (i / kIdStripColumns) * kIdBlockPx;
    for (int y = y0; y < y0 + kIdBlockPx; ++y) {
      for (int x = x0; x < x0 + kIdBlockPx; ++x) {
        for (int c = 0; c < 3; ++c) {
          std::uint8_t& b = damaged[(std::size_t(y) * 640 + std::size_t(x)) * 3 + std::size_t(c)];
          b = static_cast<std::uint8_t>(255 - b);
        }
      }
    }
    EXPECT_EQ(read_frame_id(damaged, 640, 240), std::nullopt) << "block " << i;
  }
  // a block smeared to mid gray is ambiguous, not read as either bit
  std::vector<std::uint8_t> smeared = rgb;
  for (int y = 8; y < 16; ++y) {
    for (int x = 40; x < 48; ++x) {
      for (int c = 0; c < 3; ++c) smeared[(std::size_t(y) * 640 + std::size_t(x)) * 3 + std::size_t(c)] = 128;
    }
  }
  EXPECT_EQ(read_frame_id(smeared, 640, 240), std::nullopt);
  // mild codec-like noise (+-40) does not change the reading
  std::vector<std::uint8_t> noisy = rgb;
  std::mt19937 rng(11);
  for (auto& b : noisy) b = static_cast<std::uint8_t>(std::clamp(int(b) + int(rng() % 81) - 40, 0, 255));
  EXPECT_EQ(read_frame_id(noisy, 640, 240), 0xDEADBEEFu);
}

TEST(FrameId, ImageSmallerThanTheStripIsRefused) {
  std::vector<std::uint8_t> rgb = gray(200, 240, 0);
  EXPECT_THROW(stamp_frame_id(rgb, 200, 240, 1), std::invalid_argument);
  EXPECT_EQ(read_frame_id(rgb, 200, 240), std::nullopt);
  std::vector<std::uint8_t> wrong_size = gray(640, 240, 0);
  EXPECT_THROW(stamp_frame_id(wrong_size, 640, 239, 1), std::invalid_argument);
  EXPECT_EQ(read_frame_id(wrong_size, 640, 239), std::nullopt);
}

TEST(SideBySide, PlacesPartsLeftToRightAndPadsBelow) {
  Frame left{2, 2, std::vector<std::uint8_t>(12, 10)};
  Frame right{3, 1, std::vector<std::uint8_t>(9, 20)};
  const ImageView parts[] = {view(left), view(right)};
  Frame out;
  side_by_side(parts, out);
  ASSERT_EQ(out.width_px, 5);
  ASSERT_EQ(out.height_px, 2);
  ASSERT_EQ(out.rgb.size(), 30u);
  const std::vector<std::uint8_t> expected = {10, 10, 10, 10, 10, 10, 20, 20, 20, 20, 20, 20, 20, 20, 20,
                                              10, 10, 10, 10, 10, 10, 0,  0,  0,  0,  0,  0,  0,  0,  0};
  EXPECT_EQ(out.rgb, expected);
  // two 320 x 240 cameras make the encoder's default 640 x 240
  Frame cam{320, 240, gray(320, 240, 1)};
  const ImageView cams[] = {view(cam), view(cam)};
  side_by_side(cams, out);
  EXPECT_EQ(out.width_px, 640);
  EXPECT_EQ(out.height_px, 240);
  const Frame bad{4, 4, std::vector<std::uint8_t>(3)};
  const ImageView bad_parts[] = {view(bad)};
  EXPECT_THROW(side_by_side(bad_parts, out), std::invalid_argument);
}

TEST(Psnr, MatchesTheDefinition) {
  std::vector<std::uint8_t> a(300, 100), b = a;
  EXPECT_TRUE(std::isinf(psnr_db(a, b)));
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(100 + (i % 2 ? 10 : -10));
  EXPECT_NEAR(psnr_db(a, b), 10.0 * std::log10(255.0 * 255.0 / 100.0), 1e-9);  // mse 100: 28.13 dB
  EXPECT_THROW(psnr_db(a, std::vector<std::uint8_t>(10)), std::invalid_argument);
}

}  // namespace
}  // namespace prescient::video
