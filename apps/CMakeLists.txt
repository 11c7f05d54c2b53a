add_library(eddy_cli STATIC
  eddy/cli.cpp
  eddy/scene_render.cpp
  eddy/command_run.cpp
  eddy/command_render.cpp
  eddy/command_sdf.cpp
)
target_link_libraries(eddy_cli PUBLIC eddy_sim eddy_render)

add_executable(eddy eddy/main.cpp)
target_link_libraries(eddy PRIVATE eddy_cli)
