#include "bearnav/learned_map.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "bearnav/file_io.hpp"
#include "crc32.hpp"
#include "learned_records.hpp"
#include "map_records.hpp"

namespace bearnav {
namespace {

// The layout map_records.cpp checks for the local map records, which learned records share.
constexpr std::size_t kKeypointBytes = 28;
static_assert(sizeof(cv::KeyPoint) == kKeypointBytes, "cv::KeyPoint is stored as 28 bytes");

std::string encode_learned(const LearnedLocalMap& record, const DescriptorInfo& descriptor) {
  const Features& f = record.features;
  std::string payload;
  detail::ByteWriter out(payload);
  out.put<std::uint32_t>(record.index);
  out.put<std::uint32_t>(record.generation);
  out.put<std::uint32_t>(static_cast<std::uint32_t>(f.keypoints.size()));
  out.put<std::int32_t>(descriptor.type);
  out.put<std::int32_t>(descriptor.length);
  if (!f.keypoints.empty()) out.put_bytes(f.keypoints.data(), f.keypoints.size() * kKeypointBytes);
  const cv::Mat descriptors = f.descriptors.isContinuous() ? f.descriptors : f.descriptors.clone();
  if (!descriptors.empty())
    out.put_bytes(descriptors.data, descriptors.total() * descriptors.elemSize());
  out.put_bytes(record.ratings.data(), record.ratings.size() * sizeof(float));
  out.put_bytes(record.origins.data(), record.origins.size());
  return payload;
}

LearnedLocalMap decode_learned(detail::ByteReader& in, const DescriptorInfo& expected,
                               std::size_t local_maps) {
  LearnedLocalMap record;
  record.index = in.get<std::uint32_t>("local_map_index");
  if (record.index >= local_maps)
    throw Error(in.where() + ": field local_map_index: " + std::to_string(record.index) +
                ", but the map has " + std::to_string(local_maps) + " local maps");
  record.generation = in.get<std::uint32_t>("generation");
  const auto count = in.get<std::uint32_t>("feature_count");
  const auto [type, length] = detail::read_descriptor_kind(in, expected);
  Features& f = record.features;
  f.info = expected;
  const unsigned char* keypoints = in.take(std::size_t(count) * kKeypointBytes, "keypoints");
  f.keypoints.resize(count);
  if (count > 0) std::memcpy(f.keypoints.data(), keypoints, std::size_t(count) * kKeypointBytes);
  f.descriptors.create(int(count), length, type);
  const std::size_t descriptor_bytes = std::size_t(count) * std::size_t(length) * CV_ELEM_SIZE(type);
  const unsigned char* descriptors = in.take(descriptor_bytes, "descriptors");
  if (descriptor_bytes > 0) std::memcpy(f.descriptors.data, descriptors, descriptor_bytes);
  record.ratings.resize(count);
  const unsigned char* ratings = in.take(std::size_t(count) * sizeof(float), "ratings");
  if (count > 0) std::memcpy(record.ratings.data(), ratings, std::size_t(count) * sizeof(float));
  const unsigned char* origins = in.take(count, "origins");
  record.origins.resize(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    if (origins[i] > 1)
      throw Error(in.where() + ": field origins: feature " + std::to_string(i) + " has origin " +
                  std::to_string(origins[i]) + ", expected 0 (taught) or 1 (learned)");
    record.origins[i] = static_cast<FeatureOrigin>(origins[i]);
  }
  if (in.remaining() != 0)
    throw Error(in.where() + ": " + std::to_string(in.remaining()) +
                " bytes after the origins; the record size does not match its contents");
  return record;
}

[[noreturn]] void fail_io(const std::filesystem::path& file, const std::string& what) {
  throw Error(file.string() + ": " + what + ": " + std::strerror(errno));
}

}  // namespace

namespace detail {

std::map<std::uint32_t, LearnedLocalMap> read_learned(const std::filesystem::path& directory,
                                                       const ManifestContents& contents) {
  std::map<std::uint32_t, LearnedLocalMap> latest;
  if (!contents.learned) return latest;
  const std::filesystem::path file = directory / kLearnedFile;
  const CommittedFile& committed = *contents.learned;
  const std::string bytes = read_file(file, "learned map data");
  if (bytes.size() < committed.bytes)
    throw Error(file.string() + ": truncated: manifest.json /files/" + kLearnedFile +
                "/bytes commits " + std::to_string(committed.bytes) + " bytes, the file has " +
                std::to_string(bytes.size()));
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  if (std::memcmp(data, kLearnedMagic, 8) != 0)
    throw Error(file.string() + ": field magic: expected \"" + kLearnedMagic +
                "\"; not a learned map data file");
  std::uint32_t version = 0;
  std::memcpy(&version, data + 8, 4);
  if (version != 3)
    throw Error(file.string() + ": field version: " + std::to_string(version) + ", expected 3");
  const std::size_t end = static_cast<std::size_t>(committed.bytes);
  std::size_t offset = kFileHeaderBytes;
  for (std::size_t i = 0; i < committed.records; ++i) {
    const std::string where = file.string() + ": record " + std::to_string(i) + " (byte " +
                              std::to_string(offset) + ")";
    if (end - offset < kRecordHeaderBytes)
      throw Error(where + ": field header: runs past the committed end of the file (" +
                  std::to_string(end) + " bytes)");
    std::uint32_t size = 0, crc = 0;
    std::memcpy(&size, data + offset, 4);
    std::memcpy(&crc, data + offset + 4, 4);
    const std::size_t payload = offset + kRecordHeaderBytes;
    if (end - payload < size)
      throw Error(where + ": field payload_size: " + std::to_string(size) +
                  " bytes run past the committed end of the file (" + std::to_string(end) +
                  " bytes)");
    if (crc32c(data + payload, size) != crc)
      throw Error(where + ": field crc32c: does not match the payload; the record is corrupt");
    ByteReader reader(data + payload, size, where);
    LearnedLocalMap record = decode_learned(reader, contents.manifest.descriptor_info,
                                            contents.local_maps.records);
    const std::uint32_t index = record.index;
    latest[index] = std::move(record);
    offset = payload + size;
  }
  if (offset != end)
    throw Error(file.string() + ": manifest.json /files/" + kLearnedFile + " commits " +
                std::to_string(committed.records) + " records in " + std::to_string(end) +
                " bytes, but they end at byte " + std::to_string(offset));
  return latest;
}

void apply_learned(LocalMap& local_map, const LearnedLocalMap& learned) {
  local_map.features.keypoints = learned.features.keypoints;
  local_map.features.descriptors = learned.features.descriptors;
}

}  // namespace detail

std::map<std::uint32_t, LearnedLocalMap> read_learned(const std::filesystem::path& directory) {
  return detail::read_learned(directory, detail::read_manifest(directory));
}

struct LearnedMapWriter::Impl {
  std::filesystem::path directory;
  std::filesystem::path file;
  MapWriteOptions options;
  nlohmann::json manifest;  // as read, so that what this writer does not know is kept
  DescriptorInfo descriptor;
  std::size_t local_maps = 0;
  int fd = -1;
  std::size_t records = 0, committed = 0;
  std::uint64_t bytes = 0;

