#include "bearnav/map.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <condition_variable>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

#include "crc32.hpp"
#include "learned_records.hpp"
#include "map_records.hpp"

namespace bearnav {
namespace {

std::string hex32(std::uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", value);
  return text;
}

// A data file holding at least its committed bytes, open for reading; the caller closes it.
int open_committed(const std::filesystem::path& file, const detail::CommittedFile& committed,
                   const char* name) {
  // O_NONBLOCK: a FIFO in place of a data file must be refused, not waited on.
  const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw Error(file.string() + ": cannot open: " + std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    throw Error(file.string() + ": not a regular file; expected the map's " + name);
  }
  const auto actual = static_cast<std::uint64_t>(info.st_size);
  if (actual < committed.bytes) {
    ::close(fd);
    throw Error(file.string() + ": truncated: manifest.json /files/" + name + "/bytes commits " +
                std::to_string(committed.bytes) + " bytes, the file has " +
                std::to_string(actual));
  }
  return fd;
}

// The committed part of a data file, mapped read-only: a 1 km map is some 150 MB, and copying
// it into a buffer first would cost as much as checking it.
class CommittedBytes {
 public:
  CommittedBytes(const std::filesystem::path& file, const detail::CommittedFile& committed,
                 const char* name) {
    const int fd = open_committed(file, committed, name);
    size_ = static_cast<std::size_t>(committed.bytes);
    void* mapped = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    ::close(fd);
    if (mapped == MAP_FAILED) throw Error(file.string() + ": cannot map: " + std::strerror(errno));
    data_ = static_cast<const unsigned char*>(mapped);
  }
  ~CommittedBytes() { ::munmap(const_cast<unsigned char*>(data_), size_); }
  CommittedBytes(const CommittedBytes&) = delete;
  CommittedBytes& operator=(const CommittedBytes&) = delete;
  const unsigned char* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  const unsigned char* data_ = nullptr;
  std::size_t size_ = 0;
};

struct RecordSpan {
  std::size_t offset = 0;  // of the payload
  std::uint32_t size = 0;
  std::uint32_t crc = 0;
  double distance = 0.0;  // of a local map whose map was opened lazily
};

void check_file_header(const unsigned char* header, std::size_t committed_bytes,
                       const std::filesystem::path& file, const char* magic) {
  if (committed_bytes < detail::kFileHeaderBytes || std::memcmp(header, magic, 8) != 0)
    throw Error(file.string() + ": field magic: expected \"" + magic + "\"; not a map data file");
  std::uint32_t version = 0;
  std::memcpy(&version, header + 8, 4);
  if (version < static_cast<std::uint32_t>(kOldestMapFormatVersion) ||
      version > static_cast<std::uint32_t>(kMapFormatVersion))
    throw Error(file.string() + ": field version: " + std::to_string(version) + ", expected " +
                std::to_string(kOldestMapFormatVersion) + " to " +
                std::to_string(kMapFormatVersion));
}

// Checks the frame of every committed record, reading each record's 8-byte header with
// header_at(index, offset, header). Bytes after the committed end (a record a killed teach was
// writing) are not read.
template <class HeaderAt>
std::vector<RecordSpan> frame_records(std::size_t total, const std::filesystem::path& file,
                                      const detail::CommittedFile& committed, const char* name,
                                      HeaderAt&& header_at) {
  // Every record takes at least its header, so a count the bytes cannot hold is refused before
  // anything is allocated for it.
  const std::size_t most = (total - detail::kFileHeaderBytes) / detail::kRecordHeaderBytes;
  if (committed.records > most)
    throw Error(file.string() + ": manifest.json /files/" + name + "/records commits " +
                std::to_string(committed.records) + " records, but " + std::to_string(total) +
                " committed bytes hold at most " + std::to_string(most));
  std::vector<RecordSpan> spans(committed.records);
  std::size_t offset = detail::kFileHeaderBytes;
  for (std::size_t i = 0; i < spans.size(); ++i) {
    if (total - offset < detail::kRecordHeaderBytes)
      throw Error(file.string() + ": record " + std::to_string(i) + " (byte " +
                  std::to_string(offset) + "): field header: runs past the committed end of the " +
                  "file (" + std::to_string(total) + " bytes)");
    RecordSpan& span = spans[i];
    unsigned char header[detail::kRecordHeaderBytes];
    header_at(i, offset, header);
    std::memcpy(&span.size, header, 4);
    std::memcpy(&span.crc, header + 4, 4);
    span.offset = offset + detail::kRecordHeaderBytes;
    if (total - span.offset < span.size)
      throw Error(file.string() + ": record " + std::to_string(i) + " (byte " +
                  std::to_string(offset) + "): field payload_size: " + std::to_string(span.size) +
                  " bytes run past the committed end of the file (" + std::to_string(total) +
                  " bytes)");
    offset = span.offset + span.size;
  }
  if (offset != total)
    throw Error(file.string() + ": manifest.json /files/" + name + " commits " +
                std::to_string(committed.records) + " records in " + std::to_string(total) +
                " bytes, but they end at byte " + std::to_string(offset));
  return spans;
}

std::vector<RecordSpan> frame_records(const CommittedBytes& bytes,
                                      const std::filesystem::path& file,
                                      const detail::CommittedFile& committed, const char* name,
                                      const char* magic) {
  check_file_header(bytes.data(), bytes.size(), file, magic);
  return frame_records(bytes.size(), file, committed, name,
                       [&](std::size_t, std::size_t offset, unsigned char* header) {
                         std::memcpy(header, bytes.data() + offset, detail::kRecordHeaderBytes);
                       });
}

std::size_t worker_count(std::size_t items) {
  return std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1,
                                 std::max<std::size_t>(1, items / 64));
}

// Calls work(worker, begin, end) on worker_count(items) threads, each with its own contiguous
// slice of [0, items).
template <class Work>
void for_slices(std::size_t items, Work&& work) {
  const std::size_t workers = worker_count(items);
  auto slice = [&](std::size_t worker) {
    work(worker, items * worker / workers, items * (worker + 1) / workers);
  };
  std::vector<std::thread> threads;
  for (std::size_t worker = 1; worker < workers; ++worker) threads.emplace_back(slice, worker);
  slice(0);
  for (auto& thread : threads) thread.join();
}

// Checks one record's CRC32 and decodes its payload; a problem is an Error naming the record.
template <class Decode>
auto decode_checked(const unsigned char* payload, const RecordSpan& span, std::size_t index,
                    const std::filesystem::path& file, Decode&& decode) {
  const std::string where = file.string() + ": record " + std::to_string(index) + " (byte " +
                            std::to_string(span.offset - detail::kRecordHeaderBytes) + ")";
  const std::uint32_t actual = detail::crc32c(payload, span.size);
  if (actual != span.crc)
    throw Error(where + ": field crc32c: stored " + hex32(span.crc) + ", computed " +
                hex32(actual) + "; the record is corrupt");
  detail::ByteReader reader(payload, span.size, where);
  return decode(reader);
}

// Checks every record's CRC32 and decodes it, on all cores: the records are independent. The
// error reported is that of the first bad record, as a sequential reader would report it.
template <class Record, class Decode>
std::vector<Record> read_records(const CommittedBytes& bytes, const std::filesystem::path& file,
                                 const detail::CommittedFile& committed, const char* name,
                                 const char* magic, Decode&& decode) {
  const std::vector<RecordSpan> spans = frame_records(bytes, file, committed, name, magic);
  std::vector<Record> records(spans.size());
  std::vector<std::pair<std::size_t, std::string>> failures(worker_count(spans.size()),
                                                            {SIZE_MAX, ""});
  for_slices(spans.size(), [&](std::size_t worker, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      try {
        records[i] = decode_checked(bytes.data() + spans[i].offset, spans[i], i, file, decode);
      } catch (const Error& e) {
        failures[worker] = {i, e.what()};
        return;
      }
    }
  });
  const auto first = std::min_element(failures.begin(), failures.end());
  if (first->first != SIZE_MAX) throw Error(first->second);
  return records;
}

