bearnav_add_test(NAME sim_tests SOURCES sim_test.cpp)
# The tests load the plugins by name (the taught map needs a frontend), so they must be built first.
add_dependencies(sim_tests bearnav_plugin_sim bearnav_plugin_orb bearnav_plugin_histogram)
