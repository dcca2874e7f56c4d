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

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# libformation_core.so beside bin/ in the build tree and the installed tree alike.
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_subdirectory(core)
add_subdirectory(scenario)
add_subdirectory(io)
add_subdirectory(idl)
add_subdirectory(dds)
add_subdirectory(process)
add_subdirectory(leader)
add_subdirectory(plant)
add_subdirectory(agents)
add_subdirectory(view)
add_subdirectory(monitor)
add_subdirectory(launcher)
add_subdirectory(python)

# `cmake --install build [--prefix P]`: the executables in P/bin, the plot scripts and the
# shipped scenarios in P/share/formation, core's headers in P/include/formation and the shared
# library formation_core in P/lib, with a CMake package (`find_package(formation)`, target
# formation::core), and the Python module in P/lib/python3/dist-packages/formation.
install(TARGETS formation formation-agent formation-plant formation-leader formation-monitor
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/formation/configs)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/formation/examples
        PATTERN "build" EXCLUDE PATTERN "__pycache__" EXCLUDE)
install(FILES LICENSE CITATION.cff README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/formation)
install(DIRECTORY core/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/formation/core
        FILES_MATCHING PATTERN "*.hpp")
install(TARGETS formation_core EXPORT formationTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(FORMATION_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/formation)
install(EXPORT formationTargets NAMESPACE formation:: DESTINATION ${FORMATION_CMAKE_DIR})
configure_package_config_file(cmake/formationConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/formationConfig.cmake INSTALL_DESTINATION ${FORMATION_CMAKE_DIR}
  PATH_VARS CMAKE_INSTALL_BINDIR CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/formationConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/formationConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/formationConfigVersion.cmake
        DESTINATION ${FORMATION_CMAKE_DIR})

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