// A hint that the kernel may back the block's whole 2 MiB pieces with huge pages: one page fault
// each instead of 512, and on a virtual machine a fault costs some microseconds.
void advise_huge_pages(const cv::Mat& block) {
  constexpr std::uintptr_t kHugePage = std::uintptr_t(2) << 20;
  const auto start = reinterpret_cast<std::uintptr_t>(block.datastart);
  const auto begin = (start + kHugePage - 1) & ~(kHugePage - 1);
  const auto end = reinterpret_cast<std::uintptr_t>(block.dataend) & ~(kHugePage - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Copies the descriptors of all local maps into one matrix and their thumbnails into one buffer;
// each local map holds a view of its rows, and the block lives as long as any view (cv::Mat
// reference counting). One allocation per local map, 5,000 on a 1 km map, cost a fresh page
// fault every 4 KiB copied, which was most of the load time.
std::vector<LocalMap> assemble_local_maps(std::vector<detail::DecodedLocalMap>& decoded,
                                          const DescriptorInfo& descriptor,
                                          const std::filesystem::path& file) {
  std::vector<std::size_t> first_row(decoded.size()), first_thumbnail_byte(decoded.size());
  std::size_t rows = 0, thumbnail_bytes = 0;
  for (std::size_t i = 0; i < decoded.size(); ++i) {
    first_row[i] = rows;
    rows += decoded[i].local_map.features.keypoints.size();
    first_thumbnail_byte[i] = thumbnail_bytes;
    thumbnail_bytes += std::size_t(decoded[i].thumbnail_width) * decoded[i].thumbnail_height;
  }
  constexpr auto kMatLimit = std::size_t(std::numeric_limits<int>::max());
  if (rows > kMatLimit || thumbnail_bytes > kMatLimit)
    throw Error(file.string() + ": " + std::to_string(rows) + " keypoints and " +
                std::to_string(thumbnail_bytes) + " thumbnail bytes; at most " +
                std::to_string(kMatLimit) + " of each fit in memory as one map");
  cv::Mat descriptors(int(rows), descriptor.length, descriptor.type);
  cv::Mat thumbnails(1, int(thumbnail_bytes), CV_8UC1);
  advise_huge_pages(descriptors);
  advise_huge_pages(thumbnails);

  std::vector<LocalMap> local_maps(decoded.size());
  for_slices(decoded.size(), [&](std::size_t, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      LocalMap& local_map = local_maps[i] = std::move(decoded[i].local_map);
      cv::Mat& own = local_map.features.descriptors;
      const int count = static_cast<int>(local_map.features.keypoints.size());
      if (count > 0 && !descriptors.empty()) {
        own = descriptors.rowRange(int(first_row[i]), int(first_row[i]) + count);
        std::memcpy(own.data, decoded[i].descriptors, own.total() * own.elemSize());
      } else {
        own.create(count, descriptor.length, descriptor.type);
      }
      const int width = decoded[i].thumbnail_width, height = decoded[i].thumbnail_height;
      if (width > 0 && height > 0) {
        const int first = int(first_thumbnail_byte[i]);
        local_map.thumbnail = thumbnails.colRange(first, first + width * height).reshape(1, height);
        std::memcpy(local_map.thumbnail.data, decoded[i].thumbnail, std::size_t(width) * height);
      }
    }
  });
  return local_maps;
}

void check_increasing(const std::vector<double>& distances, const std::filesystem::path& file,
                      const char* what) {
  for (std::size_t i = 1; i < distances.size(); ++i)
    if (distances[i] < distances[i - 1])
      throw Error(file.string() + ": record " + std::to_string(i) + ": field distance: " +
                  std::to_string(distances[i]) + " m is before the previous " + what);
}

template <class Record>
std::vector<double> distances_of(const std::vector<Record>& records) {
  std::vector<double> distances(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) distances[i] = records[i].distance;
  return distances;
}

std::vector<ProfileEntry> read_profile(const std::filesystem::path& directory,
                                       const detail::ManifestContents& contents) {
  const std::filesystem::path file = directory / detail::kProfileFile;
  std::vector<ProfileEntry> profile = read_records<ProfileEntry>(
      CommittedBytes(file, contents.profile, detail::kProfileFile), file, contents.profile,
      detail::kProfileFile, detail::kProfileMagic,
      [](detail::ByteReader& reader) { return detail::decode_profile_entry(reader); });
  check_increasing(distances_of(profile), file, "entry");
  return profile;
}

// The record spans and distances of local_maps.bin as its index gives them (format 3). The index
// records must follow one another from the file header to the committed end of local_maps.bin,
// as a scan of its frames would find them, so an index that cannot describe the committed file
// is refused here. A 10 km route has 50,000 entries: the file is read in chunks into one small
// buffer and nothing is allocated per entry unless one is bad.
std::vector<RecordSpan> read_index(const std::filesystem::path& directory,
                                   const detail::ManifestContents& contents,
                                   std::vector<double>& distances) {
  const std::filesystem::path file = directory / detail::kIndexFile;
  const std::string name = file.string();
  const detail::CommittedFile& committed = *contents.index;
  const detail::CommittedFile& local_maps = contents.local_maps;
  constexpr std::size_t kRecordBytes = detail::kRecordHeaderBytes + detail::kIndexEntryBytes;
  const int fd = open_committed(file, committed, detail::kIndexFile);
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  unsigned char header[detail::kFileHeaderBytes] = {};
  if (::pread(fd, header, sizeof header, 0) != ssize_t(sizeof header))
    throw Error(name + ": cannot read its header");
  check_file_header(header, committed.bytes, file, detail::kIndexMagic);
  if (committed.records != local_maps.records)
    throw Error(name + ": manifest.json /files/" + detail::kIndexFile + "/records commits " +
                std::to_string(committed.records) + " entries, /files/" + detail::kLocalMapsFile +
                "/records " + std::to_string(local_maps.records) + " local maps; expected one " +
                "entry per local map");
  if (committed.bytes != detail::kFileHeaderBytes + kRecordBytes * committed.records)
    throw Error(name + ": manifest.json /files/" + detail::kIndexFile + " commits " +
                std::to_string(committed.records) + " entries in " +
                std::to_string(committed.bytes) + " bytes; each entry takes " +
                std::to_string(kRecordBytes));

  std::vector<RecordSpan> spans(committed.records);
  distances.resize(committed.records);
  std::vector<unsigned char> chunk(kRecordBytes * 2048);
  std::uint64_t offset = detail::kFileHeaderBytes;  // where the next local map record starts
  for (std::size_t first = 0; first < spans.size();) {
    const std::size_t count = std::min(spans.size() - first, chunk.size() / kRecordBytes);
    const std::size_t at = detail::kFileHeaderBytes + first * kRecordBytes;
    std::size_t done = 0;
    while (done < count * kRecordBytes) {
      const ssize_t got = ::pread(fd, chunk.data() + done, count * kRecordBytes - done,
                                  off_t(at + done));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) throw Error(name + ": cannot read byte " + std::to_string(at + done));
      done += std::size_t(got);
    }
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t i = first + k;
      const unsigned char* record = chunk.data() + k * kRecordBytes;
      const auto fail = [&](const std::string& problem) {
        throw Error(name + ": record " + std::to_string(i) + " (byte " +
                    std::to_string(at + k * kRecordBytes) + "): field " + problem);
      };
      std::uint32_t size = 0, crc = 0;
      std::memcpy(&size, record, 4);
      std::memcpy(&crc, record + 4, 4);
      if (size != detail::kIndexEntryBytes)
        fail("payload_size: " + std::to_string(size) + ", expected " +
             std::to_string(detail::kIndexEntryBytes));
      const unsigned char* payload = record + detail::kRecordHeaderBytes;
      const std::uint32_t actual = detail::crc32c(payload, detail::kIndexEntryBytes);
      if (actual != crc)
        fail("crc32c: stored " + hex32(crc) + ", computed " + hex32(actual) +
             "; the record is corrupt");
      const detail::IndexEntry entry = detail::decode_index_entry(payload);
      if (entry.offset != offset)
        fail("offset: " + std::to_string(entry.offset) + ", but the previous local map ends at " +
             "byte " + std::to_string(offset) + "; the index is corrupt");
      if (local_maps.bytes - offset < detail::kRecordHeaderBytes + std::uint64_t(entry.size))
        fail("payload_size: " + std::to_string(entry.size) + " bytes at byte " +
             std::to_string(offset) + " run past the committed end of " + detail::kLocalMapsFile +
             " (" + std::to_string(local_maps.bytes) + " bytes)");
      spans[i] = {std::size_t(offset) + detail::kRecordHeaderBytes, entry.size, entry.crc,
                  entry.distance};
      distances[i] = entry.distance;
      offset = spans[i].offset + spans[i].size;
    }
    first += count;
  }
  if (offset != local_maps.bytes)
    throw Error(name + ": its entries end at byte " + std::to_string(offset) + " of " +
                detail::kLocalMapsFile + ", but manifest.json /files/" + detail::kLocalMapsFile +
                "/bytes commits " + std::to_string(local_maps.bytes) + "; the index is corrupt");
  return spans;
}

