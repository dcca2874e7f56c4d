add_executable(formation-agent main.cpp)
target_link_libraries(formation-agent PRIVATE formation_dds formation_scenario formation_core)
