// video/frame.cpp: the frame id strip (paint, read, check), side-by-side composition, PSNR.
#include "prescient/video/frame.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace prescient::video {
namespace {

constexpr int kBits = kIdStripColumns * kIdStripRows;  // 96: 64 id bits + 32 check bits
static_assert(kBits == 96);
constexpr int kDarkBelow = 80;    // a block's central mean below this reads 0
constexpr int kLightAbove = 175;  // above this reads 1; between: the strip is damaged

// CRC-32 (IEEE 802.3, reflected 0xEDB88320) of the id's 8 little-endian bytes
std::uint32_t check_of(std::uint64_t id) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (int byte = 0; byte < 8; ++byte) {
    crc ^= static_cast<std::uint32_t>((id >> (8 * byte)) & 0xFFu);
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

bool fits(std::size_t size, int width_px, int height_px) {
  return width_px >= kIdStripWidthPx && height_px >= kIdStripHeightPx &&
         size == static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * 3u;
}

// bit i of the strip: the id's bits 63..0, then the check's bits 31..0
bool bit_of(std::uint64_t id, std::uint32_t check, int i) {
  return i < 64 ? ((id >> (63 - i)) & 1u) != 0 : ((check >> (95 - i)) & 1u) != 0;
}

}  // namespace

void stamp_frame_id(std::span<std::uint8_t> rgb, int width_px, int height_px, std::uint64_t id) {
  if (!fits(rgb.size(), width_px, height_px)) {
    throw std::invalid_argument("stamp_frame_id: the image (" + std::to_string(width_px) + " x " +
                                std::to_string(height_px) + ", " + std::to_string(rgb.size()) +
                                " bytes) does not hold the 256 x 24 id strip");
  }
  const std::uint32_t check = check_of(id);
  const std::size_t stride = static_cast<std::size_t>(width_px) * 3u;
  for (int i = 0; i < kBits; ++i) {
    const std::uint8_t value = bit_of(id, check, i) ? 255 : 0;
    const int x0 = (i % kIdStripColumns) * kIdBlockPx;
    const int y0 = (i / kIdStripColumns) * kIdBlockPx;
    for (int y = y0; y < y0 + kIdBlockPx; ++y) {
      std::memset(rgb.data() + static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x0) * 3u, value,
                  static_cast<std::size_t>(kIdBlockPx) * 3u);
    }
  }
}

std::optional<std::uint64_t> read_frame_id(std::span<const std::uint8_t> rgb, int width_px, int height_px) {
  if (!fits(rgb.size(), width_px, height_px)) return std::nullopt;
  const std::size_t stride = static_cast<std::size_t>(width_px) * 3u;
  constexpr int kInner = 2;  // the central 4 x 4 of each 8 x 8 block (edges ring after the codec)
  std::uint64_t id = 0;
  std::uint32_t check = 0;
  for (int i = 0; i < kBits; ++i) {
    const int x0 = (i % kIdStripColumns) * kIdBlockPx + kInner;
    const int y0 = (i / kIdStripColumns) * kIdBlockPx + kInner;
    int sum = 0;
    for (int y = y0; y < y0 + kIdBlockPx - 2 * kInner; ++y) {
      const std::uint8_t* row = rgb.data() + static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x0) * 3u;
      for (int k = 0; k < (kIdBlockPx - 2 * kInner) * 3; ++k) sum += row[k];
    }
    const int mean = sum / ((kIdBlockPx - 2 * kInner) * (kIdBlockPx - 2 * kInner) * 3);
    bool bit = false;
    if (mean > kLightAbove) {
      bit = true;
    } else if (mean >= kDarkBelow) {
      return std::nullopt;
    }
    if (i < 64) {
      id = (id << 1) | (bit ? 1u : 0u);
    } else {
      check = (check << 1) | (bit ? 1u : 0u);
    }
  }
  if (check != check_of(id)) return std::nullopt;
  return id;
}

void side_by_side(std::span<const ImageView> parts, Frame& out) {
  int width = 0, height = 0;
  for (const ImageView& p : parts) {
    if (p.width_px < 0 || p.height_px < 0 ||
        p.rgb.size() != static_cast<std::size_t>(p.width_px) * static_cast<std::size_t>(p.height_px) * 3u) {
      throw std::invalid_argument("side_by_side: a part's rgb size does not match its " + std::to_string(p.width_px) +
                                  " x " + std::to_string(p.height_px) + " pixels");
    }
    width += p.width_px;
    height = std::max(height, p.height_px);
  }
  out.width_px = width;
  out.height_px = height;
  const std::size_t stride = static_cast<std::size_t>(width) * 3u;
  out.rgb.assign(stride * static_cast<std::size_t>(height), 0);
  std::size_t x_bytes = 0;
  for (const ImageView& p : parts) {
    const std::size_t row_bytes = static_cast<std::size_t>(p.width_px) * 3u;
    for (int y = 0; y < p.height_px; ++y) {
      std::memcpy(out.rgb.data() + static_cast<std::size_t>(y) * stride + x_bytes,
                  p.rgb.data() + static_cast<std::size_t>(y) * row_bytes, row_bytes);
    }
    x_bytes += row_bytes;
  }
}

double psnr_db(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
  if (a.size() != b.size() || a.empty()) throw std::invalid_argument("psnr_db: the images differ in size or are empty");
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - static_cast<double>(b[i]);
    sum += d * d;
  }
  if (sum == 0.0) return std::numeric_limits<double>::infinity();
  const double mse = sum / static_cast<double>(a.size());
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace prescient::video
