#pragma once
// What the libFuzzer harnesses share: a scratch folder of their own for the files a loader reads.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace bearnav::fuzz {

// A folder under TMPDIR for this process, made on first use (libFuzzer runs one input at a time).
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path path = std::filesystem::path(tmp ? tmp : "/tmp") /
                                 ("bearnav-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& file, const std::uint8_t* data,
                       std::size_t size) {
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

// Takes a little-endian integer of sizeof(T) bytes from the front of the input (zero past its end).
template <class T>
T take(const std::uint8_t*& data, std::size_t& size) {
  T value = 0;
  for (std::size_t i = 0; i < sizeof(T) && size > 0; ++i, ++data, --size)
    value |= static_cast<T>(static_cast<T>(*data) << (8 * i));
  return value;
}

}  // namespace bearnav::fuzz
