eddy_add_bench(bench_particles SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench_particles.cpp LIBS eddy_sim)
