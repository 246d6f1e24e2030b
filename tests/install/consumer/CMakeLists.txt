# A project outside the tree that uses an installed meshmatch: tests/install/run.sh.
cmake_minimum_required(VERSION 3.25)
project(meshmatch_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(meshmatch 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE meshmatch::core)
