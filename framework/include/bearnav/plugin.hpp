#pragma once
#include <nlohmann/json.hpp>
#include <opencv2/core/version.hpp>

#include "bearnav/export.hpp"

namespace bearnav {

// Raised whenever the layout of PluginDescriptor, of any plugin interface or of a framework class
// a plugin uses changes (7: a Localisation says how far to the side of the taught path the view
// placed the robot). A plugin built against
// another value is refused at load time instead of crashing later. Types of other libraries
// cross the boundary too (cv::Mat, nlohmann::json, std::string), so PluginBuild records their
// versions as the plugin saw them at compile time.
inline constexpr int kPluginAbiVersion = 7;

enum class PluginKind { Feature, Voting, Robot, Localiser };
BEARNAV_API const char* to_string(PluginKind kind);

// Root of every plugin object, so the host can delete and dynamic_cast what a factory returns.
class BEARNAV_API Plugin {
 public:
  virtual ~Plugin();
};

// The one symbol a plugin shared object exports. abi_version comes first so that the host can read
// it before trusting the rest of the layout.
struct PluginDescriptor {
  int abi_version;
  const char* name;
  PluginKind kind;
  const char* version;
  const char* summary;
  const char* default_params_json;  // a JSON object; // comments document the parameters
  // Receives the user's parameters merged over the defaults; throws ParamError on a bad value.
  Plugin* (*create)(const nlohmann::json& params);
  // A JSON array naming the parameters that may differ between the teach and the repeat without
  // changing what a descriptor means (a feature count, a detection threshold); every other
  // parameter must be equal for a map to be repeated. nullptr: none may differ.
  const char* tunable_params = nullptr;
};

// What the plugin was compiled against, filled in by BEARNAV_EXPORT_PLUGIN in the plugin's own
// translation unit, so the host can refuse a plugin built with an incompatible library.
struct PluginBuild {
  int abi_version;
  const char* opencv_version;  // CV_VERSION
  int json_major;
  int json_minor;
  int json_patch;
};

inline constexpr const char* kPluginDescriptorSymbol = "bearnav_plugin_descriptor";
inline constexpr const char* kPluginBuildSymbol = "bearnav_plugin_build";

}  // namespace bearnav

// Use once per plugin, at namespace scope, after defining a PluginDescriptor object.
#define BEARNAV_EXPORT_PLUGIN(descriptor_object)                                             \
  extern "C" __attribute__((visibility("default"))) const ::bearnav::PluginDescriptor*      \
      bearnav_plugin_descriptor() {                                                          \
    return &(descriptor_object);                                                             \
  }                                                                                          \
  extern "C" __attribute__((visibility("default"))) const ::bearnav::PluginBuild*           \
      bearnav_plugin_build() {                                                               \
    static const ::bearnav::PluginBuild build{                                               \
        ::bearnav::kPluginAbiVersion, CV_VERSION, NLOHMANN_JSON_VERSION_MAJOR,               \
        NLOHMANN_JSON_VERSION_MINOR, NLOHMANN_JSON_VERSION_PATCH};                           \
    return &build;                                                                           \
  }
