#include "bearnav/rosbag.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"

#ifdef BEARNAV_HAVE_BZIP2
#include <bzlib.h>
#endif
#ifdef BEARNAV_HAVE_LZ4
#include <lz4frame.h>
#endif

namespace bearnav::rosbag {
namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::size_t kMagicSize = sizeof(kMagic) - 1;
// A chunk claiming more is refused before anything is allocated: rosbag's own chunks are 768 KiB
// by default, and a corrupt size field must not exhaust memory.
constexpr std::uint32_t kMaxChunkSize = 1u << 30;

enum Op : std::uint8_t {
  kMessageData = 0x02,
  kBagHeader = 0x03,
  kIndexData = 0x04,
  kChunk = 0x05,
  kChunkInfo = 0x06,
  kConnection = 0x07,
};

std::uint32_t le32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

// The field=value pairs of a record header (or of a connection record's data).
class Fields {
 public:
  Fields(const std::uint8_t* data, std::size_t size, const std::string& where) : where_(where) {
    std::size_t offset = 0;
    while (offset < size) {
      if (size - offset < 4) throw Error(where_ + ": header field length cut off");
      const std::uint32_t length = le32(data + offset);
      offset += 4;
      if (length > size - offset)
        throw Error(where_ + ": header field of " + std::to_string(length) +
                    " bytes runs past the header's end");
      const char* field = reinterpret_cast<const char*>(data + offset);
      const char* equals = static_cast<const char*>(std::memchr(field, '=', length));
      if (!equals) throw Error(where_ + ": header field without '='");
      const std::size_t name_length = std::size_t(equals - field);
      fields_[std::string(field, name_length)] =
          std::string(equals + 1, length - name_length - 1);
      offset += length;
    }
  }

  const std::string& text(const std::string& name) const {
    const auto found = fields_.find(name);
    if (found == fields_.end()) throw Error(where_ + ": header field '" + name + "' missing");
    return found->second;
  }
  std::string text_or(const std::string& name, const std::string& fallback) const {
    const auto found = fields_.find(name);
    return found == fields_.end() ? fallback : found->second;
  }
  std::uint8_t u8(const std::string& name) const { return fixed<1>(name)[0]; }
  std::uint32_t u32(const std::string& name) const { return le32(fixed<4>(name)); }
  // ROS 1 time: uint32 seconds, uint32 nanoseconds.
  double time(const std::string& name) const {
    const std::uint8_t* p = fixed<8>(name);
    return le32(p) + le32(p + 4) * 1e-9;
  }

 private:
  template <std::size_t N>
  const std::uint8_t* fixed(const std::string& name) const {
    const std::string& value = text(name);
    if (value.size() != N)
      throw Error(where_ + ": header field '" + name + "' has " + std::to_string(value.size()) +
                  " bytes, expected " + std::to_string(N));
    return reinterpret_cast<const std::uint8_t*>(value.data());
  }
  std::string where_;
  std::map<std::string, std::string> fields_;
};

struct Record {
  std::size_t offset = 0;  // of the record, for error messages
  std::optional<Fields> header;
  const std::uint8_t* data = nullptr;
  std::uint32_t data_size = 0;
};

// Cuts a buffer into records: header length, header, data length, data.
class RecordStream {
 public:
  RecordStream(const std::uint8_t* data, std::size_t size, std::size_t start, std::string origin)
      : data_(data), size_(size), offset_(start), origin_(std::move(origin)) {}

  bool next(Record& record) {
    if (offset_ == size_) return false;
    record.offset = offset_;
    const std::string where = origin_ + ": byte " + std::to_string(offset_);
    const std::uint32_t header_size = length(where, "record header");
    record.header.emplace(data_ + offset_, header_size, where);
    offset_ += header_size;
    record.data_size = length(where, "record data");
    record.data = data_ + offset_;
    offset_ += record.data_size;
    return true;
  }
  std::string where(const Record& record) const {
    return origin_ + ": byte " + std::to_string(record.offset);
  }

