#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstring>
#include <fstream>
#include <thread>

#include "bearnav/map.hpp"
#include "bearnav/random.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

MapManifest manifest_for(int type, int norm, int length) {
  MapManifest manifest;
  manifest.frontend = "test";
  manifest.detector = {{"name", "test"}, {"params", nlohmann::json::object()}};
  manifest.descriptor = {{"name", "test"}, {"params", nlohmann::json::object()}};
  manifest.descriptor_info = {norm, type, length};
  manifest.camera = {320, 240, 0.78};
  manifest.robot = {{"name", "fake"}};
  return manifest;
}

// Keypoints and descriptors whose every bit is drawn at random, NaN payloads included for floats,
// so that any conversion on the way to the disk and back would show.
LocalMap random_local_map(double distance, int type, int length, int count, std::uint64_t seed) {
  SplitMix64 random(seed);
  LocalMap local_map;
  local_map.distance = distance;
  local_map.odometry_pose = {distance, -distance, 0.25};
  if (seed % 2 == 0) local_map.ground_truth = Pose2D{distance + 0.1, 0.2, -0.3};
  Features& f = local_map.features;
  f.info = {type == CV_8U ? cv::NORM_HAMMING : cv::NORM_L2, type, length};
  for (int i = 0; i < count; ++i)
    f.keypoints.emplace_back(cv::Point2f(float(random.next() % 320) + 0.25f, float(i) * 0.5f),
                             float(7 + i % 5), float(i % 360), float(random.next() % 1000) / 7.f,
                             i % 4, i - 3);
  f.descriptors.create(count, length, type);
  auto* bytes = f.descriptors.data;
  for (std::size_t i = 0; i < f.descriptors.total() * f.descriptors.elemSize(); ++i)
    bytes[i] = static_cast<unsigned char>(random.next());
  local_map.thumbnail = cv::Mat(12, 16, CV_8UC1);
  for (int i = 0; i < 12 * 16; ++i) local_map.thumbnail.data[i] = static_cast<unsigned char>(i * 3);
  return local_map;
}

void expect_same(const LocalMap& a, const LocalMap& b) {
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.odometry_pose.x, b.odometry_pose.x);
  EXPECT_EQ(a.odometry_pose.theta, b.odometry_pose.theta);
  ASSERT_EQ(a.ground_truth.has_value(), b.ground_truth.has_value());
  if (a.ground_truth) EXPECT_EQ(a.ground_truth->y, b.ground_truth->y);
  ASSERT_EQ(a.features.keypoints.size(), b.features.keypoints.size());
  for (std::size_t i = 0; i < a.features.keypoints.size(); ++i) {
    const cv::KeyPoint& p = a.features.keypoints[i];
    const cv::KeyPoint& q = b.features.keypoints[i];
    EXPECT_EQ(std::memcmp(&p.pt, &q.pt, sizeof p.pt), 0);
    EXPECT_EQ(p.size, q.size);
    EXPECT_EQ(p.angle, q.angle);
    EXPECT_EQ(p.response, q.response);
    EXPECT_EQ(p.octave, q.octave);
    EXPECT_EQ(p.class_id, q.class_id);
  }
  const cv::Mat& d = a.features.descriptors;
  const cv::Mat& e = b.features.descriptors;
  ASSERT_EQ(d.type(), e.type());
  ASSERT_EQ(d.size(), e.size());
  // memcmp wants valid pointers even for no bytes, and an empty matrix has none.
  if (!d.empty())
    EXPECT_EQ(std::memcmp(d.data, e.data, d.total() * d.elemSize()), 0) << "descriptors changed";
  ASSERT_EQ(a.thumbnail.size(), b.thumbnail.size());
  if (!a.thumbnail.empty())
    EXPECT_EQ(std::memcmp(a.thumbnail.data, b.thumbnail.data, a.thumbnail.total()), 0);
}

