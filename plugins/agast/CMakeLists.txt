bearnav_add_plugin(NAME agast SOURCES agast_detector.cpp)
