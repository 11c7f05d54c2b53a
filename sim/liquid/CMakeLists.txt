# The free-surface liquid (flip_solver.h) and the stage that runs it in place of the vortex dynamics.
target_sources(eddy_sim PRIVATE flip_solver.cpp liquid_stage.cpp liquid_emitters.cpp viscosity.cpp)
