# OSMesa render tests: silhouettes against projection, shading sanity, surface-less frames, size errors,
# reference images, physical checks (Snell, slice colours, thin sheets), volumes (Beer-Lambert, scattering,
# blackbody emission), solid bodies (silhouettes, occlusion, refraction, shadows) and the orbit camera.
eddy_add_test(render_tests
  SOURCES offscreen_renderer_test.cpp reference_image_test.cpp physical_test.cpp volume_test.cpp body_test.cpp
          orbit_camera_test.cpp reference_scenes.cpp
  LIBS eddy_render)
# Writes the reference PNGs; run only by scripts/regenerate-reference-images.
add_executable(render_reference render_reference.cpp reference_scenes.cpp)
target_link_libraries(render_reference PRIVATE eddy_render)
eddy_module_root(render_reference tests PRIVATE)
