# Raymarcher frame and SDF upload times through OSMesa (LP_NUM_THREADS=2 unless set).
eddy_add_bench(bench_render SOURCES bench_render.cpp LIBS eddy_render)
