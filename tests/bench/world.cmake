eddy_add_bench(bench_world SOURCES bench_world.cpp LIBS eddy_sim)
eddy_add_bench(soak SOURCES soak.cpp LIBS eddy_sim)
eddy_add_bench(bench_bodies SOURCES bench_bodies.cpp LIBS eddy_sim)
