# bearnav_add_plugin(NAME <name> SOURCES <files...> [LIBRARIES <targets...>])
# Builds a plugin as a MODULE library named bearnav_<name>.so with hidden visibility, linked to the
# framework, placed where the runtime looks for plugins, and installed there. Used by the project's
# own plugins and, through find_package(bearnav), by plugins built out of tree.
function(bearnav_add_plugin)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "bearnav_add_plugin needs NAME and SOURCES")
  endif()
  set(target bearnav_plugin_${ARG_NAME})
  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET bearnav::bearnav)
    target_link_libraries(${target} PRIVATE bearnav::bearnav ${ARG_LIBRARIES})
  else()
    target_link_libraries(${target} PRIVATE bearnav ${ARG_LIBRARIES})
  endif()
  if(NOT DEFINED BEARNAV_BUILD_PLUGIN_DIR)
    set(BEARNAV_BUILD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    OUTPUT_NAME bearnav_${ARG_NAME}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${BEARNAV_BUILD_PLUGIN_DIR})
  if(DEFINED BEARNAV_PLUGIN_SUBDIR)
    install(TARGETS ${target} LIBRARY DESTINATION ${BEARNAV_PLUGIN_SUBDIR})
  endif()
endfunction()
