# Walls the fluid meets (walls.h) and the stage that keeps particles out of them (walls_stage.h).
target_sources(eddy_sim PRIVATE walls.cpp walls_stage.cpp)
