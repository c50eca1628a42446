bearnav_add_plugin(NAME histogram SOURCES histogram_voting.cpp)
