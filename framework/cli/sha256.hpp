#pragma once
#include <filesystem>
#include <string>

namespace bearnav::cli {

// SHA-256 (FIPS 180-4) of a file's contents, as 64 lowercase hex digits, the way sha256sum
// prints it. Throws Error naming the file when it cannot be read.
std::string sha256_of_file(const std::filesystem::path& file);

}  // namespace bearnav::cli