// What Map::load checks of a format-3 map beyond the scan: that the index says what the scan of
// the records found, so that a repeat, which trusts the index, sees the same map.
void check_index(const std::filesystem::path& directory, const detail::ManifestContents& contents,
                 const std::vector<RecordSpan>& scanned, const std::vector<double>& distances) {
  std::vector<double> indexed_distances;
  const std::vector<RecordSpan> indexed = read_index(directory, contents, indexed_distances);
  for (std::size_t i = 0; i < indexed.size(); ++i) {
    const auto disagree = [&](const char* field, const std::string& index_has,
                              const std::string& file_has) {
      throw Error((directory / detail::kIndexFile).string() + ": record " + std::to_string(i) +
                  ": field " + field + ": the index gives " + index_has + ", " +
                  detail::kLocalMapsFile + " has " + file_has + "; the index is corrupt");
    };
    if (indexed[i].size != scanned[i].size)
      disagree("payload_size", std::to_string(indexed[i].size), std::to_string(scanned[i].size));
    if (indexed[i].crc != scanned[i].crc)
      disagree("crc32c", hex32(indexed[i].crc), hex32(scanned[i].crc));
    if (std::memcmp(&indexed_distances[i], &distances[i], sizeof(double)) != 0)
      disagree("distance", std::to_string(indexed_distances[i]), std::to_string(distances[i]));
  }
}

