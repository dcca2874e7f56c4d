cmake_minimum_required(VERSION 3.22)
project(formation VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FORMATION_BUILD_BENCH "Build the Google Benchmark programs under bench/" ON)
option(FORMATION_WERROR "Treat compiler warnings as errors" OFF)

add_compile_options(-Wall -Wextra)
if(FORMATION_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(spdlog REQUIRED)

# The git commit is recorded in every manifest.json.
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE FORMATION_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT FORMATION_GIT_COMMIT)
  set(FORMATION_GIT_COMMIT "unknown")
endif()

add_subdirectory(core)
add_subdirectory(scenario)
add_subdirectory(io)
add_subdirectory(idl)
add_subdirectory(dds)
add_subdirectory(process)
add_subdirectory(leader)
add_subdirectory(plant)
add_subdirectory(agents)
add_subdirectory(monitor)
add_subdirectory(launcher)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(FORMATION_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
