// The map loader: a map folder made of the input, laid out as
//   u8 flags | u16 n | n bytes manifest.json | u16 m | m bytes profile.bin | rest local_maps.bin
// With flag bit 0 the harness recomputes the CRC-32C of every record it can frame, so that
// mutations reach the record decoders behind the checksum. A bad map must be an Error.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "bearnav/map.hpp"
#include "fuzz_support.hpp"

namespace {

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), bit by bit: the harness's own copy.
std::uint32_t crc32c(const std::uint8_t* data, std::size_t size) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0x82F63B78u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// Walks the 16-byte header and the (u32 size, u32 crc, payload) records, fixing each CRC.
void fix_checksums(std::vector<std::uint8_t>& file) {
  std::size_t offset = 16;
  while (offset + 8 <= file.size()) {
    std::uint32_t payload = 0;
    std::memcpy(&payload, file.data() + offset, 4);
    if (payload > file.size() - offset - 8) return;
    const std::uint32_t crc = crc32c(file.data() + offset + 8, payload);
    std::memcpy(file.data() + offset + 4, &crc, 4);
    offset += 8 + payload;
  }
}

std::vector<std::uint8_t> take_bytes(const std::uint8_t*& data, std::size_t& size, std::size_t n) {
  n = std::min(n, size);
  std::vector<std::uint8_t> bytes(data, data + n);
  data += n;
  size -= n;
  return bytes;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bearnav::fuzz;
  const auto flags = take<std::uint8_t>(data, size);
  const auto manifest = take_bytes(data, size, take<std::uint16_t>(data, size));
  auto profile = take_bytes(data, size, take<std::uint16_t>(data, size));
  auto local_maps = take_bytes(data, size, size);
  if (flags & 1) {
    fix_checksums(profile);
    fix_checksums(local_maps);
  }
  const auto dir = scratch() / "map";
  std::filesystem::create_directories(dir);
  write_file(dir / "manifest.json", manifest.data(), manifest.size());
  write_file(dir / "profile.bin", profile.data(), profile.size());
  write_file(dir / "local_maps.bin", local_maps.data(), local_maps.size());
  try {
    const bearnav::Map map = bearnav::Map::load(dir);
    map.length();
    if (!map.profile().empty()) map.profile_at(map.length() / 2);
    if (!map.local_maps().empty()) map.nearest_local_map(map.length() / 2);
  } catch (const bearnav::Error&) {
  }
  return 0;
}
