eddy_add_bench(bench_poisson SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench_poisson.cpp LIBS eddy_sim)
