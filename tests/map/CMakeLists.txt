bearnav_add_test(NAME map_test SOURCES map_test.cpp PLUGINS orb)
