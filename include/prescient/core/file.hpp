// core/file.hpp: whole-file writes that never leave a half-written file.
#pragma once

#include <filesystem>
#include <string>

namespace prescient::core {

// writes a string to a file atomically (path + ".tmp-<pid>", then rename), creating missing parent folders;
// throws InputError on failure
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

}  // namespace prescient::core
