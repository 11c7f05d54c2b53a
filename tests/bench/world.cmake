eddy_add_bench(bench_world SOURCES bench_world.cpp LIBS eddy_sim)
