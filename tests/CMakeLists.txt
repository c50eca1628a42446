find_package(GTest REQUIRED)
include(GoogleTest)

# Real recorded data lives beside the repository; tests that need it skip when it is absent.
get_filename_component(BEARNAV_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)

add_library(bearnav_test_support STATIC support/test_support.cpp support/test_robot.cpp)
target_include_directories(bearnav_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(bearnav_test_support PUBLIC bearnav bearnav_tools GTest::gtest)
target_compile_definitions(bearnav_test_support PUBLIC
  BEARNAV_SHARED_DIR="${BEARNAV_SHARED_DIR}"
  BEARNAV_TEST_PLUGIN_DIR="${BEARNAV_BUILD_PLUGIN_DIR}"
  BEARNAV_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
  BEARNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# bearnav_tests_can_run(<variable> <test> <plugins...>): whether this build builds all of the
# plugins (BEARNAV_PLUGINS may choose a subset, a folder may lack a dependency); says so if not.
function(bearnav_tests_can_run variable test)
  get_property(built GLOBAL PROPERTY BEARNAV_BUILT_PLUGINS)
  set(missing "")
  foreach(plugin ${ARGN})
    if(NOT plugin IN_LIST built)
      list(APPEND missing ${plugin})
    endif()
  endforeach()
  if(missing)
    message(STATUS "tests: ${test} left out; it needs plugins this build does not build: ${missing}")
    set(${variable} FALSE PARENT_SCOPE)
  else()
    set(${variable} TRUE PARENT_SCOPE)
  endif()
endfunction()

# bearnav_add_test(NAME <name> [SERIAL] SOURCES <files...> [LIBRARIES <targets...>] [PLUGINS <names...>])
# A suite that creates plugins by name depends on them, and is left out when one is not built.
function(bearnav_add_test)
  cmake_parse_arguments(ARG "SERIAL" "NAME" "SOURCES;LIBRARIES;PLUGINS" ${ARGN})
  bearnav_tests_can_run(can_run ${ARG_NAME} ${ARG_PLUGINS})
  if(NOT can_run)
    return()
  endif()
  # SERIAL: the test drives a robot over loopback in real time, which a loaded machine (ctest -j2
  # under the sanitizers) can starve past its sensor and stall timeouts.
  set(serial)
  if(ARG_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  foreach(plugin ${ARG_PLUGINS})
    add_dependencies(${ARG_NAME} bearnav_plugin_${plugin})
  endforeach()
  target_link_libraries(${ARG_NAME} PRIVATE bearnav_test_support GTest::gtest_main ${ARG_LIBRARIES})
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ${serial})
endfunction()

# bearnav_add_script_test(NAME <name> SCRIPT <file.sh> [PLUGINS <names...>]): a bash script run
# with the build and source folders as its arguments.
function(bearnav_add_script_test)
  cmake_parse_arguments(ARG "" "NAME;SCRIPT" "PLUGINS" ${ARGN})
  bearnav_tests_can_run(can_run ${ARG_NAME} ${ARG_PLUGINS})
  if(NOT can_run)
    return()
  endif()
  add_test(NAME ${ARG_NAME}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_SCRIPT} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(${ARG_NAME} PROPERTIES TIMEOUT 300)
endfunction()

bearnav_add_child_folders(${CMAKE_CURRENT_SOURCE_DIR})