// Writes a finished map of `maps` local maps and returns them.
std::vector<LocalMap> write_map(const fs::path& dir, int type, int length, int maps) {
  MapWriter writer(dir, manifest_for(type, type == CV_8U ? cv::NORM_HAMMING : cv::NORM_L2, length),
                   {false});
  writer.add_profile_entry({0.0, 0.3, 0.0});
  writer.add_profile_entry({1.0, 0.3, 0.25});
  std::vector<LocalMap> written;
  for (int i = 0; i < maps; ++i) {
    written.push_back(random_local_map(0.2 * i, type, length, 40 + i, 100 + i));
    writer.add_local_map(written.back());
  }
  writer.finish(0.2 * maps);
  return written;
}

void flip_byte(const fs::path& file, std::uintmax_t offset) {
  std::fstream stream(file, std::ios::in | std::ios::out | std::ios::binary);
  stream.seekg(static_cast<std::streamoff>(offset));
  const char byte = static_cast<char>(stream.get());
  stream.seekp(static_cast<std::streamoff>(offset));
  stream.put(static_cast<char>(~byte));
}

std::string load_error(const fs::path& dir) {
  try {
    Map::load(dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MapFormat, BinaryDescriptorsRoundTripBitExactly) {
  test::TempDir temp;
  const auto written = write_map(temp.path() / "map", CV_8U, 32, 5);
  const Map map = Map::load(temp.path() / "map");
  EXPECT_TRUE(map.manifest().complete);
  EXPECT_EQ(map.manifest().descriptor_info.norm, cv::NORM_HAMMING);
  EXPECT_DOUBLE_EQ(map.length(), 1.0);
  ASSERT_EQ(map.profile().size(), 2u);
  EXPECT_EQ(map.profile()[1].angular, 0.25);
  ASSERT_EQ(map.local_maps().size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) expect_same(written[i], map.local_maps()[i]);
}

// The loader hands every local map a view of one shared descriptor block and one thumbnail
// block; each view must keep the block alive on its own, cover only its own rows and bytes, and
// the split across loading threads (more than 128 records) must not shift any of them.
TEST(MapFormat, LocalMapsOwnTheirSharedDataAfterTheMapIsGone) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  std::vector<LocalMap> written;
  {
    MapWriter writer(dir, manifest_for(CV_32F, cv::NORM_L2, 16), {false});
    for (int i = 0; i < 150; ++i) {
      written.push_back(random_local_map(0.2 * i, CV_32F, 16, i % 7 == 3 ? 0 : 1 + i % 9, 7 + i));
      if (i % 5 == 0) written.back().thumbnail = cv::Mat();
      writer.add_local_map(written.back());
    }
    writer.finish(30.0);
  }
  std::vector<LocalMap> loaded = Map::load(dir).local_maps();
  ASSERT_EQ(loaded.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    expect_same(written[i], loaded[i]);
    EXPECT_TRUE(loaded[i].features.descriptors.isContinuous());
    EXPECT_EQ(loaded[i].features.descriptors.cols, 16);
    EXPECT_EQ(loaded[i].thumbnail.empty(), i % 5 == 0);
  }
  loaded[1].features.descriptors.setTo(cv::Scalar(-1.0));
  loaded[1].thumbnail.setTo(cv::Scalar(0));
  expect_same(written[0], loaded[0]);
  expect_same(written[2], loaded[2]);
}

TEST(MapFormat, FloatDescriptorsRoundTripBitExactly) {
  test::TempDir temp;
  const auto written = write_map(temp.path() / "map", CV_32F, 64, 4);
  const Map map = Map::load(temp.path() / "map");
  EXPECT_EQ(map.manifest().descriptor_info.type, CV_32F);
  ASSERT_EQ(map.local_maps().size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) expect_same(written[i], map.local_maps()[i]);
}

TEST(MapFormat, LooksUpProfileAndLocalMapsByDistance) {
  test::TempDir temp;
  write_map(temp.path() / "map", CV_8U, 32, 5);
  const Map map = Map::load(temp.path() / "map");
  EXPECT_EQ(map.profile_at(-1.0).angular, 0.0);
  EXPECT_EQ(map.profile_at(0.99).angular, 0.0);
  EXPECT_EQ(map.profile_at(1.0).angular, 0.25);
  EXPECT_EQ(map.profile_at(50.0).angular, 0.25);
  EXPECT_EQ(map.nearest_local_map(0.29), 1u);
  EXPECT_EQ(map.nearest_local_map(0.31), 2u);
  EXPECT_EQ(map.nearest_local_map(-3.0), 0u);
  EXPECT_EQ(map.nearest_local_map(9.0), 4u);
}

// A teach ends where the operator stopped, and records the robot coasting on past the stop.
TEST(MapFormat, ARepeatEndsWhereTheOperatorStoppedNotWhereTheRobotCoastedTo) {
  test::TempDir temp;
  write_map(temp.path() / "driving", CV_8U, 32, 5);
  EXPECT_EQ(Map::load(temp.path() / "driving").repeat_length(), 1.0);  // 0.2 m a local map
  MapWriter writer(temp.path() / "stopped", manifest_for(CV_8U, cv::NORM_HAMMING, 32), {false});
  writer.add_profile_entry({0.0, 0.3, 0.0});
  writer.add_profile_entry({0.93, 0.0, 0.0});
  for (int i = 0; i < 5; ++i) writer.add_local_map(random_local_map(0.2 * i, CV_8U, 32, 40, 7 + i));
  writer.finish(0.96);
  const Map stopped = Map::load(temp.path() / "stopped");
  EXPECT_EQ(stopped.length(), 0.96);
  EXPECT_EQ(stopped.repeat_length(), 0.93);
}

TEST(MapFormat, TruncatedFileIsRejectedNamingIt) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir, CV_8U, 32, 3);
  fs::resize_file(dir / "local_maps.bin", fs::file_size(dir / "local_maps.bin") - 10);
  const std::string error = load_error(dir);
  EXPECT_NE(error.find("local_maps.bin"), std::string::npos) << error;
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
}

