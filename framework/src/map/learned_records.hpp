#pragma once
// learned.bin as the loader applies it (spec: maps/FORMAT.md, "Version 3").
#include <cstdint>
#include <filesystem>
#include <map>

#include "bearnav/learned_map.hpp"
#include "map_records.hpp"

namespace bearnav::detail {

// The last committed record of each local map; every committed record's frame and CRC checked.
std::map<std::uint32_t, LearnedLocalMap> read_learned(const std::filesystem::path& directory,
                                                       const ManifestContents& contents);
// The learned features take the place of the taught ones.
void apply_learned(LocalMap& local_map, const LearnedLocalMap& learned);

}  // namespace bearnav::detail
