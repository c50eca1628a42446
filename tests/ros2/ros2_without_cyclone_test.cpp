#include <gtest/gtest.h>

TEST(Ros2Robot, NeedsCycloneDds) {
  GTEST_SKIP() << "Cyclone DDS was not found at configure time, so the ros2 robot plugin was not "
                  "built (apt-get install cyclonedds-dev cyclonedds-tools, then re-run cmake)";
}
