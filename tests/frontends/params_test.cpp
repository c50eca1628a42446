#include <gtest/gtest.h>

#include "bearnav/error.hpp"
#include "frontend_test_util.hpp"

namespace bearnav::test {
namespace {

void expect_param_error(const std::string& plugin, const nlohmann::json& params,
                        const std::string& pointer) {
  try {
    make_frontend(plugin, params);
    ADD_FAILURE() << plugin << " accepted " << params.dump();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.pointer(), pointer) << e.what();
  }
}

TEST(Brief, RejectsBadParametersNamingTheKey) {
  expect_param_error("brief", {{"bytes", 20}}, "/bytes");
  expect_param_error("brief", {{"bytes", 128}}, "/bytes");
  expect_param_error("brief", {{"smoothing_size", 8}}, "/smoothing_size");
  expect_param_error("brief", {{"patch_size", 2}}, "/patch_size");
}

TEST(Agast, RejectsBadParametersNamingTheKey) {
  expect_param_error("agast", {{"threshold", -1}}, "/threshold");
  expect_param_error("agast", {{"type", "fast_9_16"}}, "/type");
  expect_param_error("agast", {{"max_features", -3}}, "/max_features");
  expect_param_error("agast", {{"nonmax", 1}}, "/nonmax");
}

TEST(Orb, RejectsBadParametersNamingTheKey) {
  expect_param_error("orb", {{"score", "shi_tomasi"}}, "/score");
  expect_param_error("orb", {{"scale_factor", 1.0}}, "/scale_factor");
  expect_param_error("orb", {{"levels", 0}}, "/levels");
  expect_param_error("orb", {{"max_features", 0}}, "/max_features");
}

}  // namespace
}  // namespace bearnav::test
