# eddy-demo: GLFW + Dear ImGui viewer. eddy_demo_ui holds everything but the window (panels, simulation
# thread, parameter panel, capture), so tests drive it through OSMesa without GLFW.
find_package(glfw3 3.3 REQUIRED CONFIG)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(Threads REQUIRED)

# Debian's prebuilt OpenGL3 backend loads GL through gl3w (libGL.so.1), which fails under OSMesa; compile the
# backends from the package's own 1.86 sources so they match libimgui.a, loading GL through our glad.
set(EDDY_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)
add_library(eddy_imgui_opengl3 OBJECT ${EDDY_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp)
target_compile_definitions(eddy_imgui_opengl3 PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
target_compile_options(eddy_imgui_opengl3 PRIVATE -include glad/gl.h -w)  # upstream code: not ours to lint
target_include_directories(eddy_imgui_opengl3 PUBLIC /usr/include/imgui/backends)
target_link_libraries(eddy_imgui_opengl3 PUBLIC PkgConfig::IMGUI eddy_glad)

add_library(eddy_imgui_glfw OBJECT ${EDDY_IMGUI_BACKENDS}/imgui_impl_glfw.cpp)
target_compile_options(eddy_imgui_glfw PRIVATE -include glad/gl.h -w)
target_include_directories(eddy_imgui_glfw PUBLIC /usr/include/imgui/backends)
target_link_libraries(eddy_imgui_glfw PUBLIC PkgConfig::IMGUI eddy_glad glfw)

add_library(eddy_demo_ui STATIC
  bodies_panel.cpp
  body_picking.cpp
  demo_ui.cpp
  frame_capture.cpp
  parameter_panel.cpp
  simulation_thread.cpp
)
target_link_libraries(eddy_demo_ui PUBLIC eddy_app_common eddy_sim eddy_render eddy_glad eddy_imgui_opengl3
                                          PkgConfig::IMGUI Threads::Threads)
target_compile_definitions(eddy_demo_ui PRIVATE EDDY_ASSET_DIR="${EDDY_ASSET_DIR}")
eddy_module_root(eddy_demo_ui apps/eddy-demo)

add_executable(eddy-demo main.cpp)
target_link_libraries(eddy-demo PRIVATE eddy_demo_ui eddy_imgui_opengl3 eddy_imgui_glfw eddy_render_window)
target_compile_definitions(eddy-demo PRIVATE EDDY_ASSET_DIR="${EDDY_ASSET_DIR}")
eddy_target_flags(eddy-demo)