 private:
  // Reads a length and checks that that many bytes follow it.
  std::uint32_t length(const std::string& where, const char* what) {
    if (size_ - offset_ < 4)
      throw Error(where + ": " + what + " length cut off (the bag is truncated)");
    const std::uint32_t value = le32(data_ + offset_);
    offset_ += 4;
    if (value > size_ - offset_)
      throw Error(where + ": " + what + " of " + std::to_string(value) + " bytes runs past the " +
                  "end (" + std::to_string(size_ - offset_) + " bytes left; the bag is truncated)");
    return value;
  }
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t offset_;
  std::string origin_;
};

std::vector<std::uint8_t> decompress(const Record& chunk, const std::string& where) {
  const std::string& compression = chunk.header->text("compression");
  const std::uint32_t size = chunk.header->u32("size");
  if (size > kMaxChunkSize)
    throw Error(where + ": chunk claims " + std::to_string(size) + " bytes uncompressed, more " +
                "than the " + std::to_string(kMaxChunkSize) + " this reader accepts");
  std::vector<std::uint8_t> out;
  if (compression == "none") {
    if (chunk.data_size != size)
      throw Error(where + ": uncompressed chunk of " + std::to_string(chunk.data_size) +
                  " bytes, its header says " + std::to_string(size));
    return std::vector<std::uint8_t>(chunk.data, chunk.data + chunk.data_size);
  }
  const std::vector<std::string> known = supported_compressions();
  if (std::find(known.begin(), known.end(), compression) == known.end())
    throw Error(where + ": chunk compression '" + compression + "' is not supported by this " +
                "build, which reads " + join(known) +
                (compression == "bz2" || compression == "lz4"
                     ? " (rebuild with lib" + compression + "-dev installed, or run `rosbag " +
                           "decompress` on the bag)"
                     : ""));
  out.resize(size);
#ifdef BEARNAV_HAVE_BZIP2
  if (compression == "bz2") {
    unsigned int produced = size;
    const int status = BZ2_bzBuffToBuffDecompress(
        reinterpret_cast<char*>(out.data()), &produced,
        const_cast<char*>(reinterpret_cast<const char*>(chunk.data)), chunk.data_size, 0, 0);
    if (status != BZ_OK || produced != size)
      throw Error(where + ": bz2 chunk does not decompress to its stated " +
                  std::to_string(size) + " bytes (bzip2 status " + std::to_string(status) + ")");
    return out;
  }
#endif
#ifdef BEARNAV_HAVE_LZ4
  if (compression == "lz4") {
    LZ4F_dctx* context = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&context, LZ4F_VERSION)))
      throw Error(where + ": cannot create an lz4 decompression context");
    std::size_t in_done = 0, out_done = 0, hint = 1;
    while (hint != 0 && in_done < chunk.data_size && out_done <= size) {
      std::size_t in_size = chunk.data_size - in_done, out_size = size - out_done;
      hint = LZ4F_decompress(context, out.data() + out_done, &out_size, chunk.data + in_done,
                             &in_size, nullptr);
      if (LZ4F_isError(hint)) break;
      in_done += in_size;
      out_done += out_size;
      if (in_size == 0 && out_size == 0) break;
    }
    LZ4F_freeDecompressionContext(context);
    if (LZ4F_isError(hint) || hint != 0 || out_done != size)
      throw Error(where + ": lz4 chunk does not decompress to its stated " +
                  std::to_string(size) + " bytes");
    return out;
  }
#endif
  throw Error(where + ": chunk compression '" + compression + "' is not supported");
}

Connection read_connection(const Record& record, const std::string& where) {
  Connection connection;
  connection.id = record.header->u32("conn");
  const Fields info(record.data, record.data_size, where + " (connection header)");
  connection.topic = record.header->text("topic");
  connection.type = info.text("type");
  connection.md5sum = info.text("md5sum");
  connection.message_definition = info.text_or("message_definition", "");
  return connection;
}

