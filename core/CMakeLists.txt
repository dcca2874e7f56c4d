# The mathematics: Eigen only. No DDS, YAML, logging or I/O. A shared library: plugins
# (core/plugin.hpp) link it too, so the executables and every plugin share one catalogue and
# one copy of the kinds' base classes.
add_library(formation_core SHARED
  graph.cpp
  formation.cpp
  trajectory.cpp
  signal.cpp
  model/rk4.cpp
  model/plants.cpp
  model/sensor.cpp
  control/consensus.cpp
  control/state.cpp
  control/tracker.cpp
  control/agent.cpp
  control/realtime_policy.cpp
  metrics/metrics.cpp
  sim/simulator.cpp
  network/link_model.cpp
  sim/runtime.cpp
  params.cpp
  catalog.cpp
  # The seeds' controllers and robot models, one module per seed.
  seeds/seed000_kinds.cpp
  seeds/seed000_adp.cpp
  seeds/seed001_platform.cpp
  seeds/seed001_arm.cpp
  seeds/seed002_dc_motor.cpp
  seeds/seed003_two_wheel.cpp
  seeds/seed003_roller_racer.cpp
  seeds/seed004_pioneer.cpp
)
target_include_directories(formation_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/formation>)
target_link_libraries(formation_core PUBLIC Eigen3::Eigen)
set_target_properties(formation_core PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME core
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# Calls inside the library may be inlined as in a static one (no symbol interposition).
target_compile_options(formation_core PRIVATE -fno-semantic-interposition)
