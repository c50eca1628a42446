# `bearnav frontend-timing` runs this executable git-style. It creates every frontend by name
# through the plugin registry, so it links the framework only; plugins not built are skipped.
add_executable(bearnav_frontend_timing frontend_timing.cpp)
set_target_properties(bearnav_frontend_timing PROPERTIES OUTPUT_NAME bearnav-frontend-timing)
target_compile_options(bearnav_frontend_timing PRIVATE -Wall -Wextra)
target_link_libraries(bearnav_frontend_timing PRIVATE bearnav::bearnav bearnav::tools)
install(TARGETS bearnav_frontend_timing RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
