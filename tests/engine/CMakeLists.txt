bearnav_add_test(NAME engine_test SOURCES fake_robot.cpp teach_test.cpp repeat_test.cpp safety_test.cpp
  PLUGINS orb agast brief histogram sim odometry visual)
bearnav_add_test(NAME closed_loop_test SOURCES closed_loop_test.cpp PLUGINS sim orb histogram odometry)
bearnav_add_test(NAME learning_test SOURCES learning_test.cpp PLUGINS sim orb histogram odometry)
