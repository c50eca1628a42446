bearnav_add_plugin(NAME orb SOURCES orb_frontend.cpp)
