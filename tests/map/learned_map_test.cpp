#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <thread>

#include "bearnav/learned_map.hpp"
#include "bearnav/map.hpp"
#include "random_features.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

namespace fs = std::filesystem;

constexpr int kLocalMaps = 4;


// A map of kLocalMaps local maps of 20 features each, as a teach leaves it.
void write_map(const fs::path& dir) {
  MapManifest manifest;
  manifest.frontend = "test";
  manifest.detector = {{"name", "test"}, {"params", nlohmann::json::object()}};
  manifest.descriptor = {{"name", "test"}, {"params", nlohmann::json::object()}};
  manifest.descriptor_info = {cv::NORM_HAMMING, CV_8U, 32};
  manifest.camera = {320, 240, 0.78};
  MapWriter writer(dir, manifest, {/*fsync=*/false});
  writer.add_profile_entry({0.0, 0.2, 0.0});
  for (int i = 0; i < kLocalMaps; ++i) {
    LocalMap local_map;
    local_map.distance = 0.5 * i;
    local_map.features = test::random_features(20, 1000 + i);
    writer.add_local_map(local_map);
  }
  writer.finish(0.5 * kLocalMaps);
}

// The record the writer of the kill test appends as its `sequence`th (from 1): its local map,
// generation and contents follow from the number alone.
LearnedLocalMap numbered_record(std::size_t sequence) {
  LearnedLocalMap record;
  record.index = std::uint32_t(sequence % kLocalMaps);
  record.generation = std::uint32_t(sequence);
  const int count = 5 + int(sequence % 40);
  record.features = test::random_features(count, sequence);
  record.ratings.assign(count, float(sequence) * 0.5f);
  record.origins.assign(count, FeatureOrigin::Learned);
  return record;
}

void expect_same_features(const Features& a, const Features& b) {
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    EXPECT_EQ(a.keypoints[i].pt, b.keypoints[i].pt);
    EXPECT_EQ(a.keypoints[i].response, b.keypoints[i].response);
  }
  ASSERT_EQ(a.descriptors.size(), b.descriptors.size());
  if (!a.descriptors.empty())
    EXPECT_EQ(std::memcmp(a.descriptors.data, b.descriptors.data, a.descriptors.total()), 0);
}

TEST(LearnedMap, ACommittedRecordReplacesTheTaughtFeaturesOfItsLocalMap) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir);
  const Map taught = Map::load(dir);
  const LearnedLocalMap record = numbered_record(5);  // local map 1
  {
    LearnedMapWriter writer(dir, {false});
    writer.append(record);
    writer.commit();
    EXPECT_EQ(writer.committed_records(), 1u);
  }
  for (const Map& map : {Map::load(dir), Map::open(dir)}) {
    expect_same_features(map.local_map(1)->features, record.features);
    expect_same_features(map.local_map(0)->features, taught.local_map(0)->features);
    EXPECT_EQ(map.local_map(1)->distance, taught.local_map(1)->distance);
    EXPECT_EQ(map.manifest().format_version, 3);
    // What the record says of the features, handed out by the map read with it.
    ASSERT_NE(map.learned(1), nullptr);
    EXPECT_EQ(map.learned(1)->generation, 5u);
    EXPECT_EQ(map.learned(1)->ratings, record.ratings);
    EXPECT_EQ(map.learned(1)->origins, record.origins);
    EXPECT_EQ(map.learned(0), nullptr);
    EXPECT_EQ(map.learned(kLocalMaps), nullptr);
    EXPECT_EQ(map.learned_record_count(), 1u);
  }
  EXPECT_EQ(taught.learned_record_count(), 0u);
  const auto learned = read_learned(dir);
  ASSERT_EQ(learned.size(), 1u);
  EXPECT_EQ(learned.at(1).generation, 5u);
  EXPECT_EQ(learned.at(1).ratings, record.ratings);
  const MapSummary summary = summarise(dir);
  EXPECT_EQ(summary.learned_records, 1u);
  EXPECT_EQ(summary.learned_local_maps, 1u);
  EXPECT_EQ(summary.learned_features, record.features.keypoints.size());
}

TEST(LearnedMap, TheLastCommittedRecordOfALocalMapWins) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir);
  LearnedMapWriter writer(dir, {false});
  writer.append(numbered_record(2));
  writer.append(numbered_record(6));  // local map 2 again
  writer.commit();
  writer.append(numbered_record(10));  // not committed
  expect_same_features(Map::load(dir).local_map(2)->features, numbered_record(6).features);
}

