#include "map_records.hpp"

#include "bearnav/config.hpp"
#include "bearnav/file_io.hpp"
#include "bearnav/params.hpp"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "crc32.hpp"

namespace bearnav {

namespace {

const std::vector<std::pair<int, std::string>>& descriptor_types() {
  static const std::vector<std::pair<int, std::string>> types = {
      {CV_8U, "CV_8U"},   {CV_8S, "CV_8S"},   {CV_16U, "CV_16U"}, {CV_16S, "CV_16S"},
      {CV_32S, "CV_32S"}, {CV_32F, "CV_32F"}, {CV_64F, "CV_64F"}};
  return types;
}

const std::vector<std::pair<int, std::string>>& norms() {
  static const std::vector<std::pair<int, std::string>> names = {
      {cv::NORM_HAMMING, "hamming"}, {cv::NORM_HAMMING2, "hamming2"}, {cv::NORM_L1, "l1"},
      {cv::NORM_L2, "l2"},           {cv::NORM_L2SQR, "l2sqr"},       {cv::NORM_INF, "inf"}};
  return names;
}

std::string name_in(const std::vector<std::pair<int, std::string>>& table, int value) {
  for (const auto& [code, name] : table)
    if (code == value) return name;
  return "unknown(" + std::to_string(value) + ")";
}

}  // namespace

std::string descriptor_type_name(int cv_type) { return name_in(descriptor_types(), cv_type); }
std::string norm_name(int cv_norm) { return name_in(norms(), cv_norm); }

namespace detail {
namespace {

// Wider than any camera, and small enough that width x height fits an int.
constexpr int kMaxImageSide = 1 << 15;
constexpr int kMaxDescriptorLength = 1 << 16;

// Reads typed fields of the manifest with Params; a missing or mistyped one names the file and the
// JSON pointer.
class ManifestReader {
 public:
  ManifestReader(const nlohmann::json& root, std::string file)
      : root_(root), file_(std::move(file)) {}

  // Reads the last key of `pointer` from the object its parent pointer names.
  template <class Read>
  auto read(const std::string& pointer, Read&& read_key) const {
    const auto slash = pointer.rfind('/');
    const std::string parent = pointer.substr(0, slash);
    const nlohmann::json::json_pointer at(parent);
    try {
      const Params params(root_.contains(at) ? root_.at(at) : nlohmann::json(), parent);
      return read_key(params, pointer.substr(slash + 1));
    } catch (const ParamError& e) {
      fail(e.pointer(), e.problem());
    }
  }

  double non_negative(const std::string& pointer) const {
    return read(pointer, [](const Params& p, const std::string& key) {
      return p.non_negative_number(key);
    });
  }
  std::uint64_t count(const std::string& pointer) const {
    return read(pointer, [](const Params& p, const std::string& key) { return p.count(key); });
  }
  int integer(const std::string& pointer, int min, int max) const {
    return read(pointer, [&](const Params& p, const std::string& key) {
      return p.integer_in(key, min, max);
    });
  }
  std::string string(const std::string& pointer) const {
    return read(pointer, [](const Params& p, const std::string& key) { return p.string(key); });
  }
  bool boolean(const std::string& pointer) const {
    return read(pointer, [](const Params& p, const std::string& key) { return p.boolean(key); });
  }
  nlohmann::json object(const std::string& pointer) const {
    return read(pointer, [](const Params& p, const std::string& key) {
      return nlohmann::json(p.object(key));
    });
  }
  int code(const std::string& pointer, const std::vector<std::pair<int, std::string>>& table) const {
    std::vector<std::string> choices;
    for (const auto& entry : table) choices.push_back(entry.second);
    const std::string name = read(pointer, [&](const Params& p, const std::string& key) {
      return p.one_of(key, choices);
    });
    return std::find_if(table.begin(), table.end(), [&](const auto& e) { return e.second == name; })
        ->first;
  }
  [[noreturn]] void fail(const std::string& pointer, const std::string& problem) const {
    throw Error(file_ + ": " + pointer + ": " + problem);
  }

