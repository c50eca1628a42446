#pragma once
// Running the bearnav CLI from a test and checking its user errors.
#include <algorithm>
#include <string>

#include "test_support.hpp"

namespace bearnav::test {

struct Outcome {
  int status;
  std::string output;
};

// A command that hangs (on a FIFO, say) is cut off after 60 s and fails its test, not the suite.
inline Outcome bearnav(const std::string& arguments) {
  Outcome outcome;
  outcome.status =
      run_command("timeout 60 " + (bin_dir() / "bearnav").string() + " " + arguments,
                  &outcome.output);
  return outcome;
}

// A user error: non-zero exit and exactly one line that says what is wrong and where.
inline void expect_one_line_error(const Outcome& outcome, const std::string& expected_part) {
  EXPECT_NE(outcome.status, 0) << outcome.output;
  EXPECT_NE(outcome.status, 124) << "timed out: " << outcome.output;
  EXPECT_EQ(std::count(outcome.output.begin(), outcome.output.end(), '\n'), 1) << outcome.output;
  EXPECT_NE(outcome.output.find(expected_part), std::string::npos) << outcome.output;
}

}  // namespace bearnav::test
