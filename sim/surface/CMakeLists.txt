add_library(eddy_surface STATIC
  liquid_surface.cpp
  surface_identifier.cpp
  eikonal_solver.cpp
  sweep_strategies.cpp
  feature_transform.cpp
)
target_link_libraries(eddy_surface PUBLIC eddy_engine)
target_compile_options(eddy_surface PRIVATE -fvect-cost-model=dynamic -fno-math-errno)
