# Unit, closed-loop and CLI tests. Each test binary is registered with CTest per test case.
function(formation_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE formation_core GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FORMATION_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

formation_add_test(test_graph test_graph.cpp)
formation_add_test(test_formation test_formation.cpp)
formation_add_test(test_trajectory test_trajectory.cpp)
formation_add_test(test_signal test_signal.cpp)
formation_add_test(test_plants test_plants.cpp)
formation_add_test(test_trackers test_trackers.cpp)
formation_add_test(test_consensus test_consensus.cpp)
formation_add_test(test_metrics test_metrics.cpp)
formation_add_test(test_network test_network.cpp)
formation_add_test(test_link_memory test_link_memory.cpp)
formation_add_test(test_sensor test_sensor.cpp)
target_link_libraries(test_sensor PRIVATE formation_scenario)
formation_add_test(test_actuators test_actuators.cpp)
target_link_libraries(test_actuators PRIVATE formation_scenario)
formation_add_test(test_reference test_reference.cpp)
target_link_libraries(test_reference PRIVATE formation_scenario)
# The seeds' controllers and their papers' claims (one file per seed).
formation_add_test(test_seed000 test_seed000.cpp)
formation_add_test(test_seed001 test_seed001.cpp)
target_link_libraries(test_seed001 PRIVATE formation_scenario)
formation_add_test(test_seed001_arm test_seed001_arm.cpp)
target_link_libraries(test_seed001_arm PRIVATE formation_scenario)
formation_add_test(test_seed002 test_seed002.cpp)
formation_add_test(test_seed003 test_seed003.cpp)
formation_add_test(test_seed003_roller_racer test_seed003_roller_racer.cpp)
target_link_libraries(test_seed003_roller_racer PRIVATE formation_scenario)
formation_add_test(test_seed004 test_seed004.cpp)
formation_add_test(test_closed_loop test_closed_loop.cpp)
target_link_libraries(test_closed_loop PRIVATE formation_scenario)
formation_add_test(test_view test_view.cpp)
target_link_libraries(test_view PRIVATE formation_view PkgConfig::HTTPLIB)
formation_add_test(test_scenario test_scenario.cpp)
target_link_libraries(test_scenario PRIVATE formation_scenario)
formation_add_test(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_cli formation)

# Plugins: the example plugin (examples/plugin) built in the tree, and two that must be
# refused (another API version, a name clash). The test may run beside others: it only loads
# libraries into its own process.
add_library(example_kinds MODULE ${PROJECT_SOURCE_DIR}/examples/plugin/example_kinds.cpp)
target_link_libraries(example_kinds PRIVATE formation_core)
foreach(p wrong_version clash)
  add_library(test_plugin_${p} MODULE plugins/${p}.cpp)
  target_link_libraries(test_plugin_${p} PRIVATE formation_core)
endforeach()
formation_add_test(test_plugins test_plugins.cpp)
target_link_libraries(test_plugins PRIVATE formation_scenario)
target_compile_definitions(test_plugins PRIVATE
  EXAMPLE_PLUGIN="$<TARGET_FILE:example_kinds>"
  WRONG_VERSION_PLUGIN="$<TARGET_FILE:test_plugin_wrong_version>"
  CLASH_PLUGIN="$<TARGET_FILE:test_plugin_clash>"
  CORE_LIBRARY="$<TARGET_FILE:formation_core>")
add_dependencies(test_plugins example_kinds test_plugin_wrong_version test_plugin_clash)

# `formation schema` against Debian's JSON Schema validator: every shipped and resolved
# scenario valid, what the reader refuses invalid (tests/test_schema.py).
add_test(NAME scenario_schema
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_schema.py $<TARGET_FILE:formation>
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE:example_kinds>)
set_tests_properties(scenario_schema PROPERTIES TIMEOUT 300)

# The plot script's own test (Debian's python3 with matplotlib).
add_test(NAME plot_script COMMAND /usr/bin/python3 -m unittest -v test_plot_run
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tools)
set_tests_properties(plot_script PROPERTIES TIMEOUT 300)

# The process layer without DDS: realtime stale-input policy, mailbox, re-send history.
formation_add_test(test_process test_process.cpp)
target_include_directories(test_process PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_process PRIVATE nlohmann_json::nlohmann_json)

# DDS: loopback-only proof of the transport profiles.
formation_add_test(test_dds test_dds.cpp)
target_link_libraries(test_dds PRIVATE formation_dds)

# Multi-process tests through `formation run`. They run one at a time (RUN_SERIAL): each
# launches up to 42 processes, and the realtime ones must not compete with each other for the
# two cores.
add_executable(test_run test_run.cpp)
target_link_libraries(test_run PRIVATE formation_core GTest::gtest_main nlohmann_json::nlohmann_json formation_dds)
target_compile_definitions(test_run PRIVATE
  FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FORMATION_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
gtest_discover_tests(test_run DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
add_dependencies(test_run formation formation-leader formation-plant formation-agent formation-monitor)

# Theory checks of the fault experiments (delay margins, pure transmission delay, loss). They
# keep both cores busy, so they too run alone (not beside a lockstep multi-process test).
add_executable(test_theory test_theory.cpp)
target_link_libraries(test_theory PRIVATE formation_core formation_scenario GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_theory PRIVATE
  FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FORMATION_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
gtest_discover_tests(test_theory DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
add_dependencies(test_theory formation)

# The installed package, used from outside the source and build trees (tests/test_install.sh):
# sim, plot, a lockstep run and a find_package(formation) project. Serial: it runs 11 processes.
add_test(NAME install_tree
         COMMAND ${PROJECT_SOURCE_DIR}/tests/test_install.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} 205)
set_tests_properties(install_tree PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# Explicit controller state: names, the log, and a restore that continues a run exactly.
formation_add_test(test_controller_state test_controller_state.cpp)
target_link_libraries(test_controller_state PRIVATE formation_scenario formation_io)

# The Python module (python/): tests/test_python.py, and the example script, from the build tree.
add_test(NAME python_module
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_python.py
                 $<TARGET_FILE_DIR:formation> ${PROJECT_SOURCE_DIR})
add_test(NAME python_example
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/examples/python/seed000_adp_vs_fl.py
                 --out ${CMAKE_CURRENT_BINARY_DIR}/python_example)
set_tests_properties(python_module python_example PROPERTIES TIMEOUT 300
                     ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
add_test(NAME python_compare_example
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/examples/python/compare_trackers.py)
set_tests_properties(python_compare_example PROPERTIES TIMEOUT 300
                     ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
                     PASS_REGULAR_EXPRESSION "\\| python \\| py_filtered_pd \\| double_integrator \\| 0\\.04")

# A run on two hosts with separate network stacks (tests/hosts/netns_run.sh): two network
# namespaces joined by a veth pair, docker/entrypoint.sh in each, UDP only. Root only (skipped
# otherwise); serial: one of its runs is realtime. The second fails on purpose mid-run and
# checks that nothing is left behind.
add_test(NAME hosts_netns
         COMMAND ${PROJECT_SOURCE_DIR}/tests/hosts/netns_run.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/hosts_netns 186)
add_test(NAME hosts_netns_cleanup_on_failure
         COMMAND ${PROJECT_SOURCE_DIR}/tests/hosts/netns_cleanup.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/hosts_netns_cleanup 187)
set_tests_properties(hosts_netns hosts_netns_cleanup_on_failure PROPERTIES
                     TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

# docker/ without docker: the compose file and its scenario agree (tests/test_docker.py).
add_test(NAME docker_files
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/test_docker.py $<TARGET_FILE:formation>
                 ${PROJECT_SOURCE_DIR})

# The ROS 2 interface package ros2/formation (msg/*.msg, package.xml) is current with the IDL.
add_test(NAME ros2_message_package
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/idl_to_msg.py
                 ${PROJECT_SOURCE_DIR}/idl/formation.idl ${PROJECT_SOURCE_DIR}/ros2/formation --check)

# The live view in headless Chromium: a realtime run with its page, the page's fault and
# restart controls, a replay, the refusal of a non-loopback address (tests/view/).
add_test(NAME view_browser
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/view/test_view_browser.py
                 $<TARGET_FILE:formation> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/view_browser 189)
set_tests_properties(view_browser PROPERTIES TIMEOUT 400)
