// SHA-256 (FIPS 180-4) of bytes and of files, as lowercase hex: what RESULT.json records of each
// input so a result can be traced to the exact observations, journal and images it came from.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace goniocal::io {

std::string sha256_hex(std::string_view bytes);

// Reads the file in blocks. Throws Error(bad_input) naming the path when it cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace goniocal::io
