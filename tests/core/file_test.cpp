// core/file_test.cpp: atomic whole-file writes leave the exact bytes, or nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core_test_util.hpp"
#include "prescient/core/file.hpp"

namespace prescient::core {
namespace {

namespace fs = std::filesystem;
using testing::read_file;
using testing::TempFolder;
using testing::throws_input_error;

TEST(WriteFileAtomic, FailureOnAFolderThrowsAndCleansUp) {
  TempFolder temp;
  const fs::path folder = temp.path() / "taken";
  fs::create_directories(folder / "inside");
  EXPECT_TRUE(throws_input_error([&] { write_file_atomic(folder, "x"); }, folder, 0, 0));
  EXPECT_TRUE(fs::is_directory(folder / "inside"));
  for (const auto& entry : fs::directory_iterator(temp.path())) {
    EXPECT_EQ(entry.path().filename(), "taken") << "left behind: " << entry.path();
  }
}

TEST(WriteFileAtomic, WritesExactBytes) {
  TempFolder temp;
  const fs::path path = temp.path() / "bytes.bin";
  const std::string contents("a\0b\r\nc", 6);
  write_file_atomic(path, contents);
  EXPECT_EQ(read_file(path), contents);
}

}  // namespace
}  // namespace prescient::core
