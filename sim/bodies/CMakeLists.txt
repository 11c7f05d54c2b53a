# The scene's solid bodies: walls (walls.h), shapes (shapes.h), the bodies and their reading (bodies.h), their
# no-through flow and motion (body_system.h), and the stage that keeps particles out of them (walls_stage.h).
target_sources(eddy_sim PRIVATE walls.cpp shapes.cpp bodies.cpp body_system.cpp walls_stage.cpp)
