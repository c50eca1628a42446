bearnav_add_plugin(NAME brief SOURCES brief_descriptor.cpp)

# The shipped patterns (patterns/NAME.json, trained by `bearnav train-descriptor`) are compiled
# into the plugin, so that a pattern named in a config travels with the plugin's one file (into a
# deployed bundle too) and cannot go missing beside it.
file(GLOB brief_pattern_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/patterns/*.json)
list(SORT brief_pattern_files)
set(brief_pattern_entries "")
foreach(file ${brief_pattern_files})
  get_filename_component(name ${file} NAME_WE)
  file(READ ${file} text)
  string(APPEND brief_pattern_entries "{\"${name}\", R\"pattern(${text})pattern\"},\n")
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${brief_pattern_files})
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/shipped_patterns.inc
     CONTENT "${brief_pattern_entries}" @ONLY)
target_include_directories(bearnav_plugin_brief PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
install(FILES ${brief_pattern_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/bearnav/brief-patterns
        COMPONENT plugin-brief)