TEST(MapFormat, CorruptedRecordIsRejectedNamingFileRecordAndField) {
  test::TempDir temp;
  auto error_after_flip = [&](const std::string& file, std::uintmax_t from_end) {
    const fs::path dir = temp.path() / file;
    write_map(dir, CV_8U, 32, 3);
    flip_byte(dir / file, fs::file_size(dir / file) - from_end);
    return load_error(dir);
  };
  const std::string local_maps = error_after_flip("local_maps.bin", 300);
  EXPECT_NE(local_maps.find("local_maps.bin: record 2"), std::string::npos) << local_maps;
  EXPECT_NE(local_maps.find("field crc32c"), std::string::npos) << local_maps;
  const std::string profile = error_after_flip("profile.bin", 20);  // in the last of 2 entries
  EXPECT_NE(profile.find("profile.bin: record 1"), std::string::npos) << profile;
}

TEST(LazyMap, OpenedMapHoldsWhatTheLoadedMapHolds) {
  test::TempDir temp;
  const auto written = write_map(temp.path() / "map", CV_8U, 32, 9);
  const Map loaded = Map::load(temp.path() / "map");
  const Map opened = Map::open(temp.path() / "map", {1, 2});
  EXPECT_EQ(opened.manifest().path_length, loaded.manifest().path_length);
  ASSERT_EQ(opened.profile().size(), loaded.profile().size());
  EXPECT_EQ(opened.profile_at(1.0).angular, 0.25);
  ASSERT_EQ(opened.local_map_count(), written.size());
  EXPECT_THROW(opened.local_maps(), Error);
  for (double d : {-1.0, 0.29, 0.31, 0.9, 50.0})
    EXPECT_EQ(opened.nearest_local_map(d), loaded.nearest_local_map(d)) << d;
  // Forwards, then back over what the small cache has dropped, so entries are read twice.
  for (std::size_t i = 0; i < written.size(); ++i) expect_same(written[i], *opened.local_map(i));
  for (std::size_t i = written.size(); i-- > 0;) {
    expect_same(*loaded.local_map(i), *opened.local_map(i));
    expect_same(loaded.local_maps()[i], *opened.local_map(i));
  }
  EXPECT_FALSE(opened.in_memory(8));  // more than `ahead` after the last one asked for
  EXPECT_THROW(opened.local_map(9), Error);
}

