// core/core_test_util.hpp: shared helpers of the core tests (a per-test temporary folder, InputError checks, the
// shipped recordings, cell edits).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "prescient/core/error.hpp"

namespace prescient::core::testing {

// a fresh folder under the system temporary folder, unique to the running test and process; removed at the end
class TempFolder {
 public:
  TempFolder() {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("prescient_core_") + info->test_suite_name() + "_" + info->name() + "_" +
                       std::to_string(::getpid());
    for (char& c : name) {
      if (c == '/') {
        c = '_';
      }
    }
    path_ = std::filesystem::temp_directory_path() / name;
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

  // writes a file (relative to the folder, parents created) and returns its path
  std::filesystem::path write(const std::filesystem::path& relative, const std::string& contents) const {
    const std::filesystem::path file = path_ / relative;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream out(file, std::ios::binary);
    out << contents;
    return file;
  }

 private:
  std::filesystem::path path_;
};

// the content of a file
inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// success when f throws an InputError naming file at (line, column) with "file:line:column: " in what()
template <typename F>
::testing::AssertionResult throws_input_error(F&& f, const std::filesystem::path& file, int line, int column) {
  try {
    f();
  } catch (const InputError& error) {
    std::string prefix = file.string();
    if (line > 0) {
      prefix += ':';
      prefix += std::to_string(line);
      if (column > 0) {
        prefix += ':';
        prefix += std::to_string(column);
      }
    }
    prefix += ": ";
    if (error.file() != file.string() || error.line() != line || error.column() != column ||
        std::string(error.what()).rfind(prefix, 0) != 0 || error.reason().empty()) {
      return ::testing::AssertionFailure() << "expected an error at " << prefix << " got \"" << error.what()
                                           << "\" (line " << error.line() << ", column " << error.column() << ")";
    }
    return ::testing::AssertionSuccess() << error.what();
  } catch (const std::exception& error) {
    return ::testing::AssertionFailure() << "expected InputError, got another exception: " << error.what();
  }
  return ::testing::AssertionFailure() << "expected InputError at " << file.string() << ":" << line << ":" << column
                                       << ", nothing thrown";
}

// the shipped PutasideBox recordings
inline const std::filesystem::path kPutasideBox = std::filesystem::path(PRESCIENT_SOURCE_DIR) / "data" / "putaside_box";

// the same text with cell (row, column) of its comma-separated rows, both 0-based, replaced
inline std::string replace_cell(const std::string& text, int row, int column, const std::string& cell) {
  std::size_t start = 0;
  for (int r = 0; r < row; ++r) {
    start = text.find('\n', start) + 1;
  }
  for (int c = 0; c < column; ++c) {
    start = text.find(',', start) + 1;
  }
  const std::size_t end = text.find_first_of(",\n", start);
  return text.substr(0, start) + cell + text.substr(end);
}

}  // namespace prescient::core::testing
