# Fast DDS adapters: participant + transport profiles, QoS, topic names, typed endpoints.
add_library(formation_dds STATIC
  participant.cpp
  endpoint.cpp
  node.cpp
  convert.cpp
  realtime.cpp
)
target_include_directories(formation_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(formation_dds PUBLIC formation_idl formation_scenario fastrtps fastcdr CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
