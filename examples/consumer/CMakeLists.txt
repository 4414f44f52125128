# A project of someone else's that uses an installed cellmate: find_package(cellmate) and link the layers used.
cmake_minimum_required(VERSION 3.25)
project(cellmate_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(cellmate 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE cellmate::robot cellmate::ik cellmate::control cellmate::planning)
