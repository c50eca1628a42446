bearnav_add_test(NAME localiser_test SOURCES localiser_test.cpp PLUGINS sim orb agast brief histogram odometry visual)
