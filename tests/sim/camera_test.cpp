// sim/camera_test.cpp: headless rendering of head_camera and external_camera, the OSMesa fallback, PPM/PNG output.
//
// Save the README pictures (docs/images/*_camera.png, written uncompressed):
//   PRESCIENT_WRITE_DOC_IMAGES=1 ./test_sim --gtest_filter='CameraRenderer.Renders*'
// then shrink them: /usr/bin/python3 -c "from PIL import Image; [Image.open(f).save(f, optimize=True) for f in ...]"
#include "prescient/sim/camera.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "prescient/sim/plant.hpp"
#include "sim/sim_test_util.hpp"

#if defined(__SANITIZE_ADDRESS__)
// LeakSanitizer suppressions built into the test binary; keep in sync with tests/sim/lsan.supp (it says why)
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
#endif

namespace prescient::sim {
namespace {

const std::string kSourceDir = PRESCIENT_SOURCE_DIR;
using testing::kModelPath;

struct ImageStats {
  double mean = 0.0;
  double variance = 0.0;     // of the grey level (0..255)
  std::size_t colours = 0;   // distinct RGB values
  double shell_fraction = 0.0;  // pixels as light as the robot's white shell
};

ImageStats stats_of(const RgbImage& image) {
  ImageStats stats;
  std::set<std::uint32_t> colours;
  const std::size_t pixels = image.rgb.size() / 3;
  double sum = 0.0;
  double sum_sq = 0.0;
  std::size_t shell = 0;
  for (std::size_t p = 0; p < pixels; ++p) {
    const std::uint8_t r = image.rgb[3 * p];
    const std::uint8_t g = image.rgb[3 * p + 1];
    const std::uint8_t b = image.rgb[3 * p + 2];
    const double grey = (r + g + b) / 3.0;
    sum += grey;
    sum_sq += grey * grey;
    colours.insert((std::uint32_t{r} << 16) | (std::uint32_t{g} << 8) | b);
    if (r > 170 && g > 170 && b > 170 && std::abs(int{r} - int{b}) < 20) ++shell;
  }
  stats.mean = sum / static_cast<double>(pixels);
  stats.variance = sum_sq / static_cast<double>(pixels) - stats.mean * stats.mean;
  stats.colours = colours.size();
  stats.shell_fraction = static_cast<double>(shell) / static_cast<double>(pixels);
  return stats;
}

// mean grey level of a band of rows [first, last)
double band_mean(const RgbImage& image, int first_row, int last_row) {
  double sum = 0.0;
  std::size_t n = 0;
  for (int row = first_row; row < last_row; ++row) {
    for (int col = 0; col < image.width_px; ++col) {
      const std::size_t at = (static_cast<std::size_t>(row) * static_cast<std::size_t>(image.width_px) + static_cast<std::size_t>(col)) * 3;
      sum += (image.rgb[at] + image.rgb[at + 1] + image.rgb[at + 2]) / 3.0;
      ++n;
    }
  }
  return sum / static_cast<double>(n);
}

bool write_doc_images() {
  const char* flag = std::getenv("PRESCIENT_WRITE_DOC_IMAGES");
  return flag != nullptr && std::string(flag) == "1";
}

TEST(CameraRenderer, RendersBothCamerasHeadlessAndNotBlank) {
  Plant plant(kModelPath);
  ASSERT_EQ(plant.step(100), PlantStatus::kOk);
  CameraRenderer renderer(plant.model());
  EXPECT_NE(renderer.backend(), GlBackend::kAuto);
  EXPECT_EQ(renderer.width_px(), 320);
  EXPECT_EQ(renderer.height_px(), 240);
  for (const char* name : {"head_camera", "external_camera"}) {
    const int camera = renderer.camera_id(name);
    ASSERT_GE(camera, 0) << name;
    renderer.render(plant.data(), camera);  // warm-up: first frame uploads textures and compiles shaders
    constexpr int kFrames = 30;
    const auto start = std::chrono::steady_clock::now();
    for (int f = 0; f < kFrames; ++f) renderer.render(plant.data(), camera);
    const double ms_per_frame =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() / kFrames;
    const RgbImage& image = renderer.render(plant.data(), camera);
    ASSERT_EQ(image.rgb.size(), 320u * 240u * 3u);
    const ImageStats stats = stats_of(image);
    EXPECT_GT(stats.variance, 100.0) << name << ": a blank or nearly uniform frame";
    EXPECT_GT(stats.colours, 50u) << name;
    std::printf("[ camera   ] %-15s 320x240 via %s: %.2f ms/frame (grey mean %.0f, std %.0f, %zu colours, "
                "%.1f%% shell-white)\n",
                name, std::string(to_string(renderer.backend())).c_str(), ms_per_frame, stats.mean,
                std::sqrt(stats.variance), stats.colours, 100.0 * stats.shell_fraction);
    if (std::string(name) == "external_camera") {
      EXPECT_GT(stats.shell_fraction, 0.01) << "the robot's white shell should fill part of the third-person view";
    } else {
      // looking forward: sky in the upper rows, the checkered floor in the lower rows
      EXPECT_GT(std::abs(band_mean(image, 0, 40) - band_mean(image, 200, 240)), 20.0);
    }
    if (write_doc_images()) {
      const std::filesystem::path dir = std::filesystem::path(kSourceDir) / "docs" / "images";
      std::filesystem::create_directories(dir);
      write_png(image, (dir / (std::string(name) + ".png")).string());
      std::printf("[ camera   ] wrote %s\n", (dir / (std::string(name) + ".png")).c_str());
    }
  }
}

TEST(CameraRenderer, RejectsAnImageLargerThanTheOffscreenBuffer) {
  Plant plant(kModelPath);
  RenderOptions options;
  options.width_px = 4096;
  EXPECT_THROW(CameraRenderer(plant.model(), options), std::runtime_error);
}

TEST(CameraRenderer, RejectsAnUnknownCamera) {
  Plant plant(kModelPath);
  CameraRenderer renderer(plant.model());
  EXPECT_EQ(renderer.camera_id("tail_camera"), -1);
  EXPECT_THROW(renderer.render(plant.data(), 99), std::runtime_error);
}

TEST(CameraRenderer, TwoRenderersOfDifferentSizesCoexist) {
  Plant plant(kModelPath);
  CameraRenderer small(plant.model());
  RenderOptions large_options;
  large_options.width_px = 640;
  large_options.height_px = 480;
  CameraRenderer large(plant.model(), large_options);
  const int camera = small.camera_id("external_camera");
  const ImageStats small_stats = stats_of(small.render(plant.data(), camera));
  const ImageStats large_stats = stats_of(large.render(plant.data(), camera));
  EXPECT_EQ(large.render(plant.data(), camera).rgb.size(), 640u * 480u * 3u);
  EXPECT_NEAR(small_stats.mean, large_stats.mean, 10.0) << "the same view at two resolutions";
}

// the child process of the death test below: renders with OSMesa in a process that has never loaded EGL
[[noreturn]] void render_with_osmesa_and_exit() {
  bool ok = false;
  {  // destroyed before exit, so that leak checkers see the renderer's clean-up
    Plant plant(kModelPath);
    RenderOptions options;
    options.backend = GlBackend::kOsMesa;
    CameraRenderer renderer(plant.model(), options);
    const ImageStats stats = stats_of(renderer.render(plant.data(), renderer.camera_id("external_camera")));
    std::fprintf(stderr, "osmesa backend=%s variance=%.0f\n", std::string(to_string(renderer.backend())).c_str(),
                 stats.variance);
    ok = renderer.backend() == GlBackend::kOsMesa && stats.variance > 100.0;
  }
  std::exit(ok ? 0 : 1);
}

TEST(CameraRendererDeathTest, OsMesaFallbackRendersInAFreshProcess) {
  // MuJoCo binds its GL functions once per process: run the OSMesa renderer in a re-executed child
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(render_with_osmesa_and_exit(), ::testing::ExitedWithCode(0), "osmesa backend=osmesa");
}

TEST(CameraRenderer, RefusesToSwitchBackendInOneProcess) {
  Plant plant(kModelPath);
  CameraRenderer first(plant.model());
  RenderOptions other;
  other.backend = first.backend() == GlBackend::kEgl ? GlBackend::kOsMesa : GlBackend::kEgl;
  EXPECT_THROW(CameraRenderer(plant.model(), other), std::runtime_error);
}

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::uint32_t u32_be(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  return (std::uint32_t{bytes[at]} << 24) | (std::uint32_t{bytes[at + 1]} << 16) | (std::uint32_t{bytes[at + 2]} << 8) |
         bytes[at + 3];
}

RgbImage test_pattern(int width_px, int height_px) {
  RgbImage image{width_px, height_px, std::vector<std::uint8_t>(static_cast<std::size_t>(width_px * height_px * 3))};
  for (std::size_t i = 0; i < image.rgb.size(); ++i) image.rgb[i] = static_cast<std::uint8_t>((i * 7 + i / 3) % 251);
  return image;
}

TEST(ImageFiles, PpmHoldsTheHeaderAndThePixels) {
  const RgbImage image = test_pattern(5, 3);
  const std::string path = (std::filesystem::temp_directory_path() / "prescient_sim_test.ppm").string();
  write_ppm(image, path);
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const std::string header = "P6\n5 3\n255\n";
  ASSERT_EQ(bytes.size(), header.size() + image.rgb.size());
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(header.size())), header);
  EXPECT_TRUE(std::equal(image.rgb.begin(), image.rgb.end(), bytes.begin() + static_cast<std::ptrdiff_t>(header.size())));
}

