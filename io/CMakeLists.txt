# Run directory: manifest.json, states.csv, metrics.csv, summary.json.
add_library(formation_io STATIC
  run_dir.cpp
  controller_state.cpp
  plant_state.cpp
)
target_include_directories(formation_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(formation_io PUBLIC formation_core formation_scenario
  PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(formation_io PRIVATE
  FORMATION_VERSION="${PROJECT_VERSION}" FORMATION_GIT_COMMIT="${FORMATION_GIT_COMMIT}")
# Linked into the Python module (a shared object) too.
set_target_properties(formation_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
