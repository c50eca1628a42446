# A plugin written outside the bearnav tree, built only against the installed SDK.
cmake_minimum_required(VERSION 3.25)
project(bearnav_example_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(bearnav REQUIRED)
bearnav_add_plugin(NAME median_voting SOURCES median_voting.cpp)
