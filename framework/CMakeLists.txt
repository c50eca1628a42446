file(GLOB_RECURSE BEARNAV_FRAMEWORK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(bearnav SHARED ${BEARNAV_FRAMEWORK_SOURCES})
add_library(bearnav::bearnav ALIAS bearnav)
target_include_directories(bearnav PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(bearnav
  PUBLIC BOOST_DLL_USE_STD_FS
  PRIVATE BEARNAV_VERSION="${PROJECT_VERSION}"
          BEARNAV_PLUGIN_RELATIVE_DIR="bearnav/plugins")
target_compile_options(bearnav PRIVATE -Wall -Wextra)
target_link_libraries(bearnav
  PUBLIC ${OpenCV_LIBS} nlohmann_json::nlohmann_json Boost::headers Eigen3::Eigen Threads::Threads
         ${CMAKE_DL_LIBS})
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

file(GLOB BEARNAV_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(bearnav_cli ${BEARNAV_CLI_SOURCES})
set_target_properties(bearnav_cli PROPERTIES OUTPUT_NAME bearnav)
target_compile_options(bearnav_cli PRIVATE -Wall -Wextra)
target_compile_definitions(bearnav_cli PRIVATE BEARNAV_CLI_VERSION="${PROJECT_VERSION}")
target_link_libraries(bearnav_cli PRIVATE bearnav)

# The SDK: headers, library, CLI, the plugin helper and a CMake package.
install(TARGETS bearnav bearnav_cli EXPORT bearnavTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/bearnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT bearnavTargets NAMESPACE bearnav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bearnav)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/bearnavConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/bearnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bearnav)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bearnavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bearnavConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/bearnavConfigVersion.cmake
              cmake/BearnavPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bearnav)
