#pragma once
#include <nlohmann/json.hpp>

#include "bearnav/export.hpp"

namespace bearnav {

// Implemented, beside its interface, by a plugin whose parameters name something outside the
// config whose content matters (a pattern file): a map then records what the content was, not
// only where it was, so that a repeat with the same path but other content is refused, and one
// with another path to the same content is not.
class BEARNAV_API RecordsParams {
 public:
  virtual ~RecordsParams();
  // `params`: every parameter as the plugin was created with (merged over its defaults); returns
  // what a map records and compares instead.
  virtual nlohmann::json recorded_params(nlohmann::json params) const = 0;
};

}  // namespace bearnav
