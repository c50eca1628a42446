#include <gtest/gtest.h>

TEST(Ros2FastDds, NeedsFastDds) {
  GTEST_SKIP() << "eProsima Fast DDS was not found at configure time, so the ros2 robot's interop "
                  "test against a Fast DDS robot was not built (apt-get install libfastrtps-dev "
                  "libfastcdr-dev, then re-run cmake)";
}
