bearnav_add_test(NAME test_plot SOURCES test_plot.cpp)
