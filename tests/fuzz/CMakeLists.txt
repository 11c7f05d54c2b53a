# Fuzz targets (tests/fuzz/fuzz_*.cpp). With EDDY_BUILD_FUZZ (clang only; scripts/fuzz configures it) each is
# a libFuzzer program; otherwise each is built with replay_main.cpp and ctest runs it over its seed corpus,
# so every stored input stays a regression test in the ordinary and sanitizer builds.
set(EDDY_FUZZ_TARGETS scene set_parameter npy cli_args)
foreach(target ${EDDY_FUZZ_TARGETS})
  if(EDDY_BUILD_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${target} fuzz_${target}.cpp replay_main.cpp)
    set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${target})
    if(target STREQUAL "scene")
      list(APPEND corpus ${EDDY_ASSET_DIR}/scenes)
    endif()
    add_test(NAME fuzz_${target}_seeds COMMAND fuzz_${target} ${corpus})
    set_tests_properties(fuzz_${target}_seeds PROPERTIES TIMEOUT 300)
  endif()
  target_link_libraries(fuzz_${target} PRIVATE eddy_cli_options)
endforeach()
