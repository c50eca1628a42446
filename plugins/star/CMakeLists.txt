bearnav_add_plugin(NAME star SOURCES star_detector.cpp)
