bearnav_add_test(NAME sim_tests SOURCES sim_test.cpp PLUGINS sim orb histogram odometry)
