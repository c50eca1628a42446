#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <vector>

#include "bearnav/file_io.hpp"
#include "bearnav/map.hpp"
#include "map_records.hpp"

namespace bearnav {
namespace {

[[noreturn]] void fail_io(const std::filesystem::path& file, const std::string& what) {
  throw Error(file.string() + ": " + what + ": " + std::strerror(errno));
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  ::gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// Creates the map folder, or takes an empty existing one. Returns whether it created the folder.
bool prepare_directory(const std::filesystem::path& directory) {
  const auto refuse = [&] {
    throw Error(directory.string() +
                ": already exists and is not an empty folder; a map is never written over "
                "another, so choose a new --map folder or remove this one");
  };
  std::error_code error;
  if (directory.has_parent_path()) {
    std::filesystem::create_directories(directory.parent_path(), error);
    if (error)
      throw Error(directory.parent_path().string() + ": cannot create the folder: " +
                  error.message());
  }
  if (::mkdir(directory.c_str(), 0755) == 0) return true;
  const int mkdir_error = errno;
  if (mkdir_error != EEXIST)
    throw Error(directory.string() + ": cannot create the map folder: " +
                std::strerror(mkdir_error));
  if (!std::filesystem::is_directory(directory, error) ||
      !std::filesystem::is_empty(directory, error) || error)
    refuse();
  return false;
}

// What a MapWriter made before its first commit; removed again when that commit fails, so a
// failed start (disk full, a folder taken by a racing teach) leaves nothing that blocks the next
// teach, and never touches files that another writer created.
struct StartedMap {
  explicit StartedMap(const std::filesystem::path& dir)
      : directory(dir), created_directory(prepare_directory(dir)) {}
  ~StartedMap() {
    if (committed) return;
    for (const auto& file : created_files) ::unlink(file.c_str());
    if (created_directory) ::rmdir(directory.c_str());
  }
  StartedMap(const StartedMap&) = delete;
  StartedMap& operator=(const StartedMap&) = delete;
  void created(const std::filesystem::path& file) { created_files.push_back(file); }

  std::filesystem::path directory;
  bool created_directory;
  std::vector<std::filesystem::path> created_files;
  bool committed = false;
};

// An append-only data file that knows how much of it has been handed to the kernel.
class AppendFile {
 public:
  // O_EXCL: of two teaches racing into one empty folder, the second fails here.
  AppendFile(StartedMap& start, std::filesystem::path path, const std::string& header)
      : path_(std::move(path)) {
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      if (errno == EEXIST)
        throw Error(path_.string() + ": already exists; another teach is writing this map folder");
      fail_io(path_, "cannot create");
    }
    start.created(path_);
    append(header);
  }
  ~AppendFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  void append(const std::string& bytes) {
    write_all(fd_, path_, bytes);
    bytes_ += bytes.size();
  }
  void sync() {
    if (::fsync(fd_) != 0) fail_io(path_, "fsync failed");
  }
  std::uint64_t bytes() const { return bytes_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t bytes_ = 0;
};

}  // namespace

struct MapWriter::Impl {
  Impl(const std::filesystem::path& dir, MapManifest m, MapWriteOptions o)
      : start(dir),
        directory(dir),
        options(o),
        profile(start, directory / detail::kProfileFile,
                detail::file_header(detail::kProfileMagic)),
        local_maps(start, directory / detail::kLocalMapsFile,
                   detail::file_header(detail::kLocalMapsMagic)),
        index(start, directory / detail::kIndexFile, detail::file_header(detail::kIndexMagic)) {
    contents.manifest = std::move(m);
    contents.manifest.format_version = kMapFormatVersion;
    contents.manifest.complete = false;
    if (contents.manifest.created.empty()) contents.manifest.created = utc_now_iso8601();
  }

  void commit(double path_length, bool complete) {
    if (options.fsync) {
      profile.sync();
      local_maps.sync();
      index.sync();
    }
    contents.manifest.path_length = path_length;
    contents.manifest.complete = complete;
    contents.profile = {profile_records, profile.bytes()};
    contents.local_maps = {local_map_records, local_maps.bytes()};
    contents.index = detail::CommittedFile{local_map_records, index.bytes()};
    write_file_atomically(directory / detail::kManifestFile,
                          detail::manifest_to_json(contents).dump(2) + "\n", options.fsync);
    start.committed = true;
  }

  StartedMap start;
  std::filesystem::path directory;
  MapWriteOptions options;
  detail::ManifestContents contents;
  AppendFile profile;
  AppendFile local_maps;
  AppendFile index;
  std::size_t profile_records = 0;
  std::size_t local_map_records = 0;
};

MapWriter::MapWriter(const std::filesystem::path& directory, MapManifest manifest,
                     MapWriteOptions options)
    : impl_(std::make_unique<Impl>(directory, std::move(manifest), options)) {
  impl_->commit(0.0, false);
}

MapWriter::~MapWriter() = default;

void MapWriter::add_profile_entry(const ProfileEntry& entry) {
  impl_->profile.append(detail::frame_record(detail::encode_profile_entry(entry)));
  ++impl_->profile_records;
}

void MapWriter::add_local_map(const LocalMap& local_map) {
  const DescriptorInfo& expected = impl_->contents.manifest.descriptor_info;
  const cv::Mat& d = local_map.features.descriptors;
  const bool fits = d.empty() || (d.depth() == expected.type && d.channels() == 1 &&
                                  d.cols == expected.length);
  if (!fits || local_map.features.keypoints.size() != static_cast<std::size_t>(d.rows))
    throw Error(impl_->directory.string() + ": local map at " +
                std::to_string(local_map.distance) + " m: " +
                std::to_string(local_map.features.keypoints.size()) + " keypoints with " +
                std::to_string(d.rows) + " descriptors of " + descriptor_type_name(d.depth()) +
                " x " + std::to_string(d.cols) + ", but the map holds " +
                descriptor_type_name(expected.type) + " x " + std::to_string(expected.length));
  if (!local_map.thumbnail.empty() && local_map.thumbnail.type() != CV_8UC1)
    throw Error(impl_->directory.string() + ": a local map thumbnail must be 8-bit greyscale");
  const std::string record = detail::frame_record(detail::encode_local_map(local_map, expected));
  detail::IndexEntry entry;
  entry.offset = impl_->local_maps.bytes();
  std::memcpy(&entry.size, record.data(), 4);
  std::memcpy(&entry.crc, record.data() + 4, 4);
  entry.distance = local_map.distance;
  impl_->local_maps.append(record);
  impl_->index.append(detail::frame_record(detail::encode_index_entry(entry)));
  ++impl_->local_map_records;
}

void MapWriter::commit(double path_length) { impl_->commit(path_length, false); }
void MapWriter::finish(double path_length) { impl_->commit(path_length, true); }
std::size_t MapWriter::profile_entries() const { return impl_->profile_records; }
std::size_t MapWriter::local_maps() const { return impl_->local_map_records; }
const std::filesystem::path& MapWriter::directory() const { return impl_->directory; }

}  // namespace bearnav
