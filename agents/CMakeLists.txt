add_executable(formation-agent main.cpp agent.cpp lockstep.cpp realtime.cpp)
target_link_libraries(formation-agent PRIVATE formation_process formation_io formation_dds formation_scenario formation_core)
