bearnav_add_plugin(NAME replay SOURCES src/replay_backend.cpp src/replay_plugin.cpp)
target_include_directories(bearnav_plugin_replay PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(bearnav_plugin_replay PRIVATE -Wall -Wextra)
