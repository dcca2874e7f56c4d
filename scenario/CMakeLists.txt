# YAML scenario -> typed, validated config; config -> core objects.
add_library(formation_scenario STATIC
  scenario.cpp
  yaml_reader.cpp
  param_io.cpp
  build.cpp
  fault.cpp
  plugins.cpp
  schema.cpp
)
target_include_directories(formation_scenario PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(formation_scenario PUBLIC formation_core PRIVATE yaml-cpp nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# Linked into the Python module (a shared object) too.
set_target_properties(formation_scenario PROPERTIES POSITION_INDEPENDENT_CODE ON)
