eddy_add_test(velocity_tests SOURCES kernels_test.cpp treecode_test.cpp LIBS eddy_sim)