 private:
  const nlohmann::json& root_;
  std::string file_;
};

nlohmann::json committed_json(const CommittedFile& file) {
  return {{"records", file.records}, {"bytes", file.bytes}};
}

CommittedFile read_committed(const ManifestReader& reader, const std::string& name) {
  CommittedFile file;
  file.records = reader.count("/files/" + name + "/records");
  file.bytes = reader.count("/files/" + name + "/bytes");
  if (file.bytes < kFileHeaderBytes)
    reader.fail("/files/" + name + "/bytes", "expected at least the 16-byte file header");
  return file;
}

}  // namespace

std::string file_header(const char* magic) {
  std::string header;
  ByteWriter out(header);
  out.put_bytes(magic, 8);
  out.put<std::uint32_t>(kMapFormatVersion);
  out.put<std::uint32_t>(0);
  return header;
}

const unsigned char* ByteReader::take(std::size_t size, const char* field) {
  if (size > size_ - offset_)
    throw Error(where_ + ": field " + field + ": record ends after " + std::to_string(size_) +
                " bytes, " + std::to_string(offset_ + size) + " needed");
  const unsigned char* p = data_ + offset_;
  offset_ += size;
  return p;
}

std::string frame_record(const std::string& payload) {
  std::string record;
  record.reserve(kRecordHeaderBytes + payload.size());
  ByteWriter out(record);
  out.put<std::uint32_t>(static_cast<std::uint32_t>(payload.size()));
  out.put<std::uint32_t>(crc32c(payload.data(), payload.size()));
  record += payload;
  return record;
}

std::string encode_profile_entry(const ProfileEntry& entry) {
  std::string payload;
  ByteWriter out(payload);
  out.put(entry.distance);
  out.put(entry.linear);
  out.put(entry.angular);
  return payload;
}

namespace {
double checked(ByteReader& in, const char* field, double low, double high, const char* unit) {
  const double value = in.get<double>(field);
  if (!(value >= low && value <= high)) {
    std::ostringstream message;
    message << in.where() << ": field " << field << ": " << value << " " << unit
            << " is outside [" << low << ", " << high << "]; refusing to replay it";
    throw Error(message.str());
  }
  return value;
}
}  // namespace

ProfileEntry decode_profile_entry(ByteReader& in) {
  ProfileEntry entry;
  entry.distance = checked(in, "distance", 0.0, 1e9, "m");
  entry.linear = checked(in, "linear", -kMaxProfileLinear, kMaxProfileLinear, "m/s");
  entry.angular = checked(in, "angular", -kMaxProfileAngular, kMaxProfileAngular, "rad/s");
  return entry;
}

namespace {
void put_pose(ByteWriter& out, const Pose2D& pose) {
  out.put(pose.x);
  out.put(pose.y);
  out.put(pose.theta);
}
Pose2D get_pose(ByteReader& in, const char* field) {
  Pose2D pose;
  pose.x = in.get<double>(field);
  pose.y = in.get<double>(field);
  pose.theta = in.get<double>(field);
  return pose;
}
constexpr std::uint32_t kHasGroundTruth = 1u;

// A keypoint is stored as x, y, size, angle, response (float32), octave, class_id (int32): the
// layout of cv::KeyPoint, so a local map's keypoints are copied in one go.
constexpr std::size_t kKeypointBytes = 28;
static_assert(sizeof(cv::KeyPoint) == kKeypointBytes && offsetof(cv::KeyPoint, pt) == 0 &&
                  offsetof(cv::KeyPoint, size) == 8 && offsetof(cv::KeyPoint, angle) == 12 &&
                  offsetof(cv::KeyPoint, response) == 16 && offsetof(cv::KeyPoint, octave) == 20 &&
                  offsetof(cv::KeyPoint, class_id) == 24 && sizeof(float) == 4,
              "cv::KeyPoint no longer has the map format's keypoint layout");
}  // namespace

std::string encode_local_map(const LocalMap& local_map, const DescriptorInfo& descriptor) {
  const Features& f = local_map.features;
  const cv::Mat descriptors = f.descriptors.isContinuous() ? f.descriptors : f.descriptors.clone();
  const cv::Mat thumbnail = local_map.thumbnail.isContinuous() ? local_map.thumbnail
                                                               : local_map.thumbnail.clone();
  std::string payload;
  payload.reserve(96 + f.keypoints.size() * kKeypointBytes + descriptors.total() * descriptors.elemSize() +
                  thumbnail.total());
  ByteWriter out(payload);
  out.put(local_map.distance);
  put_pose(out, local_map.odometry_pose);
  out.put<std::uint32_t>(local_map.ground_truth ? kHasGroundTruth : 0u);
  out.put<std::uint32_t>(static_cast<std::uint32_t>(f.keypoints.size()));
  put_pose(out, local_map.ground_truth.value_or(Pose2D{}));
  out.put<std::int32_t>(descriptor.type);
  out.put<std::int32_t>(descriptor.length);
  out.put<std::uint16_t>(static_cast<std::uint16_t>(thumbnail.cols));
  out.put<std::uint16_t>(static_cast<std::uint16_t>(thumbnail.rows));
  if (!f.keypoints.empty()) out.put_bytes(f.keypoints.data(), f.keypoints.size() * kKeypointBytes);
  if (!descriptors.empty()) out.put_bytes(descriptors.data, descriptors.total() * descriptors.elemSize());
  if (!thumbnail.empty()) out.put_bytes(thumbnail.data, thumbnail.total());
  return payload;
}

std::pair<int, int> read_descriptor_kind(ByteReader& in, const DescriptorInfo& expected) {
  const auto type = in.get<std::int32_t>("descriptor_type");
  const auto length = in.get<std::int32_t>("descriptor_length");
  if (type != expected.type || length != expected.length)
    throw Error(in.where() + ": field descriptor_type/descriptor_length: " +
                descriptor_type_name(type) + " x " + std::to_string(length) +
                ", but the manifest declares " + descriptor_type_name(expected.type) + " x " +
                std::to_string(expected.length));
  return {type, length};
}

DecodedLocalMap decode_local_map(ByteReader& in, const DescriptorInfo& expected) {
  DecodedLocalMap decoded;
  LocalMap& local_map = decoded.local_map;
  local_map.distance = in.get<double>("distance");
  local_map.odometry_pose = get_pose(in, "odometry_pose");
  const auto flags = in.get<std::uint32_t>("flags");
  const auto count = in.get<std::uint32_t>("keypoint_count");
  const Pose2D ground_truth = get_pose(in, "ground_truth");
  if (flags & kHasGroundTruth) local_map.ground_truth = ground_truth;
  const auto [type, length] = read_descriptor_kind(in, expected);
  decoded.thumbnail_width = in.get<std::uint16_t>("thumbnail_width");
  decoded.thumbnail_height = in.get<std::uint16_t>("thumbnail_height");

  Features& f = local_map.features;
  f.info = expected;
  const unsigned char* keypoints = in.take(std::size_t(count) * kKeypointBytes, "keypoints");
  // Copied one by one into reserved storage: resize() would first write every keypoint's
  // defaults, touching the fresh pages twice.
  f.keypoints.reserve(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    cv::KeyPoint keypoint;
    std::memcpy(&keypoint, keypoints + std::size_t(i) * kKeypointBytes, kKeypointBytes);
    f.keypoints.push_back(keypoint);
  }
  decoded.descriptors = in.take(std::size_t(count) * std::size_t(length) * CV_ELEM_SIZE(type),
                                "descriptors");
  if (decoded.thumbnail_width > 0 && decoded.thumbnail_height > 0)
    decoded.thumbnail =
        in.take(std::size_t(decoded.thumbnail_width) * decoded.thumbnail_height, "thumbnail");
  if (in.remaining() != 0)
    throw Error(in.where() + ": " + std::to_string(in.remaining()) +
                " bytes after the thumbnail; the record size does not match its contents");
  return decoded;
}

std::string encode_index_entry(const IndexEntry& entry) {
  std::string payload;
  ByteWriter out(payload);
  out.put(entry.offset);
  out.put(entry.size);
  out.put(entry.crc);
  out.put(entry.distance);
  return payload;  // kIndexEntryBytes
}

IndexEntry decode_index_entry(const unsigned char* payload) {
  IndexEntry entry;
  std::memcpy(&entry.offset, payload, 8);
  std::memcpy(&entry.size, payload + 8, 4);
  std::memcpy(&entry.crc, payload + 12, 4);
  std::memcpy(&entry.distance, payload + 16, 8);
  return entry;
}

nlohmann::json manifest_to_json(const ManifestContents& contents) {
  const MapManifest& m = contents.manifest;
  nlohmann::json files = {{kProfileFile, committed_json(contents.profile)},
                          {kLocalMapsFile, committed_json(contents.local_maps)}};
  if (contents.index) files[kIndexFile] = committed_json(*contents.index);
  return {
      {"format", "bearnav-map"},
      {"format_version", m.format_version},
      {"created", m.created},
      {"complete", m.complete},
      {"frontend", {{"name", m.frontend}, {"detector", m.detector}, {"descriptor", m.descriptor}}},
      {"descriptor",
       {{"type", descriptor_type_name(m.descriptor_info.type)},
        {"norm", norm_name(m.descriptor_info.norm)},
        {"length", m.descriptor_info.length}}},
      {"camera",
       {{"width", m.camera.width},
        {"height", m.camera.height},
        {"horizontal_fov_rad", m.camera.horizontal_fov_rad}}},
      {"robot", m.robot},
      {"map_spacing", m.map_spacing},
      {"path_length", m.path_length},
      {"files", files},
  };
}

ManifestContents read_manifest(const std::filesystem::path& directory) {
  const std::filesystem::path file = directory / kManifestFile;
  if (!std::filesystem::is_directory(directory))
    throw Error(directory.string() + ": not a map folder (no such directory)");
  std::error_code error;
  if (!std::filesystem::exists(std::filesystem::symlink_status(file, error)))
    throw Error(file.string() +
                ": missing; this folder holds no committed map (a teach that ended before its "
                "first commit leaves none)");
  const nlohmann::json root = read_json_file(file, "map manifest", /*allow_comments=*/false);
  if (!root.is_object()) throw Error(file.string() + ": expected a JSON object at the top level");
  const ManifestReader reader(root, file.string());
  if (reader.string("/format") != "bearnav-map")
    reader.fail("/format", "expected \"bearnav-map\"");
  ManifestContents contents;
  MapManifest& m = contents.manifest;
  m.format_version = reader.integer("/format_version", 0, std::numeric_limits<int>::max());
  if (m.format_version < kOldestMapFormatVersion || m.format_version > kMapFormatVersion)
    reader.fail("/format_version", "this build reads versions " +
                                       std::to_string(kOldestMapFormatVersion) + " to " +
                                       std::to_string(kMapFormatVersion) + ", the map is version " +
                                       std::to_string(m.format_version));
  m.created = reader.string("/created");
  m.complete = reader.boolean("/complete");
  m.frontend = reader.string("/frontend/name");
  m.detector = reader.object("/frontend/detector");
  m.descriptor = reader.object("/frontend/descriptor");
  m.descriptor_info.type = reader.code("/descriptor/type", descriptor_types());
  m.descriptor_info.norm = reader.code("/descriptor/norm", norms());
  m.descriptor_info.length = reader.integer("/descriptor/length", 0, kMaxDescriptorLength);
  m.camera.width = reader.integer("/camera/width", 0, kMaxImageSide);
  m.camera.height = reader.integer("/camera/height", 0, kMaxImageSide);
  m.camera.horizontal_fov_rad = reader.non_negative("/camera/horizontal_fov_rad");
  m.robot = reader.object("/robot");
  m.map_spacing = reader.non_negative("/map_spacing");
  m.path_length = reader.non_negative("/path_length");
  contents.profile = read_committed(reader, kProfileFile);
  contents.local_maps = read_committed(reader, kLocalMapsFile);
  if (root.contains("files") && root["files"].is_object() && root["files"].contains(kIndexFile))
    contents.index = read_committed(reader, kIndexFile);
  if (root.contains("files") && root["files"].is_object() && root["files"].contains(kLearnedFile))
    contents.learned = read_committed(reader, kLearnedFile);
  return contents;
}

}  // namespace detail
}  // namespace bearnav
