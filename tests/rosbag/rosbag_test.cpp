#include "bearnav/rosbag.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <random>

#include "bearnav/error.hpp"
#include "test_support.hpp"

#ifdef BEARNAV_HAVE_BZIP2
#include <bzlib.h>
#endif
#ifdef BEARNAV_HAVE_LZ4
#include <lz4frame.h>
#endif

namespace bearnav::rosbag {
namespace {

using Bytes = std::vector<std::uint8_t>;

void put32(Bytes& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(std::uint8_t(v >> (8 * i)));
}
std::string le32(std::uint32_t v) {
  Bytes b;
  put32(b, v);
  return std::string(b.begin(), b.end());
}
std::string le64(std::uint64_t v) { return le32(std::uint32_t(v)) + le32(std::uint32_t(v >> 32)); }

// A writer of the bag 2.0 format from its specification (wiki.ros.org/Bags/Format/2.0), written
// independently of the reader: record = header length, fields "name=value", data length, data.
Bytes fields(const std::vector<std::pair<std::string, std::string>>& list) {
  Bytes out;
  for (const auto& [name, value] : list) {
    put32(out, std::uint32_t(name.size() + 1 + value.size()));
    out.insert(out.end(), name.begin(), name.end());
    out.push_back('=');
    out.insert(out.end(), value.begin(), value.end());
  }
  return out;
}
void record(Bytes& out, const std::vector<std::pair<std::string, std::string>>& header,
            const Bytes& data) {
  const Bytes h = fields(header);
  put32(out, std::uint32_t(h.size()));
  out.insert(out.end(), h.begin(), h.end());
  put32(out, std::uint32_t(data.size()));
  out.insert(out.end(), data.begin(), data.end());
}

const std::string kDefinition = "geometry_msgs/Twist twist\nfloat32 distance\n";

Bytes connection_record(std::uint32_t id, const std::string& topic) {
  Bytes out;
  record(out, {{"op", std::string(1, '\x07')}, {"conn", le32(id)}, {"topic", topic}},
         fields({{"topic", topic},
                 {"type", "bearnav2/DistancedTwist"},
                 {"md5sum", "9e3a5f17f88877369ee9b7618e275909"},
                 {"message_definition", kDefinition}}));
  return out;
}

Bytes twist_message(double linear, double angular, float distance) {
  Bytes out(52);
  const double values[6] = {linear, 0, 0, 0, 0, angular};
  std::memcpy(out.data(), values, 48);  // this test runs on little-endian machines only
  std::memcpy(out.data() + 48, &distance, 4);
  return out;
}

Bytes compress(const Bytes& raw, const std::string& how) {
#ifdef BEARNAV_HAVE_BZIP2
  if (how == "bz2") {
    Bytes out(raw.size() * 2 + 600);
    unsigned int size = unsigned(out.size());
    EXPECT_EQ(BZ2_bzBuffToBuffCompress(reinterpret_cast<char*>(out.data()), &size,
                                       const_cast<char*>(reinterpret_cast<const char*>(raw.data())),
                                       unsigned(raw.size()), 9, 0, 0),
              BZ_OK);
    out.resize(size);
    return out;
  }
#endif
#ifdef BEARNAV_HAVE_LZ4
  if (how == "lz4") {
    Bytes out(LZ4F_compressFrameBound(raw.size(), nullptr));
    const std::size_t size =
        LZ4F_compressFrame(out.data(), out.size(), raw.data(), raw.size(), nullptr);
    EXPECT_FALSE(LZ4F_isError(size));
    out.resize(size);
    return out;
  }
#endif
  return raw;  // "none", or a name the reader must refuse
}

// A bag of `count` messages on one connection in one chunk, with the index rosbag appends.
Bytes make_bag(const std::string& compression, int count) {
  Bytes chunk = connection_record(3, "recorded_actions");
  for (int i = 0; i < count; ++i) {
    Bytes message;
    record(message, {{"op", std::string(1, '\x02')}, {"conn", le32(3)},
                     {"time", le32(1000 + i) + le32(500000000)}},
           twist_message(0.5, 0.01 * i, 0.25f * i));
    chunk.insert(chunk.end(), message.begin(), message.end());
  }
  Bytes bag(std::begin("#ROSBAG V2.0\n"), std::end("#ROSBAG V2.0\n") - 1);
  Bytes header;
  record(header, {{"op", std::string(1, '\x03')}, {"index_pos", le64(0)},
                  {"conn_count", le32(1)}, {"chunk_count", le32(1)}},
         Bytes(4096 - 69, ' '));
  bag.insert(bag.end(), header.begin(), header.end());
  record(bag, {{"op", std::string(1, '\x05')}, {"compression", compression},
               {"size", le32(std::uint32_t(chunk.size()))}},
         compress(chunk, compression));
  Bytes index;
  for (int i = 0; i < count; ++i) {
    put32(index, 1000 + i);
    put32(index, 500000000);
    put32(index, 0);
  }
  record(bag, {{"op", std::string(1, '\x04')}, {"ver", le32(1)}, {"conn", le32(3)},
               {"count", le32(count)}},
         index);
  const Bytes trailer = connection_record(3, "recorded_actions");
  bag.insert(bag.end(), trailer.begin(), trailer.end());
  return bag;
}

TEST(RosBag, ReadsEveryCompressionThisBuildSupports) {
  for (const std::string& compression : supported_compressions()) {
    SCOPED_TRACE(compression);
    const Bytes bytes = make_bag(compression, 20);
    const Bag bag = parse_bag(bytes.data(), bytes.size(), "test.bag");
    ASSERT_EQ(bag.connections.size(), 1u);
    EXPECT_EQ(bag.connections[0].topic, "recorded_actions");
    EXPECT_EQ(bag.connections[0].type, "bearnav2/DistancedTwist");
    EXPECT_EQ(bag.connections[0].message_definition, kDefinition);
    ASSERT_EQ(bag.messages.size(), 20u);
    for (int i = 0; i < 20; ++i) {
      const Message& m = bag.messages[i];
      EXPECT_EQ(m.connection, 3u);
      EXPECT_DOUBLE_EQ(m.time, 1000 + i + 0.5);
      MessageReader in(m.data, "message");
      EXPECT_EQ(in.float64(), 0.5);
      for (int skip = 0; skip < 4; ++skip) in.float64();
      EXPECT_DOUBLE_EQ(in.float64(), 0.01 * i);
      EXPECT_EQ(in.float32(), 0.25f * i);
      EXPECT_EQ(in.remaining(), 0u);
      EXPECT_THROW(in.uint32(), Error);
    }
  }
}

TEST(RosBag, ReadsFromAFile) {
  test::TempDir dir;
  const Bytes bytes = make_bag("none", 3);
  std::ofstream(dir.path() / "small.bag", std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  EXPECT_EQ(read_bag(dir.path() / "small.bag").messages.size(), 3u);
  EXPECT_THROW(read_bag(dir.path() / "absent.bag"), Error);
}

std::string error_of(const Bytes& bytes) {
  try {
    parse_bag(bytes.data(), bytes.size(), "x.bag");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RosBag, OneLineErrorsNameTheProblem) {
  const Bytes good = make_bag("none", 5);
  EXPECT_NE(error_of(Bytes(good.begin(), good.begin() + 20)).find("x.bag: byte 13"),
            std::string::npos);
  EXPECT_NE(error_of(Bytes(good.begin(), good.end() - 10)).find("truncated"), std::string::npos);
  const std::string old = "#ROSBAG V1.2\n";
  EXPECT_NE(error_of(Bytes(old.begin(), old.end())).find("rosbag fix"), std::string::npos);
  EXPECT_NE(error_of(make_bag("zstd", 2)).find("chunk compression 'zstd' is not supported"),
            std::string::npos);
  for (const Bytes& bad : {Bytes(good.begin(), good.end() - 10), make_bag("zstd", 2)})
    EXPECT_EQ(error_of(bad).find('\n'), std::string::npos);
}

void expect_parse_or_error(const Bytes& bytes) {
  try {
    parse_bag(bytes.data(), bytes.size(), "fuzz.bag");
  } catch (const Error&) {
  }
}

// The fuzz entry point on corrupted bags: every input parses or throws Error, never crashes
// (run under ASan/UBSan to check memory safety as well).
TEST(RosBag, CorruptedBagsParseOrThrowError) {
  std::mt19937 random(11);
  const Bytes good = make_bag("none", 8);
  for (int trial = 0; trial < 3000; ++trial) {
    Bytes bad = good;
    const int flips = 1 + int(random() % 4);
    for (int f = 0; f < flips; ++f) bad[random() % bad.size()] ^= std::uint8_t(1u << (random() % 8));
    if (trial % 3 == 0) bad.resize(random() % bad.size());
    expect_parse_or_error(bad);
  }
  // Compressed payloads corrupted (not their stated size, which would only make the reader
  // allocate up to its limit before failing).
  for (const std::string& compression : supported_compressions()) {
    if (compression == "none") continue;
    const Bytes bag = make_bag(compression, 8);
    // magic, bag header record (69 + padding), chunk header: op (8), compression (16 + name),
    // size (13), then the chunk's data length
    const std::size_t payload = 13 + 4 + 4096 + 4 + 37 + compression.size() + 4;
    for (int trial = 0; trial < 500; ++trial) {
      Bytes bad = bag;
      bad[payload + random() % 64] ^= std::uint8_t(1u << (random() % 8));
      expect_parse_or_error(bad);
    }
  }
}

}  // namespace
}  // namespace bearnav::rosbag
