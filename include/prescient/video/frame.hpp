// video/frame.hpp: RGB images (8-bit, row-major, 3 bytes per pixel, top row first), the frame id painted into a
// frame's pixels so that it survives the codec, the RTP jitter buffer and loss, and side-by-side composition.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace prescient::video {

// an owned RGB image
struct Frame {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> rgb;  // (height_px x width_px x 3)
};

// a view of an RGB image someone else owns (a camera's buffer, a Frame)
struct ImageView {
  std::span<const std::uint8_t> rgb;  // (height_px x width_px x 3)
  int width_px = 0;
  int height_px = 0;
};

// the view of a frame
inline ImageView view(const Frame& frame) { return {frame.rgb, frame.width_px, frame.height_px}; }

// the frame id strip: 64 id bits then a 32-bit check (CRC-32 of the id), 96 black (0) / white (255) blocks of
// kIdBlockPx x kIdBlockPx pixels, kIdStripColumns blocks a row, most significant bit first, in the image's
// top-left corner (kIdStripWidthPx x kIdStripHeightPx pixels)
inline constexpr int kIdBlockPx = 8;
inline constexpr int kIdStripColumns = 32;
inline constexpr int kIdStripRows = 3;
inline constexpr int kIdStripWidthPx = kIdStripColumns * kIdBlockPx;  // 256
inline constexpr int kIdStripHeightPx = kIdStripRows * kIdBlockPx;    // 24

// paints id's strip over the top-left kIdStripWidthPx x kIdStripHeightPx pixels of rgb [in/out]
// (height_px x width_px x 3); std::invalid_argument when the image is smaller than the strip or rgb's size is not
// width_px * height_px * 3
void stamp_frame_id(std::span<std::uint8_t> rgb, int width_px, int height_px, std::uint64_t id);

// reads the strip back: each block's mean over its central 4 x 4 pixels must be clearly dark (< 80) or clearly
// light (> 175) and the check must match, else nullopt (an unstamped image, a strip the codec or a lost packet
// damaged); nullopt too when the image is smaller than the strip or rgb's size does not match
std::optional<std::uint64_t> read_frame_id(std::span<const std::uint8_t> rgb, int width_px, int height_px);

// composes parts left to right into out [out] (width: the sum of the widths, height: the largest height; a part
// lower than that is padded with black below it); reuses out's storage. std::invalid_argument on a part whose
// rgb size does not match its dimensions
void side_by_side(std::span<const ImageView> parts, Frame& out);

// peak signal-to-noise ratio of b against a over all channels [dB] (+infinity when identical);
// std::invalid_argument when the sizes differ or are empty
double psnr_db(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b);

}  // namespace prescient::video