TEST(LazyMap, HeldLocalMapOutlivesTheCacheAndTheMap) {
  test::TempDir temp;
  const auto written = write_map(temp.path() / "map", CV_32F, 16, 6);
  std::shared_ptr<const LocalMap> first;
  {
    const Map opened = Map::open(temp.path() / "map", {0, 0});
    first = opened.local_map(0);
    opened.local_map(5);  // evicts the first from the cache
    EXPECT_FALSE(opened.in_memory(0));
  }
  expect_same(written[0], *first);
}

TEST(LazyMap, CorruptRecordIsFoundWhenReadAndNamed) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir, CV_8U, 32, 3);
  flip_byte(dir / "local_maps.bin", fs::file_size(dir / "local_maps.bin") - 300);  // in record 2
  const Map opened = Map::open(dir);  // only frames and distances are read when opening
  opened.prefetch(0.0);               // the background thread must not hide the error
  expect_same(*Map::open(dir).local_map(0), *opened.local_map(0));
  try {
    opened.local_map(2);
    FAIL() << "a corrupt record was returned";
  } catch (const Error& e) {
    const std::string error = e.what();
    EXPECT_NE(error.find("local_maps.bin: record 2"), std::string::npos) << error;
    EXPECT_NE(error.find("field crc32c"), std::string::npos) << error;
  }
  EXPECT_NE(load_error(dir).find("local_maps.bin: record 2"), std::string::npos);
}

TEST(LazyMap, BrokenFramesAreRefusedWhenOpening) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir, CV_8U, 32, 3);
  fs::resize_file(dir / "local_maps.bin", fs::file_size(dir / "local_maps.bin") - 10);
  try {
    Map::open(dir);
    FAIL() << "a truncated map was opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

// Format 3 opens from local_maps.idx; a corrupt or inconsistent index is refused naming it, by
// the lazy open and by the full load alike, and a map without one opens by scanning the frames.
TEST(LazyMap, TheIndexIsCheckedAndAMapWithoutOneIsScanned) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  const auto written = write_map(dir, CV_8U, 32, 4);
  const fs::path index = dir / "local_maps.idx";
  EXPECT_EQ(fs::file_size(index), 16u + 4 * 32u);
  const auto open_error = [&] {
    try {
      Map::open(dir);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string pristine = dir.string() + "-pristine";
  fs::copy(dir, pristine);
  flip_byte(index, 16 + 2 * 32 + 8 + 3);  // entry 2's offset
  for (const std::string& error : {open_error(), load_error(dir)}) {
    EXPECT_NE(error.find("local_maps.idx: record 2"), std::string::npos) << error;
    EXPECT_NE(error.find("field crc32c"), std::string::npos) << error;
  }
  // An index whose entries are valid records but not those of the data file.
  fs::remove_all(dir);
  fs::copy(pristine, dir);
  {
    // Entry 1 of a map whose local maps are larger, spliced into this index.
    const auto read_all = [](const fs::path& file) {
      std::ifstream in(file, std::ios::binary);
      return std::string((std::istreambuf_iterator<char>(in)), {});
    };
    write_map(temp.path() / "wide", CV_8U, 64, 4);
    std::string bytes = read_all(index);
    bytes.replace(16 + 32, 32, read_all(temp.path() / "wide" / "local_maps.idx").substr(16 + 32, 32));
    std::ofstream(index, std::ios::binary | std::ios::trunc) << bytes;
  }
  for (const std::string& error : {open_error(), load_error(dir)})
    EXPECT_NE(error.find("local_maps.idx: record 1"), std::string::npos) << error;
  // Versions 1 and 2 have no index: the manifest does not name one.
  fs::remove_all(dir);
  fs::copy(pristine, dir);
  nlohmann::json manifest = nlohmann::json::parse(std::ifstream(dir / "manifest.json"));
  manifest["files"].erase("local_maps.idx");
  manifest["format_version"] = 2;
  std::ofstream(dir / "manifest.json", std::ios::trunc) << manifest.dump();
  fs::remove(index);
  const Map scanned = Map::open(dir);
  ASSERT_EQ(scanned.local_map_count(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) expect_same(written[i], *scanned.local_map(i));
}

TEST(LazyMap, PrefetchReadsAheadOnItsOwnThread) {
  test::TempDir temp;
  write_map(temp.path() / "map", CV_8U, 32, 20);
  const Map opened = Map::open(temp.path() / "map", {2, 5});
  const auto wait_for = [&](std::size_t index) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!opened.in_memory(index) && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
  };
  wait_for(5);  // the start of the path is read at once, as far as `ahead`
  for (std::size_t i = 0; i <= 5; ++i) EXPECT_TRUE(opened.in_memory(i)) << i;
  EXPECT_FALSE(opened.in_memory(6));
  opened.prefetch(1.21);  // local map 6 is nearest
  wait_for(11);
  for (std::size_t i = 4; i <= 11; ++i) EXPECT_TRUE(opened.in_memory(i)) << i;
  EXPECT_FALSE(opened.in_memory(3)) << "more than `behind` before the robot";
  EXPECT_FALSE(opened.in_memory(12)) << "more than `ahead` after it";
}

TEST(MapFormat, WrongVersionInManifestIsRejectedNamingTheField) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir, CV_8U, 32, 1);
  nlohmann::json manifest = nlohmann::json::parse(std::ifstream(dir / "manifest.json"));
  manifest["format_version"] = 99;
  std::ofstream(dir / "manifest.json") << manifest.dump();
  const std::string error = load_error(dir);
  EXPECT_NE(error.find("manifest.json: /format_version"), std::string::npos) << error;
}

