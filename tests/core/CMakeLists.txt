# Plugins that exist only to exercise the registry's failure modes. They live outside the plugin
# folder so that `bearnav plugins` never sees them.
set(FIXTURE_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixture_plugins)
foreach(fixture not_a_plugin wrong_abi throwing_factory constant_voting)
  add_library(bearnav_fixture_${fixture} MODULE fixture_plugins/${fixture}.cpp)
  target_link_libraries(bearnav_fixture_${fixture} PRIVATE bearnav)
  set_target_properties(bearnav_fixture_${fixture} PROPERTIES
    PREFIX "" OUTPUT_NAME bearnav_${fixture}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${FIXTURE_PLUGIN_DIR})
endforeach()

bearnav_add_test(NAME core_tests SOURCES
  config_test.cpp registry_test.cpp histogram_voting_test.cpp matching_test.cpp matcher_paths_test.cpp
  align_test.cpp cli_test.cpp synthetic_test.cpp bad_input_test.cpp)
target_compile_definitions(core_tests PRIVATE BEARNAV_FIXTURE_PLUGIN_DIR="${FIXTURE_PLUGIN_DIR}")
add_dependencies(core_tests bearnav_cli
  bearnav_fixture_not_a_plugin bearnav_fixture_wrong_abi bearnav_fixture_throwing_factory
  bearnav_fixture_constant_voting)