// A local map that owns its descriptors and thumbnail, for the lazy path.
LocalMap own_local_map(detail::DecodedLocalMap& decoded) {
  LocalMap local_map = std::move(decoded.local_map);
  const DescriptorInfo& info = local_map.features.info;
  cv::Mat& own = local_map.features.descriptors;
  own.create(int(local_map.features.keypoints.size()), info.length, info.type);
  if (!own.empty()) std::memcpy(own.data, decoded.descriptors, own.total() * own.elemSize());
  if (decoded.thumbnail_width > 0 && decoded.thumbnail_height > 0) {
    local_map.thumbnail.create(decoded.thumbnail_height, decoded.thumbnail_width, CV_8UC1);
    std::memcpy(local_map.thumbnail.data, decoded.thumbnail, local_map.thumbnail.total());
  }
  return local_map;
}

std::string describe(const std::string& name, const DescriptorInfo& info) {
  return "\"" + name + "\" (" + descriptor_type_name(info.type) + " x " +
         std::to_string(info.length) + ", " + norm_name(info.norm) + ")";
}

// What each record says of its local map's features, kept beside them.
std::map<std::uint32_t, LearnedState> states_of(
    const std::map<std::uint32_t, LearnedLocalMap>& records) {
  std::map<std::uint32_t, LearnedState> states;
  for (const auto& [index, record] : records)
    states.emplace(index, static_cast<const LearnedState&>(record));
  return states;
}

}  // namespace