TEST(ImageFiles, PngRoundTripsThroughItsStoredBlocks) {
  // wide enough that the scanlines need more than one 64 KiB stored block
  const RgbImage image = test_pattern(300, 100);
  const std::string path = (std::filesystem::temp_directory_path() / "prescient_sim_test.png").string();
  write_png(image, path);
  const std::vector<std::uint8_t> png = read_bytes(path);
  const std::vector<std::uint8_t> signature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  ASSERT_GT(png.size(), 8u);
  ASSERT_TRUE(std::equal(signature.begin(), signature.end(), png.begin()));
  // IHDR
  ASSERT_EQ(std::string(png.begin() + 12, png.begin() + 16), "IHDR");
  EXPECT_EQ(u32_be(png, 16), 300u);
  EXPECT_EQ(u32_be(png, 20), 100u);
  EXPECT_EQ(png[24], 8);  // bit depth
  EXPECT_EQ(png[25], 2);  // RGB
  // IDAT: zlib header, stored blocks, Adler-32
  const std::size_t idat = 8 + 12 + 13;
  ASSERT_EQ(std::string(png.begin() + static_cast<std::ptrdiff_t>(idat + 4), png.begin() + static_cast<std::ptrdiff_t>(idat + 8)), "IDAT");
  const std::size_t idat_length = u32_be(png, idat);
  std::size_t at = idat + 8 + 2;
  std::vector<std::uint8_t> raw;
  int blocks = 0;
  for (bool last = false; !last; ++blocks) {
    last = (png[at] & 1u) != 0;
    const std::size_t length = png[at + 1] | (std::size_t{png[at + 2]} << 8);
    const std::size_t nlength = png[at + 3] | (std::size_t{png[at + 4]} << 8);
    ASSERT_EQ(length ^ 0xFFFFu, nlength);
    raw.insert(raw.end(), png.begin() + static_cast<std::ptrdiff_t>(at + 5), png.begin() + static_cast<std::ptrdiff_t>(at + 5 + length));
    at += 5 + length;
  }
  EXPECT_GT(blocks, 1);
  EXPECT_EQ(at + 4, idat + 8 + idat_length);
  std::uint32_t a = 1;
  std::uint32_t b = 0;
  for (const std::uint8_t byte : raw) {
    a = (a + byte) % 65521u;
    b = (b + a) % 65521u;
  }
  EXPECT_EQ(u32_be(png, at), (b << 16) | a);
  ASSERT_EQ(raw.size(), 100u * (1u + 300u * 3u));
  for (std::size_t row = 0; row < 100; ++row) {
    EXPECT_EQ(raw[row * 901], 0) << "filter type none";
    ASSERT_TRUE(std::equal(raw.begin() + static_cast<std::ptrdiff_t>(row * 901 + 1), raw.begin() + static_cast<std::ptrdiff_t>(row * 901 + 901),
                           image.rgb.begin() + static_cast<std::ptrdiff_t>(row * 900)));
  }
  // IEND closes the file
  EXPECT_EQ(std::string(png.end() - 8, png.end() - 4), "IEND");
}

TEST(ImageFiles, WritingToAMissingDirectoryThrows) {
  EXPECT_THROW(write_ppm(test_pattern(2, 2), "/nonexistent/dir/x.ppm"), std::runtime_error);
  EXPECT_THROW(write_png(test_pattern(2, 2), "/nonexistent/dir/x.png"), std::runtime_error);
}

}  // namespace
}  // namespace prescient::sim
