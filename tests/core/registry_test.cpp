#include <dlfcn.h>
#include <sys/stat.h>

#include <csignal>
#include <fstream>
#include <functional>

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
  std::vector<std::string> names;
  for (const auto& plugin : registry.plugins()) names.push_back(plugin.name);
  // throwing_factory fails only when created
  EXPECT_EQ(names, (std::vector<std::string>{"constant_voting", "foreign_exception", "throwing_factory"}));

  EXPECT_TRUE(contains(find_error(registry, "not_a_plugin", PluginKind::Voting),
                       "not a bearnav plugin (it exports no bearnav_plugin_descriptor())"));
  const std::string abi = find_error(registry, "wrong_abi", PluginKind::Voting);
  EXPECT_TRUE(contains(abi, "built for plugin ABI " + std::to_string(kPluginAbiVersion + 1) +
                                ", this bearnav needs ABI " + std::to_string(kPluginAbiVersion)))
      << abi;
  const std::string garbage = find_error(registry, "garbage", PluginKind::Feature);
  EXPECT_TRUE(contains(garbage, "bearnav_garbage.so: cannot be loaded")) << garbage;
  EXPECT_EQ(registry.problems().size(), 5u);  // and crash_at_load, old_opencv
}

TEST(Registry, ManifestsAreWrittenAtBuildTime) {
  const fs::path manifest = kFixtures / "bearnav_constant_voting.json";
  ASSERT_TRUE(fs::is_regular_file(manifest));
  const PluginRegistry registry({kFixtures});
  const PluginInfo& info = registry.find("constant_voting", PluginKind::Voting);
  EXPECT_EQ(info.manifest, manifest);
  EXPECT_EQ(info.abi_version, kPluginAbiVersion);
  EXPECT_EQ(info.opencv_version, CV_VERSION);
  EXPECT_EQ(info.summary, "always answers shift_px");
  EXPECT_EQ(info.tunable_params, std::vector<std::string>{"shift_px"});
  EXPECT_TRUE(contains(info.default_params_text, "// the answer, in pixels"));
}

// A copy of a fixture in `dir`, so that whether it is loaded can be told apart from the other
// tests in this process; `edit` changes its manifest (written beside it under `name`).
fs::path copy_fixture(const std::string& fixture, const fs::path& dir,
                      const std::function<void(nlohmann::json&)>& edit = {},
                      const std::string& name = "") {
  const std::string as = name.empty() ? fixture : name;
  const fs::path library = dir / ("bearnav_" + as + ".so");
  fs::copy_file(kFixtures / ("bearnav_" + fixture + ".so"), library);
  const fs::path manifest = kFixtures / ("bearnav_" + fixture + ".json");
  if (fs::exists(manifest)) {
    nlohmann::json json = nlohmann::json::parse(std::ifstream(manifest));
    if (edit) edit(json);
    std::ofstream(plugin_manifest_path(library)) << json.dump(2);
  }
  return library;
}

