find_package(GTest REQUIRED)
include(GoogleTest)

# Real recorded data lives beside the repository; tests that need it skip when it is absent.
get_filename_component(BEARNAV_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

add_library(bearnav_test_support STATIC support/test_support.cpp)
target_include_directories(bearnav_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(bearnav_test_support PUBLIC bearnav GTest::gtest)
target_compile_definitions(bearnav_test_support PUBLIC
  BEARNAV_SHARED_DIR="${BEARNAV_SHARED_DIR}"
  BEARNAV_TEST_PLUGIN_DIR="${BEARNAV_BUILD_PLUGIN_DIR}"
  BEARNAV_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
  BEARNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# bearnav_add_test(NAME <name> SOURCES <files...> [LIBRARIES <targets...>])
function(bearnav_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE bearnav_test_support GTest::gtest_main ${ARG_LIBRARIES})
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

bearnav_add_child_folders(${CMAKE_CURRENT_SOURCE_DIR})
