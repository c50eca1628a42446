#include "bearnav/params.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"

namespace bearnav {
namespace {

std::string shown(const nlohmann::json& value) {
  std::string text = value.dump();
  return text.size() > 60 ? text.substr(0, 57) + "..." : text;
}

std::string number_text(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

Params::Params(nlohmann::json values, std::string pointer_prefix)
    : values_(std::move(values)), prefix_(std::move(pointer_prefix)) {}

std::string Params::where(const std::string& key) const { return prefix_ + "/" + key; }

const nlohmann::json& Params::at(const std::string& key) const {
  if (!values_.is_object() || !values_.contains(key))
    throw ParamError(where(key), "missing; this parameter is required");
  return values_.at(key);
}

const nlohmann::json& Params::raw(const std::string& key) const { return at(key); }

double Params::number(const std::string& key) const {
  const auto& v = at(key);
  if (!v.is_number()) throw ParamError(where(key), "expected a number, got " + shown(v));
  return v.get<double>();
}

double Params::number_in(const std::string& key, double min, double max) const {
  const auto& v = at(key);
  const std::string expected =
      "expected a number in [" + number_text(min) + ", " + number_text(max) + "]";
  if (!v.is_number() || v.get<double>() < min || v.get<double>() > max)
    throw ParamError(where(key), expected + ", got " + shown(v));
  return v.get<double>();
}

double Params::positive_number(const std::string& key) const {
  const auto& v = at(key);
  if (!v.is_number() || !(v.get<double>() > 0) || !std::isfinite(v.get<double>()))
    throw ParamError(where(key), "expected a number > 0, got " + shown(v));
  return v.get<double>();
}

double Params::non_negative_number(const std::string& key) const {
  const auto& v = at(key);
  if (!v.is_number() || !(v.get<double>() >= 0) || !std::isfinite(v.get<double>()))
    throw ParamError(where(key), "expected a number >= 0, got " + shown(v));
  return v.get<double>();
}

int Params::integer_in(const std::string& key, int min, int max) const {
  const auto& v = at(key);
  const std::string expected =
      "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!v.is_number_integer() || v.get<long long>() < min || v.get<long long>() > max)
    throw ParamError(where(key), expected + ", got " + shown(v));
  return v.get<int>();
}

std::uint64_t Params::count(const std::string& key) const {
  constexpr std::uint64_t kMax = std::uint64_t(1) << 53;
  const auto& v = at(key);
  if (!v.is_number_unsigned() || v.get<std::uint64_t>() > kMax)
    throw ParamError(where(key), "expected an integer in [0, 2^53], got " + shown(v));
  return v.get<std::uint64_t>();
}

const nlohmann::json& Params::object(const std::string& key) const {
  const auto& v = at(key);
  if (!v.is_object()) throw ParamError(where(key), "expected an object, got " + shown(v));
  return v;
}

bool Params::boolean(const std::string& key) const {
  const auto& v = at(key);
  if (!v.is_boolean()) throw ParamError(where(key), "expected true or false, got " + shown(v));
  return v.get<bool>();
}

std::string Params::string(const std::string& key) const {
  const auto& v = at(key);
  if (!v.is_string()) throw ParamError(where(key), "expected a string, got " + shown(v));
  return v.get<std::string>();
}

std::string Params::one_of(const std::string& key, const std::vector<std::string>& choices) const {
  const auto& v = at(key);
  if (v.is_string() && std::find(choices.begin(), choices.end(), v.get<std::string>()) != choices.end())
    return v.get<std::string>();
  throw ParamError(where(key),
                   "expected one of \"" + join(choices, "\", \"") + "\", got " + shown(v));
}

}  // namespace bearnav
