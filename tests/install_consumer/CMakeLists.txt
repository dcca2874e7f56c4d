# A project outside the source tree that uses the installed formation package, as a user's
# own code would: find_package(formation) and the formation::core target.
cmake_minimum_required(VERSION 3.22)
project(formation_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(formation 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE formation::core)
