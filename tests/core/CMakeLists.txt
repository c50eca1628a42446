# Plugins that exist only to exercise the registry's failure modes. They live outside the plugin
# folder so that `bearnav plugins` never sees them.
set(FIXTURE_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixture_plugins)
# Built like any plugin, manifest included.
set(FIXTURES_WITH_MANIFEST throwing_factory constant_voting foreign_exception old_opencv)
foreach(fixture ${FIXTURES_WITH_MANIFEST})
  bearnav_add_plugin(NAME ${fixture} SOURCES fixture_plugins/${fixture}.cpp
    OUTPUT_DIRECTORY ${FIXTURE_PLUGIN_DIR} NO_INSTALL)
endforeach()
# No manifest can be written for these, so the registry has to load them (in a child process) to
# learn what they are.
set(FIXTURES_WITHOUT_MANIFEST not_a_plugin wrong_abi crash_at_load)
foreach(fixture ${FIXTURES_WITHOUT_MANIFEST})
  add_library(bearnav_fixture_${fixture} MODULE fixture_plugins/${fixture}.cpp)
  target_link_libraries(bearnav_fixture_${fixture} PRIVATE bearnav)
  set_target_properties(bearnav_fixture_${fixture} PROPERTIES
    PREFIX "" OUTPUT_NAME bearnav_${fixture}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${FIXTURE_PLUGIN_DIR})
endforeach()

bearnav_add_test(NAME core_tests SOURCES
  config_test.cpp registry_test.cpp histogram_voting_test.cpp matching_test.cpp matcher_paths_test.cpp
  align_test.cpp cli_test.cpp synthetic_test.cpp bad_input_test.cpp
  PLUGINS orb agast brief histogram)
if(NOT TARGET core_tests)
  return()
endif()
target_compile_definitions(core_tests PRIVATE BEARNAV_FIXTURE_PLUGIN_DIR="${FIXTURE_PLUGIN_DIR}")
add_dependencies(core_tests bearnav_cli)
foreach(fixture ${FIXTURES_WITH_MANIFEST})
  add_dependencies(core_tests bearnav_plugin_${fixture})
endforeach()
foreach(fixture ${FIXTURES_WITHOUT_MANIFEST})
  add_dependencies(core_tests bearnav_fixture_${fixture})
endforeach()
