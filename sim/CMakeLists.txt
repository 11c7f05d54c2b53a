# The surface stages (identification + Eikonal) are their own library: they depend on engine/ only, so the
# `eddy sdf` tool and outside users can take them without the particle simulation.
add_subdirectory(surface)

add_library(eddy_sim STATIC)
target_link_libraries(eddy_sim PUBLIC eddy_engine eddy_surface)
eddy_module_root(eddy_sim sim)
# Each stage folder adds its own sources with target_sources(eddy_sim ...).
add_subdirectory(velocity)
add_subdirectory(dynamics)
add_subdirectory(neighbors)
target_sources(eddy_sim PRIVATE
  vortons.cpp
  emitters.cpp
  density_splat.cpp
  diagnostics.cpp
  health.cpp
  stage.cpp
  world.cpp
  world_state.cpp
  particle_ops.cpp
)
add_subdirectory(stages)
add_subdirectory(thermo)
add_subdirectory(bodies)
add_subdirectory(liquid)
