eddy_add_test(poisson_tests SOURCES poisson_test.cpp LIBS eddy_sim)
