eddy_add_test(particle_ops_tests SOURCES cell_list_test.cpp pse_test.cpp remesh_test.cpp projection_test.cpp LIBS eddy_sim)
