# A plugin outside the source tree: a tracker and a consensus law of your own, built against
# the installed formation package.
#
#   cmake -S examples/plugin -B build/example-plugin -DCMAKE_PREFIX_PATH=<formation prefix>
#   cmake --build build/example-plugin
#   formation sim examples/plugin/scenario.yaml --set plugins=[build/example-plugin/libexample_kinds.so]
cmake_minimum_required(VERSION 3.22)
project(formation_example_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(formation 0.1 REQUIRED)

# MODULE: a library that is only ever loaded at run time (dlopen), never linked to.
add_library(example_kinds MODULE example_kinds.cpp)
target_link_libraries(example_kinds PRIVATE formation::core)
