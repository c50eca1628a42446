#pragma once
#include <cstddef>
#include <cstdint>

namespace bearnav::detail {

// CRC-32C (Castagnoli), the checksum of every map record. Computed with the SSE4.2 instruction
// where the CPU has it, else slice-by-8 in software (same values), because a 1 km map is some
// 150 MB and loading it must stay well under a second.
std::uint32_t crc32c(const void* data, std::size_t size, std::uint32_t previous = 0);

}  // namespace bearnav::detail
