add_executable(formation-leader main.cpp)
target_link_libraries(formation-leader PRIVATE formation_dds formation_scenario formation_core)
