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

# bearnav_plugins_missing(<variable> <plugins...>): those of the plugins that this build does not
# build (BEARNAV_PLUGINS chose a subset, or a folder lacked a dependency).
function(bearnav_plugins_missing variable)
  get_property(built GLOBAL PROPERTY BEARNAV_BUILT_PLUGINS)
  set(missing "")
  foreach(plugin ${ARGN})
    if(NOT plugin IN_LIST built)
      list(APPEND missing ${plugin})
    endif()
  endforeach()
  set(${variable} ${missing} PARENT_SCOPE)
endfunction()

# bearnav_add_test(NAME <name> SOURCES <files...> [LIBRARIES <targets...>] [PLUGINS <names...>])
# A suite that creates plugins by name depends on them, and is left out, saying so, when one of
# them is not built.
function(bearnav_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBRARIES;PLUGINS" ${ARGN})
  bearnav_plugins_missing(missing ${ARG_PLUGINS})
  if(missing)
    message(STATUS "tests: ${ARG_NAME} left out; it needs plugins this build does not build: ${missing}")
    return()
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  foreach(plugin ${ARG_PLUGINS})
    add_dependencies(${ARG_NAME} bearnav_plugin_${plugin})
  endforeach()
  target_link_libraries(${ARG_NAME} PRIVATE bearnav_test_support GTest::gtest_main ${ARG_LIBRARIES})
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

bearnav_add_child_folders(${CMAKE_CURRENT_SOURCE_DIR})
