// video/pattern.hpp: the tests' synthetic camera: a moving smooth pattern with a moving box, frame id stamped.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "prescient/video/frame.hpp"

namespace prescient::video::testing {

// frame t of a w x h moving pattern (smooth colour waves drifting right and down, a bright box crossing), with
// id stamped into its strip (unless stamp is false)
inline std::vector<std::uint8_t> pattern(int w, int h, int t, std::uint64_t id, bool stamp = true) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3u);
  const int box_x = (t * 6) % w, box_y = h / 3;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + std::size_t(x)) * 3u;
      const double u = 0.05 * (x - 3 * t), v = 0.07 * (y - 2 * t);
      p[0] = static_cast<std::uint8_t>(128.0 + 90.0 * std::sin(u) * std::cos(v));
      p[1] = static_cast<std::uint8_t>(128.0 + 90.0 * std::sin(0.5 * u + v));
      p[2] = static_cast<std::uint8_t>(128.0 + 90.0 * std::cos(0.3 * u - 0.6 * v));
      if (x >= box_x && x < box_x + 40 && y >= box_y && y < box_y + 40) p[0] = p[1] = p[2] = 240;
    }
  }
  if (stamp) stamp_frame_id(rgb, w, h, id);
  return rgb;
}

}  // namespace prescient::video::testing
