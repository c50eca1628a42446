#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bearnav/export.hpp"

namespace bearnav {

// Typed, range-checked access to a plugin's JSON parameters. The registry has already merged the
// user's values over the plugin's defaults and rejected unknown keys, so every key a plugin
// declared is present; these readers check type and range and throw ParamError naming the key.
class BEARNAV_API Params {
 public:
  // pointer_prefix is where these values sit in the document ("/voting/params"), for messages.
  explicit Params(nlohmann::json values, std::string pointer_prefix = "");

  double number(const std::string& key) const;
  double number_in(const std::string& key, double min, double max) const;
  double positive_number(const std::string& key) const;
  double non_negative_number(const std::string& key) const;
  int integer_in(const std::string& key, int min, int max) const;
  // A non-negative integer (a count of records or bytes) up to 2^53, exact in a double.
  std::uint64_t count(const std::string& key) const;
  bool boolean(const std::string& key) const;
  std::string string(const std::string& key) const;
  std::string one_of(const std::string& key, const std::vector<std::string>& choices) const;
  const nlohmann::json& object(const std::string& key) const;
  const nlohmann::json& raw(const std::string& key) const;
  const nlohmann::json& all() const { return values_; }

 private:
  const nlohmann::json& at(const std::string& key) const;
  std::string where(const std::string& key) const;
  nlohmann::json values_;
  std::string prefix_;
};

}  // namespace bearnav
