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
# The build tree finds its own libraries relative to itself too, so a copied build (a deployed
# bundle) never reaches back into the build machine's folders.
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d)
find_package(OpenCV QUIET COMPONENTS xfeatures2d)
set(BEARNAV_HAVE_XFEATURES2D ${OpenCV_xfeatures2d_FOUND})
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)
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

# Plugins and robot backends: every folder found, or those that BEARNAV_PLUGINS names (a folder's
# name is its plugin's name).
set(BEARNAV_PLUGINS "" CACHE STRING
  "Plugins to build, by folder name in plugins/ and robots/ (e.g. \"orb;histogram;sim\"); empty: all found")
file(GLOB plugin_folders LIST_DIRECTORIES true
  ${PROJECT_SOURCE_DIR}/plugins/*/CMakeLists.txt ${PROJECT_SOURCE_DIR}/robots/*/CMakeLists.txt)
set(available_plugins "")
foreach(file ${plugin_folders})
  get_filename_component(folder ${file} DIRECTORY)
  get_filename_component(name ${folder} NAME)
  list(APPEND available_plugins ${name})
  set(plugin_folder_${name} ${folder})
endforeach()
list(SORT available_plugins)
set(chosen_plugins ${BEARNAV_PLUGINS})
if(NOT chosen_plugins)
  set(chosen_plugins ${available_plugins})
endif()
foreach(name ${chosen_plugins})
  if(NOT name IN_LIST available_plugins)
    string(REPLACE ";" ", " available_text "${available_plugins}")
    message(FATAL_ERROR "BEARNAV_PLUGINS: no plugin folder named '${name}' in plugins/ or "
                        "robots/; available: ${available_text}")
  endif()
  add_subdirectory(${plugin_folder_${name}})
endforeach()
get_property(built_plugins GLOBAL PROPERTY BEARNAV_BUILT_PLUGINS)
foreach(name ${BEARNAV_PLUGINS})
  if(NOT name IN_LIST built_plugins)
    message(FATAL_ERROR "BEARNAV_PLUGINS names '${name}', but its folder did not build it (see "
                        "its message above: a dependency is missing)")
  endif()
endforeach()
string(REPLACE ";" ", " built_text "${built_plugins}")
message(STATUS "plugins built: ${built_text}")
if(BEARNAV_BUILD_BENCHMARKS)
  # what benchmarks install goes into the bearnav-benchmarks package
  set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME benchmarks)
  bearnav_add_child_folders(${PROJECT_SOURCE_DIR}/benchmarks)
  unset(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME)
endif()

if(BEARNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bearnav/configs COMPONENT runtime)
include(framework/cmake/BearnavPackages.cmake)