TEST(MapFormat, MissingManifestSaysThereIsNoMap) {
  test::TempDir temp;
  fs::create_directories(temp.path() / "empty");
  EXPECT_NE(load_error(temp.path() / "empty").find("manifest.json: missing"), std::string::npos);
}

TEST(MapFormat, UncommittedAndTornRecordsAreIgnored) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  {
    MapWriter writer(dir, manifest_for(CV_8U, cv::NORM_HAMMING, 32), {false});
    writer.add_profile_entry({0.0, 0.3, 0.0});
    for (int i = 0; i < 3; ++i) writer.add_local_map(random_local_map(0.2 * i, CV_8U, 32, 10, 7));
    writer.commit(0.4);
    writer.add_local_map(random_local_map(0.6, CV_8U, 32, 10, 8));  // never committed
  }
  // What a process killed in the middle of a write leaves behind.
  std::ofstream(dir / "local_maps.bin", std::ios::app | std::ios::binary) << "torn rec";
  const Map map = Map::load(dir);
  EXPECT_FALSE(map.manifest().complete);
  EXPECT_EQ(map.local_maps().size(), 3u);
  EXPECT_DOUBLE_EQ(map.length(), 0.4);
  // The index entry of the uncommitted local map is ignored as well.
  const Map opened = Map::open(dir);
  ASSERT_EQ(opened.local_map_count(), 3u);
  expect_same(map.local_maps()[2], *opened.local_map(2));
}

TEST(MapFormat, WriterRefusesAnExistingMapAndForeignDescriptors) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir, CV_8U, 32, 1);
  EXPECT_THROW(MapWriter(dir, manifest_for(CV_8U, cv::NORM_HAMMING, 32)), Error);
  MapWriter writer(temp.path() / "other", manifest_for(CV_8U, cv::NORM_HAMMING, 32), {false});
  EXPECT_THROW(writer.add_local_map(random_local_map(0.0, CV_32F, 32, 5, 1)), Error);
  EXPECT_THROW(writer.add_local_map(random_local_map(0.0, CV_8U, 64, 5, 1)), Error);
}

TEST(MapFormat, SummaryCountsFeaturesAndBytes) {
  test::TempDir temp;
  write_map(temp.path() / "map", CV_8U, 32, 3);  // 40, 41 and 42 features
  const MapSummary summary = summarise(temp.path() / "map");
  EXPECT_EQ(summary.local_maps, 3u);
  EXPECT_EQ(summary.min_features, 40u);
  EXPECT_EQ(summary.max_features, 42u);
  EXPECT_DOUBLE_EQ(summary.mean_features, 41.0);
  EXPECT_GT(summary.bytes_on_disk, 3u * 40u * (28u + 32u));
}

