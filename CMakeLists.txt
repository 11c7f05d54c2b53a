cmake_minimum_required(VERSION 3.25)
project(eddy VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g -DNDEBUG")

option(EDDY_NATIVE_V3 "Compile for x86-64-v3 (AVX2/FMA); off keeps the binaries portable" OFF)
option(EDDY_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EDDY_BUILD_BENCH "Build the Google Benchmark programs" ON)
# The long physics runs (tests/sim stability_tests, ctest label "physics"); the default sanitizer suite,
# which leaves them out, does not build them either.
option(EDDY_BUILD_PHYSICS_TESTS "Build the long physics runs (ctest label physics)" ON)
set(EDDY_SANITIZE "" CACHE STRING "Sanitizers to enable: address,undefined or thread")
# Sources compiled without EDDY_SANITIZE: the treecode's unrolled SIMD translations take about 6 minutes to
# build with ASan + UBSan (20 s without), more than the rest of the sanitizer build together. Set it empty
# to instrument everything.
set(EDDY_SANITIZE_SKIP "sim/velocity/treecode_solver.cpp" CACHE STRING "Sources built without EDDY_SANITIZE")
option(EDDY_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; see scripts/fuzz)" OFF)
# Which code libFuzzer's coverage instrumentation guides: "inputs" (the readers and parsers in engine/ and
# the CLI options, where the inputs' structure is decided) or "all" (the simulation too). Coverage
# instrumentation of every comparison slows the numerical loops by 10-40x, so the sanitizer build that also
# runs the test suite takes "inputs"; a dedicated fuzzing build can take "all".
set(EDDY_FUZZ_COVERAGE "inputs" CACHE STRING "Code instrumented for libFuzzer coverage: inputs or all")
set_property(CACHE EDDY_FUZZ_COVERAGE PROPERTY STRINGS inputs all)

# Flags of Eddy's own targets (not global: third-party sources built here, such as the ImGui backends and
# glad, keep theirs). The sanitizer flags below stay global: instrumentation must cover every object linked.
set(EDDY_TARGET_FLAGS -Wall -Wextra)
if(EDDY_NATIVE_V3)
  list(APPEND EDDY_TARGET_FLAGS -march=x86-64-v3)
endif()
function(eddy_target_flags target)
  target_compile_options(${target} PRIVATE ${EDDY_TARGET_FLAGS})
endfunction()

# eddy_module_root(TARGET PATH [PUBLIC|PRIVATE]): the target's headers are included as "PATH/...", from an
# include root in the build tree that holds PATH alone (a symbolic link to the source folder). A target
# therefore reaches only the headers of the modules it links: sim/ cannot include render/ or apps/, the
# demo cannot include apps/eddy, and the build fails if they try. Also gives the target Eddy's flags.
function(eddy_module_root target path)
  set(visibility PUBLIC)
  if(ARGN)
    set(visibility ${ARGN})
  endif()
  string(MAKE_C_IDENTIFIER "${path}" id)
  set(root "${PROJECT_BINARY_DIR}/include-roots/${id}")
  get_filename_component(parent "${root}/${path}" DIRECTORY)
  file(MAKE_DIRECTORY "${parent}")
  if(NOT EXISTS "${root}/${path}")
    file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${path}" "${root}/${path}" SYMBOLIC)
  endif()
  target_include_directories(${target} ${visibility} $<BUILD_INTERFACE:${root}>)
  eddy_target_flags(${target})
endfunction()
if(EDDY_SANITIZE)
  # Line tables are all a sanitizer report's stack needs (file:line per frame); full debug info of the
  # template-heavy headers (TBB, OpenVDB, GoogleTest, nlohmann-json) made the build much slower for nothing.
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_compile_options(-fsanitize=${EDDY_SANITIZE} -fno-omit-frame-pointer -gline-tables-only)
  else()
    add_compile_options(-fsanitize=${EDDY_SANITIZE} -fno-omit-frame-pointer -g1)
  endif()
  add_link_options(-fsanitize=${EDDY_SANITIZE})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # Instrumented loops do not vectorize; clang says so for every `omp simd` loop.
    add_compile_options(-Wno-pass-failed)
  endif()
endif()

if(EDDY_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "EDDY_BUILD_FUZZ needs clang (CC=clang CXX=clang++)")
  endif()
  # -Wno-psabi: clang notes that the treecode's inline 8-float vector helpers would pass AVX vectors by a
  # different ABI without -mavx; they are always inlined, so no call crosses that ABI.
  add_compile_options(-Wno-psabi)
  if(EDDY_FUZZ_COVERAGE STREQUAL "all")
    add_compile_options(-fsanitize=fuzzer-no-link)
  elseif(NOT EDDY_FUZZ_COVERAGE STREQUAL "inputs")
    message(FATAL_ERROR "EDDY_FUZZ_COVERAGE must be inputs or all, not '${EDDY_FUZZ_COVERAGE}'")
  endif()
endif()
# eddy_fuzz_coverage(TARGET): instrument an input-facing library for libFuzzer coverage.
function(eddy_fuzz_coverage target)
  if(EDDY_BUILD_FUZZ AND EDDY_FUZZ_COVERAGE STREQUAL "inputs")
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

find_package(PkgConfig REQUIRED)
find_package(TBB 2021.8 REQUIRED CONFIG)
find_package(glm REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
include(cmake/openvdb.cmake)

# Where the CLI and tests find shaders, scenes and reference images when run from the build tree.
set(EDDY_ASSET_DIR "${CMAKE_CURRENT_SOURCE_DIR}/assets")

include(GNUInstallDirs)
add_subdirectory(engine)
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(apps)
include(cmake/install.cmake)

if(EDDY_SANITIZE)
  foreach(source ${EDDY_SANITIZE_SKIP})
    # Source properties are per directory: set it in the source's folder and its parent (where a stage
    # folder's target, such as eddy_sim, is defined). Appended, after the options those folders set.
    get_filename_component(folder "${PROJECT_SOURCE_DIR}/${source}" DIRECTORY)
    get_filename_component(parent "${folder}" DIRECTORY)
    set_property(SOURCE "${PROJECT_SOURCE_DIR}/${source}" DIRECTORY "${folder}" "${parent}" APPEND
                 PROPERTY COMPILE_OPTIONS "-fno-sanitize=${EDDY_SANITIZE}")
  endforeach()
endif()

if(EDDY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(EDDY_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
