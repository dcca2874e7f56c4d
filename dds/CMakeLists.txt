# Fast DDS adapters only: participant + transport profiles, QoS, topic names, typed endpoints,
# the mailbox template, message conversions. No scenario, no command line.
add_library(formation_dds STATIC
  participant.cpp
  security.cpp
  ids.cpp
  endpoint.cpp
  convert.cpp
)
target_include_directories(formation_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(formation_dds PUBLIC formation_idl formation_core fastrtps fastcdr spdlog::spdlog)