Map Map::load(const std::filesystem::path& directory) {
  const detail::ManifestContents contents = detail::read_manifest(directory);
  Map map;
  map.directory_ = directory;
  map.manifest_ = contents.manifest;
  map.profile_ = read_profile(directory, contents);
  const std::filesystem::path local_maps_file = directory / detail::kLocalMapsFile;
  const DescriptorInfo descriptor = map.manifest_.descriptor_info;
  const CommittedBytes local_map_bytes(local_maps_file, contents.local_maps,
                                       detail::kLocalMapsFile);
  std::vector<detail::DecodedLocalMap> decoded = read_records<detail::DecodedLocalMap>(
      local_map_bytes, local_maps_file, contents.local_maps, detail::kLocalMapsFile,
      detail::kLocalMapsMagic,
      [&](detail::ByteReader& reader) { return detail::decode_local_map(reader, descriptor); });
  map.local_maps_ = assemble_local_maps(decoded, descriptor, local_maps_file);
  const auto learned = detail::read_learned(directory, contents);
  for (const auto& [index, record] : learned) detail::apply_learned(map.local_maps_[index], record);
  map.learned_ = states_of(learned);
  map.learned_records_ = contents.learned ? contents.learned->records : 0;
  map.distances_ = distances_of(map.local_maps_);
  check_increasing(map.distances_, local_maps_file, "local map");
  if (contents.index)
    check_index(directory, contents,
                frame_records(local_map_bytes, local_maps_file, contents.local_maps,
                              detail::kLocalMapsFile, detail::kLocalMapsMagic),
                map.distances_);
  return map;
}

// The local maps of an opened map: the record index, the cache and the prefetch thread.
struct Map::Lazy {
  std::filesystem::path file;
  int fd = -1;
  DescriptorInfo descriptor;
  std::vector<RecordSpan> spans;
  std::map<std::uint32_t, LearnedLocalMap> learned;  // replace the features they name
  LazyOptions options;

  std::mutex mutex;
  std::condition_variable wake;
  std::map<std::size_t, std::shared_ptr<const LocalMap>> cache;
  std::size_t centre = 0;  // the local map the robot was last at
  std::optional<std::size_t> wanted;  // the first local map the thread is to read from
  bool stopping = false;
  std::thread thread;

