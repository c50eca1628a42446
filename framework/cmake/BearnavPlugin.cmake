# bearnav_add_plugin(NAME <name> SOURCES <files...> [LIBRARIES <targets...>]
#                    [OUTPUT_DIRECTORY <dir>] [NO_INSTALL])
# Builds a plugin as a MODULE library named bearnav_<name>.so with hidden visibility, linked to the
# framework, and writes its manifest bearnav_<name>.json beside it (bearnav-plugin-manifest loads
# the fresh plugin once, in a child process), so that bearnav lists and checks plugins without
# opening them. Used by the project's own plugins and, through find_package(bearnav), by plugins
# built out of tree.
#
# Where it installs: the project's own plugins into lib/bearnav/plugins of the install prefix (as
# the component plugin-<name>, one Debian package each); a plugin built against an installed SDK
# into that SDK's plugin folder (BEARNAV_INSTALLED_PLUGIN_DIR), where its bearnav looks, unless
# BEARNAV_PLUGIN_INSTALL_DIR names another folder (relative to the install prefix, or absolute);
# then add that folder to BEARNAV_PLUGIN_PATH when running bearnav.
function(bearnav_add_plugin)
  cmake_parse_arguments(ARG "NO_INSTALL" "NAME;OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "bearnav_add_plugin needs NAME and SOURCES")
  endif()
  set(target bearnav_plugin_${ARG_NAME})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE bearnav::bearnav ${ARG_LIBRARIES})
  if(ARG_OUTPUT_DIRECTORY)
    set(output_dir ${ARG_OUTPUT_DIRECTORY})
  elseif(DEFINED BEARNAV_BUILD_PLUGIN_DIR)
    set(output_dir ${BEARNAV_BUILD_PLUGIN_DIR})
  else()
    set(output_dir ${CMAKE_BINARY_DIR}/plugins)
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    OUTPUT_NAME bearnav_${ARG_NAME}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${output_dir}
    # lib/bearnav/plugins -> lib, where the framework library is, in any prefix or bundle
    INSTALL_RPATH "$ORIGIN/../..")

  set(manifest ${output_dir}/bearnav_${ARG_NAME}.json)
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND bearnav::plugin_manifest $<TARGET_FILE:${target}>
    COMMENT "Writing the manifest of plugin ${ARG_NAME}"
    VERBATIM)
  get_target_property(manifest_tool bearnav::plugin_manifest ALIASED_TARGET)
  if(manifest_tool)
    add_dependencies(${target} ${manifest_tool})
  endif()

  if(ARG_NO_INSTALL)
    return()
  endif()
  if(DEFINED BEARNAV_PLUGIN_INSTALL_DIR)
    set(destination ${BEARNAV_PLUGIN_INSTALL_DIR})
  elseif(DEFINED BEARNAV_INSTALLED_PLUGIN_DIR)
    set(destination ${BEARNAV_INSTALLED_PLUGIN_DIR})
  else()
    set(destination ${BEARNAV_PLUGIN_SUBDIR})
    set_property(GLOBAL APPEND PROPERTY BEARNAV_BUILT_PLUGINS ${ARG_NAME})
  endif()
  install(TARGETS ${target} LIBRARY DESTINATION ${destination} COMPONENT plugin-${ARG_NAME})
  install(FILES ${manifest} DESTINATION ${destination} COMPONENT plugin-${ARG_NAME})
endfunction()
