eddy_add_test(apps_tests SOURCES cli_test.cpp reliability_test.cpp LIBS eddy_engine nlohmann_json::nlohmann_json)
add_dependencies(apps_tests eddy)
target_compile_definitions(apps_tests PRIVATE EDDY_EXECUTABLE="$<TARGET_FILE:eddy>")
