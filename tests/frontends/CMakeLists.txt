# The pattern test compiles the BRIEF pattern generator in directly: its exact output is what
# makes stored maps portable between machines, and the plugin's shared object does not export it.
bearnav_add_test(NAME test_frontends
  SOURCES frontend_test_util.cpp brief_test.cpp brief_pattern_test.cpp agast_test.cpp
          orb_test.cpp params_test.cpp shift_test.cpp ${PROJECT_SOURCE_DIR}/plugins/brief/brief_pattern.cpp
  PLUGINS orb agast brief histogram)
if(TARGET test_frontends)
  target_include_directories(test_frontends PRIVATE ${PROJECT_SOURCE_DIR}/plugins/brief)
endif()
