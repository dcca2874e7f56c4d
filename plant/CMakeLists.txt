add_executable(formation-plant main.cpp)
target_link_libraries(formation-plant PRIVATE formation_dds formation_scenario formation_core)
