# The `formation` command line tool.
add_executable(formation
  main.cpp
  commands.cpp
)
target_link_libraries(formation PRIVATE formation_core formation_scenario formation_io CLI11::CLI11)
target_compile_definitions(formation PRIVATE
  FORMATION_VERSION="${PROJECT_VERSION}" FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
