# The installed SDK's bearnav aligns with its default config, so the shipped orb and histogram
# must be there.
bearnav_plugins_missing(missing orb histogram)
if(missing)
  message(STATUS "tests: sdk.out_of_tree_plugin left out; it needs plugins this build does not build: ${missing}")
  return()
endif()
add_test(NAME sdk.out_of_tree_plugin
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sdk_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sdk.out_of_tree_plugin PROPERTIES TIMEOUT 300)
