# A program outside Eddy's build that uses the installed package, as a game engine would (docs/embedding.md).
# tests/consumer/run.cmake installs Eddy, configures this project against it and runs the program.
cmake_minimum_required(VERSION 3.25)
project(eddy_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(eddy 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE eddy::sim eddy::render)
