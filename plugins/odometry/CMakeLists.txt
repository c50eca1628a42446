bearnav_add_plugin(NAME odometry SOURCES odometry_localiser.cpp)
