#include <fstream>

#include "bearnav/error.hpp"
#include "bearnav/registry.hpp"
#include "bearnav/voting.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace bearnav {
namespace {

const fs::path kFixtures = BEARNAV_FIXTURE_PLUGIN_DIR;

std::string find_error(const PluginRegistry& registry, const std::string& name, PluginKind kind) {
  try {
    registry.find(name, kind);
  } catch (const Error& e) {
    return e.what();
  }
  return "found";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(Registry, FindsTheShippedPlugins) {
  const auto& registry = test::build_registry();
  for (const char* name : {"orb", "agast", "brief", "histogram"}) {
    const auto kind = std::string(name) == "histogram" ? PluginKind::Voting : PluginKind::Feature;
    const PluginInfo& info = registry.find(name, kind);
    EXPECT_FALSE(info.summary.empty()) << name;
    EXPECT_FALSE(info.version.empty()) << name;
    EXPECT_TRUE(info.default_params.is_object()) << name;
    EXPECT_EQ(info.file.filename(), std::string("bearnav_") + name + ".so");
  }
  EXPECT_TRUE(registry.problems().empty());
}

TEST(Registry, UnknownNameListsInstalledPluginsAndTheNearest) {
  const std::string message = find_error(test::build_registry(), "histgram", PluginKind::Voting);
  EXPECT_TRUE(contains(message, "no voting plugin named 'histgram' (did you mean 'histogram'?)"))
      << message;
  EXPECT_TRUE(contains(message, "installed: histogram")) << message;
}

TEST(Registry, WrongKindIsExplained) {
  const std::string message = find_error(test::build_registry(), "brief", PluginKind::Voting);
  EXPECT_TRUE(contains(message, "is a feature plugin, not a voting plugin")) << message;
}

TEST(Registry, BrokenFilesAreReportedWithTheirReason) {
  test::TempDir dir;
  std::ofstream(dir.path() / "bearnav_garbage.so") << "this is not an ELF file";
  const PluginRegistry registry({kFixtures, dir.path()});
  ASSERT_EQ(registry.plugins().size(), 2u);
  EXPECT_EQ(registry.plugins()[0].name, "constant_voting");
  EXPECT_EQ(registry.plugins()[1].name, "throwing_factory");  // it fails only when created

  EXPECT_TRUE(contains(find_error(registry, "not_a_plugin", PluginKind::Voting),
                       "not a bearnav plugin (it exports no bearnav_plugin_descriptor())"));
  const std::string abi = find_error(registry, "wrong_abi", PluginKind::Voting);
  EXPECT_TRUE(contains(abi, "built for plugin ABI " + std::to_string(kPluginAbiVersion + 1) +
                                ", this bearnav needs ABI " + std::to_string(kPluginAbiVersion)))
      << abi;
  const std::string garbage = find_error(registry, "garbage", PluginKind::Feature);
  EXPECT_TRUE(contains(garbage, "bearnav_garbage.so: cannot be loaded")) << garbage;
  EXPECT_EQ(registry.problems().size(), 3u);
}

TEST(Registry, FailingFactoryBecomesAnError) {
  const PluginRegistry registry({kFixtures});
  try {
    registry.create("throwing_factory", PluginKind::Robot, nlohmann::json::object());
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "plugin 'throwing_factory' failed to start: camera /dev/video9 not found");
  }
}

TEST(Registry, ParametersAreMergedOverDefaultsAndChecked) {
  const PluginRegistry registry({kFixtures});
  auto voting = registry.create_as<VotingStrategy>("constant_voting", PluginKind::Voting,
                                                   nlohmann::json::object());
  EXPECT_DOUBLE_EQ(voting->vote({}, {10, 10}).shift_px, 5.0);
  voting = registry.create_as<VotingStrategy>("constant_voting", PluginKind::Voting,
                                              {{"shift_px", -7}});
  EXPECT_DOUBLE_EQ(voting->vote({}, {10, 10}).shift_px, -7.0);
  try {
    registry.create("constant_voting", PluginKind::Voting, {{"shift_px", 5000}});
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.pointer(), "/shift_px");
    EXPECT_EQ(e.problem(), "expected a number in [-1000, 1000], got 5000");
  }
  EXPECT_THROW(registry.create("constant_voting", PluginKind::Voting, {{"shift", 1}}), ParamError);
}

TEST(Registry, ObjectsKeepTheirLibraryLoaded) {
  std::shared_ptr<VotingStrategy> voting;
  {
    const PluginRegistry registry({kFixtures});
    voting = registry.create_as<VotingStrategy>("constant_voting", PluginKind::Voting,
                                                {{"shift_px", 3}});
  }
  // The registry and its handles are gone; the object's code must still be mapped.
  EXPECT_DOUBLE_EQ(voting->vote({}, {10, 10}).shift_px, 3.0);
}

TEST(Registry, EarlierSearchPathEntriesShadowLaterOnes) {
  const PluginRegistry registry({kFixtures, kFixtures / "bearnav_constant_voting.so"});
  EXPECT_EQ(registry.plugins().size(), 2u);
  EXPECT_EQ(registry.find("constant_voting", PluginKind::Voting).file,
            kFixtures / "bearnav_constant_voting.so");
}

TEST(Registry, PluginPathEnvironmentIsSearched) {
  ::setenv("BEARNAV_PLUGIN_PATH", (std::string("/nonexistent:") + kFixtures.string()).c_str(), 1);
  const auto path = PluginRegistry::default_search_path();
  ::unsetenv("BEARNAV_PLUGIN_PATH");
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path[path.size() - 1], kFixtures);
  EXPECT_EQ(path[0].filename(), "plugins");
}

}  // namespace
}  // namespace bearnav
