# What every process shares, above dds/ and scenario/: command line, scenario loading,
# start/stop protocol, run identity, counters; the lockstep protocol constants.
add_library(formation_process STATIC
  node.cpp
  rate_loop.cpp
)
target_include_directories(formation_process PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(formation_process PUBLIC formation_dds formation_scenario formation_core
  CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
