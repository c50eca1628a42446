bearnav_add_test(NAME sim_tests SOURCES sim_test.cpp)
# The tests load the plugin by name, so it must be built first.
add_dependencies(sim_tests bearnav_plugin_sim)
