// video/file_writer_test.cpp: 30 frames make a WebM file (EBML magic, non-trivial size) that GStreamer decodes
// back to 30 frames when gst-launch-1.0 is installed; bad sizes and unwritable paths are refused.
#include "prescient/video/file_writer.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "video/pattern.hpp"

namespace prescient::video {
namespace {

namespace fs = std::filesystem;

fs::path temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "prescient_video_test";
  fs::create_directories(dir);
  return dir / name;
}

TEST(VideoFileWriter, WritesAWebmFileThatDecodes) {
  const fs::path path = temp_path("pattern.webm");
  fs::remove(path);
  {
    VideoFileWriter writer(path.string(), 640, 240, 30.0);
    for (int i = 0; i < 30; ++i) writer.write(testing::pattern(640, 240, i, std::uint64_t(i)));
    EXPECT_EQ(writer.frames(), 30);
    writer.finish();
    writer.finish();  // a second call does nothing
  }
  ASSERT_TRUE(fs::exists(path));
  const auto size = fs::file_size(path);
  EXPECT_GT(size, 20'000u);
  std::ifstream in(path, std::ios::binary);
  unsigned char magic[4] = {};
  in.read(reinterpret_cast<char*>(magic), 4);
  EXPECT_EQ(magic[0], 0x1A);
  EXPECT_EQ(magic[1], 0x45);
  EXPECT_EQ(magic[2], 0xDF);
  EXPECT_EQ(magic[3], 0xA3);
  std::printf("webm: 30 frames 640x240 -> %ju bytes\n", static_cast<std::uintmax_t>(size));
  // decodes, when gstreamer1.0-tools is there
  if (std::system("command -v gst-launch-1.0 >/dev/null 2>&1") == 0) {
    const fs::path out = temp_path("decoded.txt");
    const std::string command = "gst-launch-1.0 filesrc location=" + path.string() +
                                " ! matroskademux ! vp8dec ! videoconvert ! video/x-raw,format=RGB ! "
                                "fakesink silent=false -v 2>&1 | grep -c '460800 bytes' > " + out.string();
    const int status = std::system(("timeout 30 sh -c \"" + command + "\"").c_str());
    (void)status;  // grep -c exits 1 when it counts 0: the count is the result
    std::ifstream count_in(out);
    int chains = 0;
    count_in >> chains;
    EXPECT_EQ(chains, 30) << "frames decoded back by gst-launch-1.0";
  }
}

TEST(VideoFileWriter, RefusesBadSizesAndPaths) {
  EXPECT_THROW(VideoFileWriter(temp_path("odd.webm").string(), 641, 240, 30.0), std::invalid_argument);
  VideoFileWriter writer(temp_path("sizes.webm").string(), 320, 240, 30.0);
  std::vector<std::uint8_t> wrong(640 * 240 * 3);
  EXPECT_THROW(writer.write(wrong), std::invalid_argument);
  writer.finish();
  EXPECT_THROW(writer.write(std::vector<std::uint8_t>(320 * 240 * 3)), std::runtime_error);
  EXPECT_THROW(
      {
        VideoFileWriter bad("/nonexistent_dir/x.webm", 320, 240, 30.0);
        bad.write(std::vector<std::uint8_t>(320 * 240 * 3));
        bad.finish();
      },
      std::runtime_error);
}

}  // namespace
}  // namespace prescient::video