  ~Lazy() {
    if (thread.joinable()) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        stopping = true;
      }
      wake.notify_all();
      thread.join();
    }
    if (fd >= 0) ::close(fd);
  }

  // Reads the record with its header, which must say what the index (or the scan) said: a map
  // opened from its index has not looked at the record before.
  std::shared_ptr<const LocalMap> read(std::size_t index) const {
    const RecordSpan& span = spans[index];
    const std::size_t start = span.offset - detail::kRecordHeaderBytes;
    std::vector<unsigned char> record(detail::kRecordHeaderBytes + span.size);
    std::size_t done = 0;
    while (done < record.size()) {
      const ssize_t got =
          ::pread(fd, record.data() + done, record.size() - done, off_t(start + done));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0)
        throw Error(file.string() + ": record " + std::to_string(index) + ": cannot read: " +
                    (got < 0 ? std::strerror(errno) : "the file has become shorter"));
      done += std::size_t(got);
    }
    const std::string where =
        file.string() + ": record " + std::to_string(index) + " (byte " + std::to_string(start) + ")";
    std::uint32_t size = 0, crc = 0;
    std::memcpy(&size, record.data(), 4);
    std::memcpy(&crc, record.data() + 4, 4);
    if (size != span.size || crc != span.crc)
      throw Error(where + ": field header: payload size " + std::to_string(size) + " and crc32c " +
                  hex32(crc) + ", but " + detail::kIndexFile + " gives " +
                  std::to_string(span.size) + " and " + hex32(span.crc) +
                  "; the record or the index is corrupt");
    detail::DecodedLocalMap decoded = decode_checked(
        record.data() + detail::kRecordHeaderBytes, span, index, file,
        [&](detail::ByteReader& reader) { return detail::decode_local_map(reader, descriptor); });
    if (std::memcmp(&decoded.local_map.distance, &span.distance, sizeof(double)) != 0)
      throw Error(where + ": field distance: " + std::to_string(decoded.local_map.distance) +
                  " m, but " + detail::kIndexFile + " gives " + std::to_string(span.distance) +
                  " m; the index is corrupt");
    LocalMap local_map = own_local_map(decoded);
    if (const auto found = learned.find(std::uint32_t(index)); found != learned.end())
      detail::apply_learned(local_map, found->second);
    return std::make_shared<const LocalMap>(std::move(local_map));
  }

  // Whether `index` lies in the window around the robot; the caller holds the mutex.
  bool in_window(std::size_t index) const {
    return index + options.behind >= centre && index <= centre + options.ahead;
  }

  // Moves the window to `index` and drops what lies outside it; the caller holds the mutex.
  void keep_around(std::size_t index) {
    centre = index;
    for (auto it = cache.begin(); it != cache.end();)
      it = in_window(it->first) ? std::next(it) : cache.erase(it);
  }

  std::shared_ptr<const LocalMap> get(std::size_t index) {
    std::unique_lock<std::mutex> lock(mutex);
    keep_around(index);
    if (auto found = cache.find(index); found != cache.end()) return found->second;
    lock.unlock();
    std::shared_ptr<const LocalMap> local_map = read(index);
    lock.lock();
    cache.emplace(index, local_map);
    return local_map;
  }

  // Reads ahead of the robot. A record it cannot read is left out of the cache, so that the
  // step that needs it reads it again and meets the Error itself.
  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    while (true) {
      wake.wait(lock, [&] { return stopping || wanted; });
      if (stopping) return;
      const std::size_t from = *wanted;
      wanted.reset();
      const std::size_t to = std::min(spans.size(), from + options.ahead + 1);
      for (std::size_t index = from; index < to && !stopping && !wanted; ++index) {
        if (cache.count(index) || !in_window(index)) continue;
        lock.unlock();
        std::shared_ptr<const LocalMap> local_map;
        try {
          local_map = read(index);
        } catch (const Error&) {
        }
        lock.lock();
        // The robot may have moved on while it was read.
        if (local_map && in_window(index)) cache.emplace(index, std::move(local_map));
      }
    }
  }
};

namespace {

// Reads exactly `size` bytes at `offset` of a data file open for reading.
void read_exactly(int fd, const std::filesystem::path& file, void* out, std::size_t size,
                  std::size_t offset) {
  if (::pread(fd, out, size, off_t(offset)) != ssize_t(size))
    throw Error(file.string() + ": cannot read " + std::to_string(size) + " bytes at byte " +
                std::to_string(offset));
}

void check_file_header(int fd, const std::filesystem::path& file, std::size_t committed_bytes) {
  unsigned char header[detail::kFileHeaderBytes] = {};
  if (committed_bytes >= detail::kFileHeaderBytes)
    read_exactly(fd, file, header, sizeof header, 0);
  check_file_header(header, committed_bytes, file, detail::kLocalMapsMagic);
}

// Versions 1 and 2 have no index: each record's header and the distance that starts its payload
// are read from local_maps.bin, one read per record.
std::vector<RecordSpan> scan_frames(int fd, const std::filesystem::path& file,
                                    const detail::CommittedFile& committed,
                                    std::vector<double>& distances) {
  const std::size_t total = static_cast<std::size_t>(committed.bytes);
  distances.resize(committed.records);
  std::vector<RecordSpan> spans = frame_records(
      total, file, committed, detail::kLocalMapsFile,
      [&](std::size_t index, std::size_t offset, unsigned char* header) {
        unsigned char start[detail::kRecordHeaderBytes + sizeof(double)] = {};
        const std::size_t size = std::min(sizeof start, total - offset);
        read_exactly(fd, file, start, size, offset);
        std::memcpy(header, start, detail::kRecordHeaderBytes);
        std::uint32_t payload = 0;
        std::memcpy(&payload, start, 4);
        if (payload < sizeof(double) || size < sizeof start)
          throw Error(file.string() + ": record " + std::to_string(index) + " (byte " +
                      std::to_string(offset) + "): field distance: the record ends before it");
        std::memcpy(&distances[index], start + detail::kRecordHeaderBytes, sizeof(double));
      });
  for (std::size_t i = 0; i < spans.size(); ++i) spans[i].distance = distances[i];
  return spans;
}

}  // namespace

