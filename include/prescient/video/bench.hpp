// video/bench.hpp: the speed benchmarks of the video stream's per-frame paths (run by `prescient bench`).
#pragma once

#include <vector>

#include "prescient/core/bench.hpp"

namespace prescient::video {

// per 640 x 240 frame of a moving pattern at the default 1000 kbps: push() alone (the render thread's cost),
// push to the last RTP packet out (encode), the first RTP packet in to the decoded RGB frame popped (decode,
// jitter buffer latency 0), the id strip stamped and read, two 320 x 240 cameras composed side by side.
// quick: fewer repetitions (for tests).
std::vector<core::BenchRecord> run_video_benchmarks(bool quick);

}  // namespace prescient::video
