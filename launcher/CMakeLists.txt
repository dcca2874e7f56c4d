# The `formation` command line tool.
add_executable(formation
  main.cpp
  commands.cpp
  run.cpp
  supervisor.cpp
  postprocess.cpp
  sweep.cpp
  fault.cpp
  compare.cpp
)
target_link_libraries(formation PRIVATE formation_core formation_scenario formation_io formation_dds formation_process CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(formation PRIVATE
  FORMATION_VERSION="${PROJECT_VERSION}" FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
