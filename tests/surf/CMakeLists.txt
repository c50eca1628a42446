bearnav_add_test(NAME test_surf SOURCES surf_test.cpp)
add_dependencies(test_surf bearnav_plugin_surf)