Map Map::open(const std::filesystem::path& directory, LazyOptions options) {
  const detail::ManifestContents contents = detail::read_manifest(directory);
  Map map;
  map.directory_ = directory;
  map.manifest_ = contents.manifest;
  map.profile_ = read_profile(directory, contents);

  auto lazy = std::make_shared<Lazy>();
  lazy->file = directory / detail::kLocalMapsFile;
  lazy->descriptor = map.manifest_.descriptor_info;
  lazy->options = options;
  lazy->fd = open_committed(lazy->file, contents.local_maps, detail::kLocalMapsFile);
  check_file_header(lazy->fd, lazy->file, std::size_t(contents.local_maps.bytes));
  if (contents.index) {
    lazy->spans = read_index(directory, contents, map.distances_);
  } else {
    lazy->spans = scan_frames(lazy->fd, lazy->file, contents.local_maps, map.distances_);
  }
  check_increasing(map.distances_, lazy->file, "local map");
  // A repeat starts at the beginning of the path: the first local maps are read while it waits
  // for its sensors.
  if (!lazy->spans.empty()) lazy->wanted = 0;
  lazy->learned = detail::read_learned(directory, contents);
  map.learned_ = states_of(lazy->learned);
  map.learned_records_ = contents.learned ? contents.learned->records : 0;
  lazy->thread = std::thread([raw = lazy.get()] { raw->run(); });
  map.lazy_ = std::move(lazy);
  return map;
}

const std::vector<LocalMap>& Map::local_maps() const {
  if (lazy_)
    throw Error(directory_.string() + ": the map was opened to read its local maps on demand; "
                "use local_map(index)");
  return local_maps_;
}

std::shared_ptr<const LocalMap> Map::local_map(std::size_t index) const {
  if (index >= distances_.size())
    throw Error(directory_.string() + ": local map " + std::to_string(index) + " asked for; the map has " +
                std::to_string(distances_.size()));
  if (lazy_) return lazy_->get(index);
  // A view that owns nothing: the loaded map holds its local maps for as long as it lives.
  return std::shared_ptr<const LocalMap>(std::shared_ptr<const LocalMap>(), &local_maps_[index]);
}

void Map::prefetch(double distance) const {
  if (!lazy_ || distances_.empty()) return;
  {
    std::lock_guard<std::mutex> lock(lazy_->mutex);
    const std::size_t nearest = nearest_local_map(distance);
    lazy_->keep_around(nearest);  // the robot is there now: what lies behind it is not needed
    lazy_->wanted = nearest;
  }
  lazy_->wake.notify_one();
}

bool Map::in_memory(std::size_t index) const {
  if (!lazy_) return index < local_maps_.size();
  std::lock_guard<std::mutex> lock(lazy_->mutex);
  return lazy_->cache.count(index) != 0;
}

const ProfileEntry& Map::profile_at(double distance) const {
  if (profile_.empty()) throw Error(directory_.string() + ": the map has no path profile");
  auto after = std::upper_bound(profile_.begin(), profile_.end(), distance,
                                [](double d, const ProfileEntry& e) { return d < e.distance; });
  return after == profile_.begin() ? profile_.front() : *std::prev(after);
}

double Map::turn_between(double from, double to) const {
  double turn = 0.0;
  for (std::size_t i = 0; i < profile_.size(); ++i) {
    const double begin = std::max(from, i == 0 ? from : profile_[i].distance);
    const double end = std::min(to, i + 1 < profile_.size() ? profile_[i + 1].distance : to);
    if (end > begin && profile_[i].linear > 0.0)
      turn += (end - begin) * profile_[i].angular / profile_[i].linear;
  }
  return turn;
}

const LearnedState* Map::learned(std::size_t index) const {
  const auto found = learned_.find(std::uint32_t(index));
  return found == learned_.end() || found->first != index ? nullptr : &found->second;
}

double Map::repeat_length() const {
  if (profile_.empty()) return length();
  const ProfileEntry& last = profile_.back();
  if (last.linear == 0.0 && last.angular == 0.0 && last.distance > 0.0)
    return std::min(length(), last.distance);
  return length();
}

std::size_t Map::nearest_local_map(double distance) const {
  if (distances_.empty()) throw Error(directory_.string() + ": the map has no local maps");
  auto next = std::lower_bound(distances_.begin(), distances_.end(), distance);
  if (next == distances_.end()) return distances_.size() - 1;
  if (next == distances_.begin()) return 0;
  auto previous = std::prev(next);
  const bool previous_closer = distance - *previous <= *next - distance;
  return static_cast<std::size_t>((previous_closer ? previous : next) - distances_.begin());
}

