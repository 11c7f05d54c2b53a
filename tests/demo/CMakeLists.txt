# Demo tests: panels through OSMesa (no GLFW), the simulation thread, and the eddy-demo executable under Xvfb.
if(NOT TARGET eddy_demo_ui)  # EDDY_BUILD_DEMO=OFF
  return()
endif()
eddy_add_test(demo_tests
  SOURCES simulation_thread_test.cpp panels_test.cpp demo_app_test.cpp body_picking_test.cpp
  LIBS eddy_demo_ui eddy_imgui_opengl3 eddy_cli eddy_sim eddy_render eddy_glad)
add_dependencies(demo_tests eddy-demo)
target_compile_definitions(demo_tests PRIVATE EDDY_DEMO_EXE="$<TARGET_FILE:eddy-demo>")
