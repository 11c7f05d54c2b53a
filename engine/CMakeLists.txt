add_library(eddy_engine STATIC
  error.cpp
  parallel.cpp
  parameters.cpp
  profiler.cpp
  image.cpp
  json_input.cpp
  memory.cpp
  npy.cpp
  scene.cpp
)
target_include_directories(eddy_engine PUBLIC ${PROJECT_SOURCE_DIR})
eddy_fuzz_coverage(eddy_engine)
target_link_libraries(eddy_engine PUBLIC TBB::tbb glm::glm nlohmann_json::nlohmann_json PRIVATE PkgConfig::STB)
