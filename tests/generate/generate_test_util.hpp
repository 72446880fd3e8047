// generate/generate_test_util.hpp: shared helpers of the generator tests — the shipped copy, a temporary folder.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "prescient/retarget/retarget.hpp"

namespace prescient::generate::testing {

// the shipped generated copy and how it was made (data/generated/README.md)
inline std::filesystem::path shipped_dir() { return std::filesystem::path(PRESCIENT_SOURCE_DIR) / "data" / "generated"; }
inline constexpr std::uint64_t kShippedSeed = 2023;
inline constexpr const char* kShippedDataset = "multiple_tasks";

// the robot of data/robot, loaded once
inline const retarget::RetargetModel& robot_model() {
  static const retarget::RetargetModel model = retarget::make_retarget_model(retarget::load_default_robot_home());
  return model;
}

// a measured number: in the XML report and on stdout
inline void report(const std::string& key, double value) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
  std::printf("[ measured ] %s = %.4g\n", key.c_str(), value);
}

// a fresh folder under the system temporary folder, removed at the end
class TempFolder {
 public:
  TempFolder() {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (std::string("prescient_generate_") + info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace prescient::generate::testing