  ~Impl() {
    if (fd >= 0) ::close(fd);  // also releases the lock
  }
};

LearnedMapWriter::LearnedMapWriter(const std::filesystem::path& directory, MapWriteOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.directory = directory;
  w.file = directory / detail::kLearnedFile;
  w.options = options;
  const detail::ManifestContents contents = detail::read_manifest(directory);
  w.manifest = read_json_file(directory / detail::kManifestFile, "map manifest", false);
  w.descriptor = contents.manifest.descriptor_info;
  w.local_maps = contents.local_maps.records;
  w.fd = ::open(w.file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (w.fd < 0) fail_io(w.file, "cannot open for learning");
  if (::flock(w.fd, LOCK_EX | LOCK_NB) != 0)
    throw Error(w.file.string() + ": another repeat is learning into this map; run one at a time");
  struct stat info {};
  if (::fstat(w.fd, &info) != 0 || !S_ISREG(info.st_mode))
    throw Error(w.file.string() + ": not a regular file; expected the map's learned records");
  // What lies past the committed end was being written when a learner was killed: not part of
  // the map, so it is cut off before anything new is appended.
  if (contents.learned) {
    if (std::uint64_t(info.st_size) < contents.learned->bytes)
      throw Error(w.file.string() + ": truncated: manifest.json /files/" + detail::kLearnedFile +
                  "/bytes commits " + std::to_string(contents.learned->bytes) +
                  " bytes, the file has " + std::to_string(info.st_size));
    w.bytes = contents.learned->bytes;
    w.records = w.committed = contents.learned->records;
    if (::ftruncate(w.fd, off_t(w.bytes)) != 0) fail_io(w.file, "cannot truncate");
  } else {
    if (::ftruncate(w.fd, 0) != 0) fail_io(w.file, "cannot truncate");
    std::string header = detail::file_header(detail::kLearnedMagic);
    const std::uint32_t version = 3;
    std::memcpy(header.data() + 8, &version, 4);
    write_all(w.fd, w.file, header);
    w.bytes = header.size();
  }
  if (::lseek(w.fd, off_t(w.bytes), SEEK_SET) < 0) fail_io(w.file, "cannot seek");
}

LearnedMapWriter::~LearnedMapWriter() = default;

void LearnedMapWriter::append(const LearnedLocalMap& record) {
  Impl& w = *impl_;
  const Features& f = record.features;
  const cv::Mat& d = f.descriptors;
  if (record.index >= w.local_maps)
    throw Error(w.file.string() + ": learned record for local map " +
                std::to_string(record.index) + ", but the map has " +
                std::to_string(w.local_maps));
  const bool fits = f.keypoints.empty()
                        ? d.rows == 0
                        : d.depth() == w.descriptor.type && d.channels() == 1 &&
                              d.cols == w.descriptor.length &&
                              std::size_t(d.rows) == f.keypoints.size();
  if (!fits || record.ratings.size() != f.keypoints.size() ||
      record.origins.size() != f.keypoints.size())
    throw Error(w.file.string() + ": learned record for local map " +
                std::to_string(record.index) + ": " + std::to_string(f.keypoints.size()) +
                " keypoints with " + std::to_string(d.rows) + " descriptors of " +
                descriptor_type_name(d.depth()) + " x " + std::to_string(d.cols) + ", " +
                std::to_string(record.ratings.size()) + " ratings and " +
                std::to_string(record.origins.size()) + " origins; the map holds " +
                descriptor_type_name(w.descriptor.type) + " x " +
                std::to_string(w.descriptor.length));
  const std::string framed = detail::frame_record(encode_learned(record, w.descriptor));
  write_all(w.fd, w.file, framed);
  w.bytes += framed.size();
  ++w.records;
}

void LearnedMapWriter::commit() {
  Impl& w = *impl_;
  if (w.records == w.committed) return;
  if (w.options.fsync && ::fsync(w.fd) != 0) fail_io(w.file, "fsync failed");
  w.manifest["files"][detail::kLearnedFile] = {{"records", w.records}, {"bytes", w.bytes}};
  // Older builds would load the map without what was learned; version 3 makes them refuse it. A
  // version 1 manifest keeps its number, which tells the loader how its frontend was recorded.
  if (w.manifest.value("format_version", 0) == 2) w.manifest["format_version"] = 3;
  write_file_atomically(w.directory / detail::kManifestFile, w.manifest.dump(2) + "\n",
                        w.options.fsync);
  w.committed = w.records;
}

std::size_t LearnedMapWriter::committed_records() const { return impl_->committed; }

}  // namespace bearnav
