# libFuzzer harnesses. They need clang (-fsanitize=fuzzer); .ci/sanitize builds them with
# -DBEARNAV_BUILD_FUZZERS=ON beside AddressSanitizer and UndefinedBehaviorSanitizer.
if(NOT BEARNAV_BUILD_FUZZERS)
  return()
endif()

# bearnav_add_fuzzer(NAME <name> SOURCES <files...> [LIBRARIES <targets...>])
# ctest replays every committed input of corpus/<name> (the seeds and each crash found so far).
function(bearnav_add_fuzzer)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_compile_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer)
  target_link_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${ARG_NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${ARG_NAME} PRIVATE bearnav ${ARG_LIBRARIES})
  add_test(NAME ${ARG_NAME}_corpus
           COMMAND ${ARG_NAME} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${ARG_NAME})
endfunction()

bearnav_add_fuzzer(NAME fuzz_config SOURCES fuzz_config.cpp)
target_compile_definitions(fuzz_config PRIVATE BEARNAV_FUZZ_PLUGIN_DIR="${BEARNAV_BUILD_PLUGIN_DIR}")
add_dependencies(fuzz_config bearnav_plugin_orb bearnav_plugin_agast bearnav_plugin_brief
  bearnav_plugin_surf bearnav_plugin_histogram)

bearnav_add_fuzzer(NAME fuzz_map SOURCES fuzz_map.cpp)

bearnav_add_fuzzer(NAME fuzz_pairs_csv SOURCES fuzz_pairs_csv.cpp
  ${PROJECT_SOURCE_DIR}/benchmarks/harness/dataset.cpp LIBRARIES bearnav_tools)
target_include_directories(fuzz_pairs_csv PRIVATE ${PROJECT_SOURCE_DIR}/benchmarks/harness)

bearnav_add_fuzzer(NAME fuzz_ros_image SOURCES fuzz_ros_image.cpp)
