bearnav_add_test(NAME test_surf SOURCES surf_test.cpp PLUGINS surf)
