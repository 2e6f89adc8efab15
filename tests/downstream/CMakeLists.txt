# A separate project that consumes an installed smctune through its CMake package.
cmake_minimum_required(VERSION 3.20)
project(smctune_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(smctune 0.1 REQUIRED)
add_executable(downstream main.cpp)
target_link_libraries(downstream PRIVATE smctune::core smctune::optim)
