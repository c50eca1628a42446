#pragma once
#include <nlohmann/json.hpp>

#include "bearnav/export.hpp"

namespace bearnav {

// Raised whenever the layout of PluginDescriptor or of any plugin interface changes. A plugin built
// against another value is refused at load time instead of crashing later.
inline constexpr int kPluginAbiVersion = 1;

enum class PluginKind { Feature, Voting, Robot };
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
};

inline constexpr const char* kPluginDescriptorSymbol = "bearnav_plugin_descriptor";

}  // namespace bearnav

// Use once per plugin, at namespace scope, after defining a PluginDescriptor object.
#define BEARNAV_EXPORT_PLUGIN(descriptor_object)                                             \
  extern "C" __attribute__((visibility("default"))) const ::bearnav::PluginDescriptor*      \
      bearnav_plugin_descriptor() {                                                          \
    return &(descriptor_object);                                                             \
  }