TEST(LearnedMap, WhatWasNotCommittedIsCutOffByTheNextWriter) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir);
  {
    LearnedMapWriter writer(dir, {false});
    writer.append(numbered_record(1));
    writer.commit();
    writer.append(numbered_record(2));  // left dangling, as by a killed repeat
  }
  EXPECT_EQ(read_learned(dir).size(), 1u);
  {
    LearnedMapWriter writer(dir, {false});
    EXPECT_EQ(writer.committed_records(), 1u);
    writer.append(numbered_record(3));
    writer.commit();
  }
  const auto learned = read_learned(dir);
  EXPECT_EQ(learned.size(), 2u);
  EXPECT_EQ(learned.count(2), 0u);
  EXPECT_EQ(learned.at(3).generation, 3u);
}

TEST(LearnedMap, OneWriterAtATime) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir);
  LearnedMapWriter first(dir, {false});
  try {
    LearnedMapWriter second(dir, {false});
    FAIL() << "a second writer was let in";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another repeat is learning"), std::string::npos);
  }
}

TEST(LearnedMap, ACorruptRecordIsRefusedNamingTheFile) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir);
  {
    LearnedMapWriter writer(dir, {false});
    writer.append(numbered_record(1));
    writer.commit();
  }
  {
    std::fstream file(dir / "learned.bin", std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(16 + 8 + 30);
    file.put('\x5a');
  }
  try {
    Map::load(dir);
    FAIL() << "the corrupt record was loaded";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("learned.bin: record 0"), std::string::npos) << what;
    EXPECT_NE(what.find("crc32c"), std::string::npos) << what;
  }
}

TEST(LearnedMap, RefusesARecordThatDoesNotFitTheMap) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir);
  LearnedMapWriter writer(dir, {false});
  LearnedLocalMap outside = numbered_record(1);
  outside.index = kLocalMaps;
  EXPECT_THROW(writer.append(outside), Error);
  LearnedLocalMap short_ratings = numbered_record(1);
  short_ratings.ratings.pop_back();
  EXPECT_THROW(writer.append(short_ratings), Error);
}

// A learner killed by SIGKILL at random moments, again and again, each time resumed by a fresh
// writer: the map always loads, and holds exactly the first N records it committed.
TEST(LearnedMap, SurvivesSigkillMidUpdate) {
  test::TempDir temp;
  const fs::path dir = temp.path() / "map";
  write_map(dir);
  SplitMix64 random(42);
  std::size_t last_committed = 0;
  for (int round = 0; round < 6; ++round) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      try {
        LearnedMapWriter writer(dir, {/*fsync=*/false});
        for (std::size_t sequence = writer.committed_records() + 1;; ++sequence) {
          writer.append(numbered_record(sequence));
          if (sequence % 3 != 0) writer.commit();  // some commits cover two records
        }
      } catch (...) {
      }
      ::_exit(3);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(20000 + random.next() % 60000));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the learner should have been killed";

    const Map map = Map::load(dir);  // loads, whatever the moment of the kill
    const auto learned = read_learned(dir);
    std::size_t committed = 0;
    for (const auto& [index, record] : learned)
      committed = std::max<std::size_t>(committed, record.generation);
    ASSERT_GE(committed, last_committed) << "round " << round << " lost committed records";
    EXPECT_EQ(summarise(dir).learned_records, committed);
    // A prefix: each local map holds the last record numbered up to `committed`.
    for (std::uint32_t index = 0; index < kLocalMaps; ++index) {
      std::size_t expected = 0;
      for (std::size_t sequence = 1; sequence <= committed; ++sequence)
        if (sequence % kLocalMaps == index) expected = sequence;
      if (expected == 0) {
        EXPECT_EQ(learned.count(index), 0u);
        continue;
      }
      ASSERT_EQ(learned.count(index), 1u) << "round " << round;
      EXPECT_EQ(learned.at(index).generation, expected);
      expect_same_features(map.local_map(index)->features, numbered_record(expected).features);
    }
    last_committed = committed;
  }
  EXPECT_GT(last_committed, 6u) << "the learner committed almost nothing before being killed";
}

}  // namespace
}  // namespace bearnav
