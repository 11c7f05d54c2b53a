# Mirrors sim/: one folder per stage folder, the World, splat, emitters and operations here.
add_subdirectory(velocity)
add_subdirectory(dynamics)
add_subdirectory(neighbors)
add_subdirectory(surface)
eddy_add_test(sim_tests SOURCES splat_test.cpp world_test.cpp emitters_test.cpp operations_test.cpp health_test.cpp
              checkpoint_test.cpp thermo/thermo_test.cpp bodies/walls_test.cpp bodies/bodies_test.cpp
              bodies/mesh_test.cpp bodies/body_heat_test.cpp liquid/liquid_test.cpp
              liquid/viscosity_test.cpp
              LIBS eddy_sim)

# Long physics runs (a minute or less each): labelled so a sanitizer build may leave them out, and built only
# with EDDY_BUILD_PHYSICS_TESTS.
if(EDDY_BUILD_PHYSICS_TESTS)
add_executable(stability_tests stability_test.cpp bodies/bodies_physics_test.cpp liquid/liquid_physics_test.cpp)
target_link_libraries(stability_tests PRIVATE eddy_sim GTest::gtest_main)
eddy_module_root(stability_tests tests PRIVATE)
target_compile_definitions(stability_tests PRIVATE EDDY_ASSET_DIR="${EDDY_ASSET_DIR}")
# The shipped scenes' 1000-step runs are the longest physics tests and are parallel throughout: ctest gives
# each both cores (PROCESSORS 2) instead of running it beside another test.
gtest_discover_tests(stability_tests DISCOVERY_TIMEOUT 30 TEST_FILTER "-Scenes/ShippedScene.*"
                     PROPERTIES LABELS physics TIMEOUT 300)
gtest_discover_tests(stability_tests DISCOVERY_TIMEOUT 30 TEST_FILTER "Scenes/ShippedScene.*"
                     PROPERTIES LABELS physics TIMEOUT 300 PROCESSORS 2)
endif()
