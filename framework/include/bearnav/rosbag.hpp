#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "bearnav/export.hpp"

namespace bearnav::rosbag {

// A ROS 1 bag (format 2.0) read without ROS: connection and message records, from chunks stored
// uncompressed, bz2 or lz4 (where this build has the library). Records are read in file order and
// the index at the end is not used, so a bag that was never indexed (`rosbag reindex`) reads too.
struct Connection {
  std::uint32_t id = 0;
  std::string topic;
  std::string type;  // "geometry_msgs/Twist"
  std::string md5sum;
  std::string message_definition;
};

struct Message {
  std::uint32_t connection = 0;
  double time = 0.0;  // seconds since the epoch, when the recorder received it
  std::vector<std::uint8_t> data;  // the ROS 1 serialisation: little-endian, no padding
};

struct Bag {
  std::vector<Connection> connections;  // each id once
  std::vector<Message> messages;        // in the order recorded (stable by time)

  // nullptr when the bag has no connection with this id.
  const Connection* connection(std::uint32_t id) const;
};

// Throws Error naming the file, the byte offset and the problem.
BEARNAV_API Bag read_bag(const std::filesystem::path& file);
// The same over bytes in memory; `origin` names them in errors. Any input either parses or
// throws Error (the fuzz entry point).
BEARNAV_API Bag parse_bag(const std::uint8_t* data, std::size_t size, const std::string& origin);
// The chunk compressions this build reads: "none", and "bz2", "lz4" where found at build time.
BEARNAV_API std::vector<std::string> supported_compressions();

// Reads ROS 1 serialised fields in order; a read past the end throws Error naming `what`.
class BEARNAV_API MessageReader {
 public:
  MessageReader(const std::vector<std::uint8_t>& data, std::string what);
  double float64();
  float float32();
  std::uint32_t uint32();
  std::size_t remaining() const { return data_.size() - offset_; }

 private:
  const std::uint8_t* take(std::size_t bytes);
  const std::vector<std::uint8_t>& data_;
  std::string what_;
  std::size_t offset_ = 0;
};

}  // namespace bearnav::rosbag
