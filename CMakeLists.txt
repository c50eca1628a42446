cmake_minimum_required(VERSION 3.25)
project(bearnav VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BEARNAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BEARNAV_BUILD_BENCHMARKS "Build the benchmark harness and micro-benchmarks" ON)
option(BEARNAV_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (clang only)" OFF)

include(GNUInstallDirs)
# One layout for the build tree and the install prefix: executables in bin/, the framework library
# in lib/, plugins in lib/bearnav/plugins, so the runtime finds plugins relative to itself in both.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(BEARNAV_PLUGIN_SUBDIR ${CMAKE_INSTALL_LIBDIR}/bearnav/plugins)
set(BEARNAV_BUILD_PLUGIN_DIR ${PROJECT_BINARY_DIR}/lib/bearnav/plugins)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d)
find_package(OpenCV QUIET COMPONENTS xfeatures2d)
set(BEARNAV_HAVE_XFEATURES2D ${OpenCV_xfeatures2d_FOUND})
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

include(framework/cmake/BearnavPlugin.cmake)

add_subdirectory(framework)

# Each plugin, robot, benchmark and test suite is a folder of its own with its own CMakeLists.txt.
function(bearnav_add_child_folders parent)
  file(GLOB children LIST_DIRECTORIES true ${parent}/*)
  list(SORT children)
  foreach(child ${children})
    if(EXISTS ${child}/CMakeLists.txt)
      add_subdirectory(${child})
    endif()
  endforeach()
endfunction()
bearnav_add_child_folders(${PROJECT_SOURCE_DIR}/plugins)
bearnav_add_child_folders(${PROJECT_SOURCE_DIR}/robots)
if(BEARNAV_BUILD_BENCHMARKS)
  bearnav_add_child_folders(${PROJECT_SOURCE_DIR}/benchmarks)
endif()

if(BEARNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bearnav/configs)
