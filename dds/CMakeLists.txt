# Fast DDS adapters: participant + transport profiles, QoS, topic names, typed endpoints.
add_library(formation_dds STATIC
  participant.cpp
  endpoint.cpp
)
target_include_directories(formation_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(formation_dds PUBLIC formation_idl fastrtps fastcdr)
