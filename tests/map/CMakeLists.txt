bearnav_add_test(NAME map_test SOURCES map_test.cpp PLUGINS orb)
bearnav_add_test(NAME learned_map_test SOURCES learned_map_test.cpp)
