#pragma once
// The byte layout of the map files, shared by the writer and the loader (spec: maps/FORMAT.md).
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

#include "bearnav/error.hpp"
#include "bearnav/map.hpp"

namespace bearnav::detail {

// The format is little-endian; records are copied with memcpy, which needs a little-endian host.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "map format I/O assumes little-endian");

inline constexpr const char* kManifestFile = "manifest.json";
inline constexpr const char* kProfileFile = "profile.bin";
inline constexpr const char* kLocalMapsFile = "local_maps.bin";
inline constexpr const char* kIndexFile = "local_maps.idx";
inline constexpr const char* kLearnedFile = "learned.bin";  // format 3, written by a repeat that learns
inline constexpr const char kProfileMagic[9] = "BNPROFIL";
inline constexpr const char kLocalMapsMagic[9] = "BNLOCMAP";
inline constexpr const char kIndexMagic[9] = "BNMAPIDX";
inline constexpr const char kLearnedMagic[9] = "BNLEARND";
inline constexpr std::size_t kFileHeaderBytes = 16;   // magic[8], u32 version, u32 reserved
inline constexpr std::size_t kRecordHeaderBytes = 8;  // u32 payload bytes, u32 CRC32 of payload

std::string file_header(const char* magic);

class ByteWriter {
 public:
  explicit ByteWriter(std::string& out) : out_(out) {}
  template <class T>
  void put(T value) {
    put_bytes(&value, sizeof(T));
  }
  void put_bytes(const void* data, std::size_t size) {
    out_.append(static_cast<const char*>(data), size);
  }

 private:
  std::string& out_;
};

// Reads one record's payload; running past its end is an Error naming file, record and field.
class ByteReader {
 public:
  ByteReader(const unsigned char* data, std::size_t size, std::string where)
      : data_(data), size_(size), where_(std::move(where)) {}
  template <class T>
  T get(const char* field) {
    T value;
    std::memcpy(&value, take(sizeof(T), field), sizeof(T));
    return value;
  }
  const unsigned char* take(std::size_t size, const char* field);
  std::size_t remaining() const { return size_ - offset_; }
  const std::string& where() const { return where_; }

 private:
  const unsigned char* data_;
  std::size_t size_;
  std::size_t offset_ = 0;
  std::string where_;
};

// Header and payload of one record, ready to append.
std::string frame_record(const std::string& payload);
std::string encode_profile_entry(const ProfileEntry& entry);
// Writes `descriptor` as the record's descriptor type; the caller has checked that they agree.
std::string encode_local_map(const LocalMap& local_map, const DescriptorInfo& descriptor);
ProfileEntry decode_profile_entry(ByteReader& reader);

// A checked local map record whose descriptors and thumbnail are left in place: the loader copies
// those of all local maps into shared blocks (Map::load).
struct DecodedLocalMap {
  LocalMap local_map;                          // all but features.descriptors and thumbnail
  const unsigned char* descriptors = nullptr;  // keypoint count x descriptor length elements
  const unsigned char* thumbnail = nullptr;    // thumbnail_height x thumbnail_width bytes
  int thumbnail_width = 0;
  int thumbnail_height = 0;
};
DecodedLocalMap decode_local_map(ByteReader& reader, const DescriptorInfo& expected);
// A record's descriptor type and length, which must be the manifest's; otherwise an Error.
std::pair<int, int> read_descriptor_kind(ByteReader& reader, const DescriptorInfo& expected);

// Where one local map record lies in local_maps.bin and what it starts with (format 3): the
// index lets a repeat open a map of any length by reading one small file.
struct IndexEntry {
  std::uint64_t offset = 0;  // of the record's header
  std::uint32_t size = 0;    // of its payload
  std::uint32_t crc = 0;     // CRC-32C of its payload
  double distance = 0.0;
};
inline constexpr std::size_t kIndexEntryBytes = 24;
std::string encode_index_entry(const IndexEntry& entry);
// `payload` holds kIndexEntryBytes bytes.
IndexEntry decode_index_entry(const unsigned char* payload);

// How much of a data file the manifest has made part of the map.
struct CommittedFile {
  std::size_t records = 0;
  std::uint64_t bytes = kFileHeaderBytes;
};

struct ManifestContents {
  MapManifest manifest;
  CommittedFile profile;
  CommittedFile local_maps;
  std::optional<CommittedFile> index;  // written since format 3
  std::optional<CommittedFile> learned;  // absent until a repeat has learned into the map
};

nlohmann::json manifest_to_json(const ManifestContents& contents);
ManifestContents read_manifest(const std::filesystem::path& directory);

}  // namespace bearnav::detail