void Map::check_compatible(const FeaturePipeline& pipeline) const {
  const std::string map_descriptor = manifest_.descriptor.value("name", std::string());
  const DescriptorInfo wanted = manifest_.descriptor_info;
  const DescriptorInfo have = pipeline.descriptor_info();
  if (map_descriptor == pipeline.descriptor_name() && wanted.type == have.type &&
      wanted.length == have.length && wanted.norm == have.norm)
    return;
  throw Error(directory_.string() + ": the map was taught with frontend \"" + manifest_.frontend +
              "\", descriptor " + describe(map_descriptor, wanted) +
              ", but the configured frontend \"" + pipeline.name() + "\" computes " +
              describe(pipeline.descriptor_name(), have) +
              "; repeat with the frontend the map was taught with");
}

namespace {

// One plugin of the frontend: `taught` from the manifest, `current` from the repeat's config.
void check_same_plugin(const std::filesystem::path& directory, const char* role,
                       const nlohmann::json& taught, const nlohmann::json& current,
                       int format_version) {
  const std::string where = directory.string() + ": manifest.json /frontend/" + role;
  const std::string name = taught.value("name", std::string());
  if (name != current.value("name", std::string()))
    throw Error(where + "/name: the map was taught with \"" + name + "\", the config names \"" +
                current.value("name", std::string()) + "\"");
  const nlohmann::json taught_params = taught.value("params", nlohmann::json::object());
  const nlohmann::json current_params = current.value("params", nlohmann::json::object());
  std::vector<std::string> tunable = current.value("tunable", std::vector<std::string>());
  if (format_version >= 2) {
    const std::string version = taught.value("version", std::string());
    if (version != current.value("version", std::string()))
      throw Error(where + "/version: the map was taught with " + name + " " + version +
                  ", this is " + name + " " + current.value("version", std::string()) +
                  ", whose descriptors differ; teach the map again");
    for (const auto& item : taught.value("tunable", nlohmann::json::array()))
      if (item.is_string()) tunable.push_back(item.get<std::string>());
  }
  const auto is_tunable = [&](const std::string& key) {
    return std::find(tunable.begin(), tunable.end(), key) != tunable.end();
  };
  // Version 1 recorded only what the user wrote; the rest were the defaults of its time, which
  // the current defaults stand in for.
  const nlohmann::json& keys = format_version >= 2 ? current_params : taught_params;
  for (const auto& [key, value] : keys.items()) {
    if (is_tunable(key)) continue;
    const nlohmann::json& then = taught_params.contains(key) ? taught_params[key] : value;
    const nlohmann::json& now = current_params.contains(key) ? current_params[key] : value;
    if (then != now)
      throw Error(where + "/params/" + key + ": the map was taught with " + then.dump() +
                  ", the config gives " + now.dump() +
                  "; the descriptors would not match (set it back or teach again)");
  }
}

}  // namespace

void Map::check_same_frontend(const MapManifest& current) const {
  check_same_plugin(directory_, "detector", manifest_.detector, current.detector,
                    manifest_.format_version);
  check_same_plugin(directory_, "descriptor", manifest_.descriptor, current.descriptor,
                    manifest_.format_version);
}

MapSummary summarise(const std::filesystem::path& directory) {
  const Map map = Map::load(directory);
  MapSummary summary;
  summary.manifest = map.manifest();
  summary.local_maps = map.local_maps().size();
  summary.profile_entries = map.profile().size();
  std::size_t total = 0;
  summary.min_features = map.local_maps().empty() ? 0 : SIZE_MAX;
  for (const LocalMap& local_map : map.local_maps()) {
    const std::size_t n = local_map.features.keypoints.size();
    summary.min_features = std::min(summary.min_features, n);
    summary.max_features = std::max(summary.max_features, n);
    total += n;
  }
  if (!map.local_maps().empty()) summary.mean_features = double(total) / map.local_maps().size();
  summary.learned_records = map.learned_record_count();
  for (std::size_t index = 0; index < map.local_map_count(); ++index) {
    const LearnedState* learned = map.learned(index);
    if (!learned) continue;
    ++summary.learned_local_maps;
    summary.learned_generations = std::max<std::size_t>(summary.learned_generations, learned->generation);
    for (const FeatureOrigin origin : learned->origins)
      summary.learned_features += origin == FeatureOrigin::Learned ? 1 : 0;
  }
  for (const auto& entry : std::filesystem::directory_iterator(directory))
    if (entry.is_regular_file()) summary.bytes_on_disk += entry.file_size();
  return summary;
}

}  // namespace bearnav
