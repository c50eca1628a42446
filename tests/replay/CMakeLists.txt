bearnav_add_test(NAME replay_test SOURCES replay_test.cpp PLUGINS replay orb histogram odometry)
