bearnav_add_test(NAME test_frontends
  SOURCES frontend_test_util.cpp brief_test.cpp brief_pattern_test.cpp agast_test.cpp
          orb_test.cpp params_test.cpp shift_test.cpp
  PLUGINS orb agast brief histogram)
