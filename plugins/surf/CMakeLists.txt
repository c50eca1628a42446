# The algorithm (surf.cpp) is kept apart from the plugin glue so tests can build it in directly.
bearnav_add_plugin(NAME surf SOURCES surf_plugin.cpp surf.cpp)
