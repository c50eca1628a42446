#include <fstream>

#include "bearnav/config.hpp"
#include "bearnav/pipeline.hpp"
#include "test_support.hpp"

namespace bearnav {
namespace {

std::string write_file(const test::TempDir& dir, const std::string& name, const std::string& text) {
  const auto path = dir.path() / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string load_error(const std::string& text) {
  test::TempDir dir;
  const std::string file = write_file(dir, "x.json", text);
  try {
    Config::load(file);
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(file + ": ", 0), 0u) << message;
    return message.substr(file.size() + 2);
  }
  ADD_FAILURE() << "config was accepted: " << text;
  return "";
}

TEST(Config, DefaultsNameTheShippedPipeline) {
  const Config config = Config::builtin_default();
  EXPECT_EQ(config.plugin("/feature/detector").name, "agast");
  EXPECT_EQ(config.plugin("/feature/descriptor").name, "brief");
  EXPECT_EQ(config.plugin("/voting").name, "histogram");
  EXPECT_EQ(config.plugin("/localiser").name, "visual");
  EXPECT_DOUBLE_EQ(make_matching(config).ratio, 1.0);
  EXPECT_FALSE(make_matching(config).cross_check);
}

TEST(Config, CommentsAndShortPluginNamesAreAccepted) {
  test::TempDir dir;
  const std::string file = write_file(dir, "c.json", R"({
    // AGAST corners described by BRIEF, as the original system did
    "feature": {"detector": "agast", "descriptor": {"name": "brief", "params": {"bytes": 32}}},
    /* a stricter ratio */ "matching": {"ratio": 0.6}
  })");
  const Config config = Config::load(file);
  EXPECT_EQ(config.plugin("/feature/detector").name, "agast");
  EXPECT_EQ(config.plugin("/feature/descriptor").name, "brief");
  EXPECT_EQ(config.plugin("/feature/descriptor").params.at("bytes"), 32);
  EXPECT_DOUBLE_EQ(make_matching(config).ratio, 0.6);
  EXPECT_FALSE(make_matching(config).cross_check);
}

TEST(Config, DetectorWithoutDescriptorAlsoDescribes) {
  const Config config = Config::from_json(
      nlohmann::json::parse(R"({"feature": {"detector": {"name": "surf", "params": {"upright": true}}}})"),
      "test");
  EXPECT_EQ(config.plugin("/feature/descriptor").name, "surf");
  EXPECT_EQ(config.plugin("/feature/descriptor").params, config.plugin("/feature/detector").params);
}

TEST(Config, MissingFileIsNamed) {
  try {
    Config::load("/nonexistent/bearnav.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/bearnav.json: cannot read the config file (does it exist?)");
  }
}

TEST(Config, MalformedJsonGivesThePosition) {
  const std::string message = load_error("{\"matching\": {\"ratio\": 0.7,,}}");
  EXPECT_NE(message.find("not valid JSON"), std::string::npos) << message;
  EXPECT_NE(message.find("line 1"), std::string::npos) << message;
}

TEST(Config, TopLevelMustBeAnObject) {
  EXPECT_EQ(load_error("[1, 2]"), "expected a JSON object at the top level, got [1,2]");
}

TEST(Config, UnknownKeySuggestsTheNearestOne) {
  EXPECT_EQ(load_error(R"({"matching": {"ratoi": 0.7}})"),
            "/matching/ratoi: unknown key (did you mean \"ratio\"?); valid keys: cross_check, prune_vertical, ratio");
  EXPECT_EQ(load_error(R"({"featur": {}})").rfind("/featur: unknown key (did you mean \"feature\"?)", 0),
            0u);
}

TEST(Config, WrongTypesAndRangesNameThePointer) {
  test::TempDir dir;
  auto matching_error = [&](const std::string& text) {
    const Config config = Config::load(write_file(dir, "m.json", text));
    try {
      make_matching(config);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string file = (dir.path() / "m.json").string();
  EXPECT_EQ(matching_error(R"({"matching": {"ratio": "a"}})"),
            file + ": /matching/ratio: expected a number in [0, 1], got \"a\"");
  EXPECT_EQ(matching_error(R"({"matching": {"ratio": 1.5}})"),
            file + ": /matching/ratio: expected a number in [0, 1], got 1.5");
  EXPECT_EQ(matching_error(R"({"matching": {"cross_check": 1}})"),
            file + ": /matching/cross_check: expected true or false, got 1");
  EXPECT_EQ(load_error(R"({"matching": 3})"), "/matching: expected an object, got 3");
}

TEST(Config, PluginParametersAreCheckedAgainstThePluginsDefaults) {
  test::TempDir dir;
  const std::string file = write_file(dir, "v.json", R"({"voting": {"name": "histogram",
      "params": {"bin_width": "a"}}})");
  const Config config = Config::load(file);
  try {
    make_voting(config, test::build_registry());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              file + ": /voting/params/bin_width: expected a number > 0, got \"a\"");
  }
  const Config typo = Config::from_json(
      nlohmann::json::parse(R"({"voting": {"params": {"bin_widht": 10}}})"), "t.json");
  try {
    make_voting(typo, test::build_registry());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  "t.json: /voting/params/bin_widht: unknown key (did you mean \"bin_width\"?)", 0),
              0u)
        << e.what();
  }
}

TEST(Config, PluginPathsAreResolvedAgainstTheConfigFolder) {
  test::TempDir dir;
  const Config config =
      Config::load(write_file(dir, "p.json", R"({"plugin_paths": ["mine", "/opt/theirs"]})"));
  ASSERT_EQ(config.plugin_paths().size(), 2u);
  EXPECT_EQ(config.plugin_paths()[0], dir.path() / "mine");
  EXPECT_EQ(config.plugin_paths()[1], "/opt/theirs");
  const Config bad = Config::from_json(nlohmann::json::parse(R"({"plugin_paths": [3]})"), "b.json");
  EXPECT_THROW(bad.plugin_paths(), Error);
}

TEST(Config, NearestIgnoresFarWords) {
  EXPECT_EQ(nearest("histgram", {"histogram", "sliding"}), "histogram");
  EXPECT_EQ(nearest("zzzzzz", {"histogram", "orb"}), "");
}

}  // namespace
}  // namespace bearnav

namespace bearnav {
namespace {

// The commented examples in configs/ are documentation; they must stay valid.
TEST(Config, ShippedExamplesLoadAndBuildAnAligner) {
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::source_dir() / "configs")) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    const Config config = Config::load(entry.path());
    EXPECT_NO_THROW(make_aligner(config, test::build_registry()));
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

}  // namespace
}  // namespace bearnav
