eddy_add_bench(bench_velocity SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench_velocity.cpp LIBS eddy_sim)