class BagBuilder {
 public:
  void connection(Connection connection) {
    const auto known = ids_.find(connection.id);
    if (known == ids_.end()) {
      ids_[connection.id] = bag_.connections.size();
      bag_.connections.push_back(std::move(connection));
    }
  }
  void message(const Record& record, const std::string& where) {
    Message message;
    message.connection = record.header->u32("conn");
    message.time = record.header->time("time");
    if (ids_.find(message.connection) == ids_.end())
      throw Error(where + ": message on connection " + std::to_string(message.connection) +
                  " before that connection's record");
    message.data.assign(record.data, record.data + record.data_size);
    bag_.messages.push_back(std::move(message));
  }
  Bag finish() {
    std::stable_sort(bag_.messages.begin(), bag_.messages.end(),
                     [](const Message& a, const Message& b) { return a.time < b.time; });
    return std::move(bag_);
  }

 private:
  Bag bag_;
  std::map<std::uint32_t, std::size_t> ids_;
};

void read_chunk(const Record& chunk, const std::string& where, BagBuilder& bag) {
  const std::vector<std::uint8_t> content = decompress(chunk, where);
  RecordStream records(content.data(), content.size(), 0, where + " (chunk)");
  Record record;
  while (records.next(record)) {
    const std::string inner = records.where(record);
    const std::uint8_t op = record.header->u8("op");
    if (op == kConnection)
      bag.connection(read_connection(record, inner));
    else if (op == kMessageData)
      bag.message(record, inner);
    else
      throw Error(inner + ": record op " + std::to_string(op) + " inside a chunk; expected a " +
                  "connection (7) or message data (2)");
  }
}

}  // namespace

const Connection* Bag::connection(std::uint32_t id) const {
  for (const Connection& c : connections)
    if (c.id == id) return &c;
  return nullptr;
}

std::vector<std::string> supported_compressions() {
  std::vector<std::string> names{"none"};
#ifdef BEARNAV_HAVE_BZIP2
  names.push_back("bz2");
#endif
#ifdef BEARNAV_HAVE_LZ4
  names.push_back("lz4");
#endif
  return names;
}

Bag parse_bag(const std::uint8_t* data, std::size_t size, const std::string& origin) {
  if (size < kMagicSize || std::memcmp(data, kMagic, kMagicSize) != 0) {
    const bool old = size >= 9 && std::memcmp(data, "#ROSBAG V", 9) == 0;
    throw Error(origin + ": not a ROS 1 bag of format 2.0 (expected the first line '#ROSBAG V2.0'" +
                (old ? "; convert older bags with `rosbag fix`)" : ")"));
  }
  RecordStream records(data, size, kMagicSize, origin);
  BagBuilder bag;
  Record record;
  bool header_seen = false;
  while (records.next(record)) {
    const std::string where = records.where(record);
    const std::uint8_t op = record.header->u8("op");
    switch (op) {
      case kBagHeader:
        header_seen = true;
        break;
      case kChunk:
        read_chunk(record, where, bag);
        break;
      case kConnection:
        bag.connection(read_connection(record, where));
        break;
      case kIndexData:
      case kChunkInfo:
        break;
      default:
        throw Error(where + ": unknown record op " + std::to_string(op) +
                    " (expected 2 to 7 of the ROS bag 2.0 format)");
    }
    if (!header_seen) throw Error(where + ": the first record is not the bag header (op 3)");
  }
  if (!header_seen) throw Error(origin + ": the bag has no records");
  return bag.finish();
}

Bag read_bag(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot open the bag");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(file.string() + ": read error");
  return parse_bag(bytes.data(), bytes.size(), file.string());
}

MessageReader::MessageReader(const std::vector<std::uint8_t>& data, std::string what)
    : data_(data), what_(std::move(what)) {}

const std::uint8_t* MessageReader::take(std::size_t bytes) {
  if (remaining() < bytes)
    throw Error(what_ + ": message of " + std::to_string(data_.size()) +
                " bytes ends before its fields do");
  const std::uint8_t* p = data_.data() + offset_;
  offset_ += bytes;
  return p;
}

std::uint32_t MessageReader::uint32() { return le32(take(4)); }

float MessageReader::float32() {
  const std::uint32_t bits = uint32();
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

double MessageReader::float64() {
  const std::uint8_t* p = take(8);
  const std::uint64_t bits = std::uint64_t(le32(p)) | std::uint64_t(le32(p + 4)) << 32;
  double value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

}  // namespace bearnav::rosbag
