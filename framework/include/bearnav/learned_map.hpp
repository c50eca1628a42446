#pragma once
// What repeats learned about a map (format version 3, maps/FORMAT.md "Version 3"): learned.bin
// holds, for local maps whose features a repeat changed, the whole new feature set with a rating
// per feature. The last committed record of a local map replaces its taught features whenever the
// map is loaded or opened; the taught record in local_maps.bin is never changed.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "bearnav/export.hpp"
#include "bearnav/map.hpp"

namespace bearnav {

// One record of learned.bin: a local map's whole new feature set with its LearnedState.
struct LearnedLocalMap : LearnedState {
  std::uint32_t index = 0;  // of the local map in local_maps.bin
  Features features;
};

// The last committed record of each local map, every record's frame and CRC checked; an empty
// result for a map that holds no learned.bin. Errors name the file, the record and the field.
BEARNAV_API std::map<std::uint32_t, LearnedLocalMap> read_learned(
    const std::filesystem::path& map_directory);

// Appends learned records to a map folder and commits them. commit() fsyncs learned.bin, then
// replaces manifest.json atomically with one whose /files/learned.bin covers them, so a process
// killed at any moment leaves the map as of its last commit. One writer per map at a time: a
// second is refused (an advisory lock on learned.bin).
class BEARNAV_API LearnedMapWriter {
 public:
  LearnedMapWriter(const std::filesystem::path& map_directory, MapWriteOptions options = {});
  ~LearnedMapWriter();
  LearnedMapWriter(const LearnedMapWriter&) = delete;
  LearnedMapWriter& operator=(const LearnedMapWriter&) = delete;

  // Throws Error when the index is outside the map or the descriptors do not match its manifest.
  void append(const LearnedLocalMap& record);
  void commit();
  std::size_t committed_records() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bearnav
