eddy_add_bench(bench_surface SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/bench_surface.cpp LIBS eddy_surface)