bool is_loaded(const fs::path& library) {
  void* handle = ::dlopen(library.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (handle) ::dlclose(handle);
  return handle != nullptr;
}

TEST(Registry, SharedObjectsAreOpenedOnlyWhenCreatedFrom) {
  test::TempDir dir;
  const fs::path library = copy_fixture("constant_voting", dir.path());
  const PluginRegistry registry({dir.path()});
  ASSERT_EQ(registry.plugins().size(), 1u);
  EXPECT_FALSE(is_loaded(library));
  auto voting = registry.create_as<VotingStrategy>("constant_voting", PluginKind::Voting,
                                                   nlohmann::json::object());
  EXPECT_TRUE(is_loaded(library));
}

TEST(Registry, ParametersAreCheckedAgainstTheManifestWithoutLoading) {
  test::TempDir dir;
  const fs::path library = copy_fixture("constant_voting", dir.path());
  const PluginRegistry registry({dir.path()});
  EXPECT_THROW(registry.create("constant_voting", PluginKind::Voting, {{"shift", 1}}), ParamError);
  EXPECT_FALSE(is_loaded(library));
}

TEST(Registry, APluginThatCrashesWhileLoadingIsReportedAndTheOthersStillWork) {
  const PluginRegistry registry({kFixtures});
  const std::string crash = find_error(registry, "crash_at_load", PluginKind::Voting);
  EXPECT_TRUE(contains(crash, "bearnav_crash_at_load.so: crashed while being loaded (signal " +
                                  std::to_string(SIGSEGV) + ", Segmentation fault)"))
      << crash;
  EXPECT_NO_THROW(registry.create("constant_voting", PluginKind::Voting, nlohmann::json::object()));
}

TEST(Registry, OnlyRegularFilesAreOpened) {
  test::TempDir dir;
  ASSERT_EQ(::mkfifo((dir.path() / "bearnav_fifo.so").c_str(), 0600), 0);
  fs::create_directory(dir.path() / "bearnav_folder.so");
  fs::create_directory(dir.path() / "manifest");
  copy_fixture("constant_voting", dir.path() / "manifest");
  fs::remove(dir.path() / "manifest" / "bearnav_constant_voting.json");
  ASSERT_EQ(::mkfifo((dir.path() / "manifest" / "bearnav_constant_voting.json").c_str(), 0600), 0);
  // Opening either FIFO for reading would block until a writer came: this returning is the test.
  const PluginRegistry registry({dir.path(), dir.path() / "manifest"});
  EXPECT_TRUE(registry.plugins().empty());
  EXPECT_TRUE(contains(find_error(registry, "fifo", PluginKind::Voting),
                       "bearnav_fifo.so: not a regular file; a plugin is a shared object (.so), this is a FIFO, "
                       "never opened"));
  EXPECT_TRUE(contains(find_error(registry, "folder", PluginKind::Voting),
                       "this is a directory, never opened"));
  const std::string manifest = find_error(registry, "constant_voting", PluginKind::Voting);
  EXPECT_TRUE(contains(manifest, "bearnav_constant_voting.json is not a regular file (a FIFO)"))
      << manifest;
}

TEST(Registry, ANameFoundTwiceIsReportedAndWarnedAboutWhenUsed) {
  test::TempDir dir;
  const fs::path first = copy_fixture("constant_voting", dir.path());
  std::vector<std::string> warnings;
  const PluginRegistry registry({dir.path(), kFixtures},
                                [&](const std::string& w) { warnings.push_back(w); });
  const PluginInfo& info = registry.find("constant_voting", PluginKind::Voting);
  EXPECT_EQ(info.file, first);
  EXPECT_EQ(info.shadowed, std::vector<fs::path>{kFixtures / "bearnav_constant_voting.so"});
  EXPECT_TRUE(warnings.empty());
  registry.create("constant_voting", PluginKind::Voting, nlohmann::json::object());
  registry.create("constant_voting", PluginKind::Voting, nlohmann::json::object());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(contains(warnings[0], "plugin 'constant_voting' is found more than once on the "
                                    "search path; using " + first.string() + ", ignoring " +
                                    (kFixtures / "bearnav_constant_voting.so").string()))
      << warnings[0];
}

TEST(Registry, APluginBuiltAgainstAnotherOpenCvMinorVersionIsRefused) {
  const std::string refused = find_error(PluginRegistry({kFixtures}), "old_opencv", PluginKind::Voting);
  EXPECT_TRUE(contains(refused, "built against OpenCV 4.5.1, this bearnav uses OpenCV " +
                                    std::string(CV_VERSION)))
      << refused;
  // A manifest that hides it does not help: the library's own build record is checked on load.
  test::TempDir dir;
  copy_fixture("old_opencv", dir.path(),
               [](nlohmann::json& m) { m["opencv_version"] = CV_VERSION; });
  const PluginRegistry registry({dir.path()});
  ASSERT_EQ(registry.plugins().size(), 1u);
  try {
    registry.create("old_opencv", PluginKind::Voting, nlohmann::json::object());
    FAIL();
  } catch (const Error& e) {
    EXPECT_TRUE(contains(e.what(), "bearnav_old_opencv.so: built against OpenCV 4.5.1")) << e.what();
  }
}

TEST(Registry, AManifestForAnotherAbiIsRefused) {
  test::TempDir dir;
  copy_fixture("constant_voting", dir.path(), [](nlohmann::json& m) { m["abi_version"] = 1; });
  const std::string refused =
      find_error(PluginRegistry({dir.path()}), "constant_voting", PluginKind::Voting);
  EXPECT_TRUE(contains(refused, "built for plugin ABI 1, this bearnav needs ABI " +
                                    std::to_string(kPluginAbiVersion)))
      << refused;
}

TEST(Registry, AMalformedManifestNamesTheField) {
  test::TempDir dir;
  copy_fixture("constant_voting", dir.path(), [](nlohmann::json& m) { m["kind"] = "voter"; });
  const std::string refused =
      find_error(PluginRegistry({dir.path()}), "constant_voting", PluginKind::Voting);
  EXPECT_TRUE(contains(refused, "bearnav_constant_voting.json: /kind: expected one of")) << refused;
}

TEST(Registry, APluginWithoutAManifestIsLoadedWithANotice) {
  test::TempDir dir;
  const fs::path library = copy_fixture("constant_voting", dir.path());
  fs::remove(plugin_manifest_path(library));
  std::vector<std::string> warnings;
  const PluginRegistry registry({dir.path()}, [&](const std::string& w) { warnings.push_back(w); });
  const PluginInfo& info = registry.find("constant_voting", PluginKind::Voting);
  EXPECT_TRUE(info.manifest.empty());
  EXPECT_EQ(info.summary, "always answers shift_px");
  EXPECT_FALSE(is_loaded(library));  // it was read in a child process
  registry.create("constant_voting", PluginKind::Voting, nlohmann::json::object());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(contains(warnings[0], "has no manifest bearnav_constant_voting.json")) << warnings[0];
}

TEST(Registry, AFactoryThrowingANonStandardExceptionBecomesAnError) {
  try {
    PluginRegistry({kFixtures}).create("foreign_exception", PluginKind::Robot, nlohmann::json::object());
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "plugin 'foreign_exception' failed to start: its factory threw an "
                           "exception that is not a std::exception");
  }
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
  EXPECT_EQ(registry.plugins().size(), 3u);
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
