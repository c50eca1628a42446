bearnav_add_plugin(NAME brief SOURCES brief_descriptor.cpp brief_pattern.cpp)
