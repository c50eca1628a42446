file(GLOB_RECURSE BEARNAV_FRAMEWORK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(bearnav SHARED ${BEARNAV_FRAMEWORK_SOURCES})
# Each matcher kernel is built for its instruction set alone and called only on CPUs that have it
# (framework/src/match/binary_index.cpp), so the library still runs on older CPUs.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(src/match/kernel_scalar.cpp PROPERTIES COMPILE_OPTIONS "-mpopcnt")
  set_source_files_properties(src/match/kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(src/match/kernel_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-mavx512vpopcntdq")
endif()
add_library(bearnav::bearnav ALIAS bearnav)
target_include_directories(bearnav PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(bearnav PRIVATE
  BOOST_DLL_USE_STD_FS
  BEARNAV_VERSION="${PROJECT_VERSION}"
  BEARNAV_PLUGIN_RELATIVE_DIR="bearnav/plugins")
target_compile_options(bearnav PRIVATE -Wall -Wextra)
# Boost.DLL serves the registry only, so users of the library never need Boost.
target_link_libraries(bearnav
  PUBLIC ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE Boost::headers Threads::Threads ${CMAKE_DL_LIBS})
target_include_directories(bearnav SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# ROS 1 bags compress chunks with bz2 or lz4; without the library those bags are refused by name.
find_package(BZip2 QUIET)
if(BZIP2_FOUND)
  target_compile_definitions(bearnav PRIVATE BEARNAV_HAVE_BZIP2)
  target_link_libraries(bearnav PRIVATE BZip2::BZip2)
endif()
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LZ4 QUIET IMPORTED_TARGET GLOBAL liblz4)
endif()
if(LZ4_FOUND)
  target_compile_definitions(bearnav PRIVATE BEARNAV_HAVE_LZ4)
  target_link_libraries(bearnav PRIVATE PkgConfig::LZ4)
endif()
message(STATUS "ROS bag chunk compression: bz2 ${BZIP2_FOUND}, lz4 ${LZ4_FOUND}")
set_target_properties(bearnav PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# libbearnav_tools: what the CLI, the benchmarks and the simulator use beside a robot's runtime
# (plots, closed-loop evaluation against ground truth, synthetic images), kept out of libbearnav.
file(GLOB BEARNAV_TOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cpp)
add_library(bearnav_tools SHARED ${BEARNAV_TOOLS_SOURCES})
add_library(bearnav::tools ALIAS bearnav_tools)
target_compile_options(bearnav_tools PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_tools PUBLIC bearnav)
set_target_properties(bearnav_tools PROPERTIES VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME tools
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_subdirectory(view)

file(GLOB BEARNAV_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(bearnav_cli ${BEARNAV_CLI_SOURCES})
set_target_properties(bearnav_cli PROPERTIES OUTPUT_NAME bearnav)
target_compile_options(bearnav_cli PRIVATE -Wall -Wextra)
target_compile_definitions(bearnav_cli PRIVATE BEARNAV_CLI_VERSION="${PROJECT_VERSION}")
target_link_libraries(bearnav_cli PRIVATE bearnav bearnav_tools bearnav_view)

# Writes a plugin's manifest after it is linked (bearnav_add_plugin). It lives beside the plugins,
# not in bin/, since it is a build step rather than a command.
add_executable(bearnav_plugin_manifest sdk/plugin_manifest.cpp)
add_executable(bearnav::plugin_manifest ALIAS bearnav_plugin_manifest)
target_compile_options(bearnav_plugin_manifest PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_plugin_manifest PRIVATE bearnav)
set_target_properties(bearnav_plugin_manifest PROPERTIES
  OUTPUT_NAME bearnav-plugin-manifest EXPORT_NAME plugin_manifest
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/bearnav
  INSTALL_RPATH "$ORIGIN/..")

# The runtime (library and CLI) and the SDK (headers, the manifest tool, the plugin helper and a
# CMake package) install as separate components, packaged as bearnav and bearnav-dev.
install(TARGETS bearnav bearnav_tools EXPORT bearnavTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT sdk)
install(TARGETS bearnav_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(TARGETS bearnav_plugin_manifest EXPORT bearnavTargets
  RUNTIME DESTINATION ${CMAKE_INSTALL_LIBDIR}/bearnav COMPONENT sdk)
install(DIRECTORY include/bearnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT sdk)
install(EXPORT bearnavTargets NAMESPACE bearnav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bearnav
  COMPONENT sdk)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/bearnavConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/bearnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bearnav)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bearnavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bearnavConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/bearnavConfigVersion.cmake
              cmake/BearnavPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bearnav COMPONENT sdk)
