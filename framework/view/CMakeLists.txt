# The web view of teach and repeat, used by the CLI; the robot library does not depend on it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

# The page's files become string constants, so the CLI serves them without an install tree.
set(BEARNAV_VIEW_WEB_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
set(BEARNAV_VIEW_WEB_FILES ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html
    ${CMAKE_CURRENT_SOURCE_DIR}/web/view.js ${CMAKE_CURRENT_SOURCE_DIR}/web/view.css)
add_custom_command(OUTPUT ${BEARNAV_VIEW_WEB_SOURCE}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${BEARNAV_VIEW_WEB_SOURCE} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${BEARNAV_VIEW_WEB_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the web view's page")

add_library(bearnav_view STATIC src/view_model.cpp src/view_server.cpp ${BEARNAV_VIEW_WEB_SOURCE})
target_include_directories(bearnav_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bearnav_view PUBLIC bearnav PRIVATE PkgConfig::CPP_HTTPLIB)
target_compile_options(bearnav_view PRIVATE -Wall -Wextra)
set_target_properties(bearnav_view PROPERTIES POSITION_INDEPENDENT_CODE ON)
