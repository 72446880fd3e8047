// core/file.cpp: atomic whole-file writes.
#include "prescient/core/file.hpp"

#include <unistd.h>

#include <fstream>
#include <system_error>

#include "prescient/core/error.hpp"

namespace prescient::core {

// writes a string to path + ".tmp-<pid>", then renames it over path
void write_file_atomic(const std::filesystem::path& path, const std::string& contents) {
  const std::string file = path.string();
  std::error_code ec;
  const std::filesystem::path parent = path.parent_path();
  if (!parent.empty() && !std::filesystem::exists(parent, ec)) {
    std::filesystem::create_directories(parent, ec);
    if (ec) {
      throw InputError(file, "cannot create the folder " + parent.string() + ": " + ec.message());
    }
  }
  std::filesystem::path temporary = path;
  temporary += ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw InputError(file, "cannot open " + temporary.string() + " for writing");
    }
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(temporary, ec);
      throw InputError(file, "write error on " + temporary.string());
    }
  }
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw InputError(file, "cannot rename " + temporary.string() + " to the file: " + ec.message());
  }
}

}  // namespace prescient::core