TEST(MapFormat, ShippedExampleMapStillLoads) {
  const Map map = Map::load(test::source_dir() / "maps/examples/oval-orb");
  EXPECT_TRUE(map.manifest().complete);
  EXPECT_EQ(map.manifest().frontend, "orb");
  EXPECT_EQ(map.local_maps().size(), 11u);
  EXPECT_GT(map.length(), 10.0);
  for (const LocalMap& local_map : map.local_maps()) {
    EXPECT_GE(local_map.features.keypoints.size(), 50u);
    EXPECT_EQ(local_map.thumbnail.cols, 32);
  }
}

TEST(MapInfoCommand, DescribesTheExampleMapAndRejectsAMissingOne) {
  std::string output;
  const std::string bearnav = (test::bin_dir() / "bearnav").string();
  ASSERT_EQ(test::run_command(bearnav + " map info " +
                                  (test::source_dir() / "maps/examples/oval-orb").string(),
                              &output),
            0)
      << output;
  EXPECT_NE(output.find("local maps:   11 (every 1.00 m)"), std::string::npos) << output;
  EXPECT_NE(output.find("frontend:     orb"), std::string::npos) << output;
  EXPECT_NE(output.find("size on disk:"), std::string::npos) << output;
  test::TempDir temp;
  EXPECT_NE(test::run_command(bearnav + " map info " + (temp.path() / "none").string(), &output), 0);
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
}

}  // namespace
}  // namespace bearnav

namespace bearnav {
namespace {

// Makes writes past `bytes` fail with EFBIG, as a full disk fails them, while it lives.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    ::getrlimit(RLIMIT_FSIZE, &saved_);
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{bytes, saved_.rlim_max};
    ::setrlimit(RLIMIT_FSIZE, &limit);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_handler_);
  }

 private:
  rlimit saved_{};
  void (*previous_handler_)(int);
};

std::string start_error(const fs::path& dir) {
  try {
    MapWriter writer(dir, manifest_for(CV_8U, cv::NORM_HAMMING, 32), {false});
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MapWriterFailures, FailedFirstCommitLeavesNothingThatBlocksTheNextTeach) {
  test::TempDir temp;
  const fs::path created = temp.path() / "created";
  const fs::path existing = temp.path() / "existing";
  fs::create_directory(existing);
  {
    // The data files' 16-byte headers fit, the first manifest does not.
    const FileSizeLimit full_disk(64);
    EXPECT_NE(start_error(created).find("manifest.json: write failed"), std::string::npos);
    EXPECT_NE(start_error(existing).find("manifest.json: write failed"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(created));
  EXPECT_TRUE(fs::is_directory(existing) && fs::is_empty(existing));
  write_map(created, CV_8U, 32, 2);
  write_map(existing, CV_8U, 32, 2);
  EXPECT_EQ(Map::load(created).local_maps().size(), 2u);
  EXPECT_EQ(Map::load(existing).local_maps().size(), 2u);
}

TEST(MapWriterFailures, OfTwoWritersRacingIntoOneFolderOneWinsAndTheOtherSaysWhy) {
  test::TempDir temp;
  for (int round = 0; round < 100; ++round) {
    const fs::path dir = temp.path() / ("race" + std::to_string(round));
    std::atomic<int> ready{0};
    std::string errors[2];
    auto start = [&](int i) {
      ++ready;
      while (ready.load() < 2) {
      }
      errors[i] = start_error(dir);
    };
    std::thread first(start, 0), second(start, 1);
    first.join();
    second.join();
    EXPECT_EQ(errors[0].empty() + errors[1].empty(), 1) << errors[0] << " / " << errors[1];
    for (const std::string& error : errors) {
      EXPECT_EQ(error.find("Success"), std::string::npos) << error;
      if (!error.empty()) EXPECT_EQ(error.rfind(dir.string(), 0), 0u) << error;
    }
    EXPECT_NO_THROW(Map::load(dir));
  }
}

}  // namespace
}  // namespace bearnav
