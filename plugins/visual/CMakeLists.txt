bearnav_add_plugin(NAME visual SOURCES visual_localiser.cpp)
