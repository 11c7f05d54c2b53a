eddy_add_test(sim_tests SOURCES velocity_test.cpp splat_test.cpp world_test.cpp emitters_test.cpp operations_test.cpp LIBS eddy_sim)
