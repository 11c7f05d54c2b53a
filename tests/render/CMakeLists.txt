# OSMesa render tests: silhouettes against projection, shading sanity, surface-less frames, size errors.
eddy_add_test(render_tests SOURCES offscreen_renderer_test.cpp LIBS eddy_render)
