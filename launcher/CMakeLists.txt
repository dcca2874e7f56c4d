# The `formation` command line tool.
add_executable(formation
  main.cpp
  commands.cpp
  run.cpp
  supervisor.cpp
  postprocess.cpp
  sweep.cpp
  fault.cpp
  hosts.cpp
  join.cpp
  compare.cpp
  view.cpp
)
target_link_libraries(formation PRIVATE formation_view formation_core formation_scenario formation_io formation_dds formation_process CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(formation PRIVATE FORMATION_VERSION="${PROJECT_VERSION}")

# The plot scripts, where an installed formation looks for them (<prefix>/share/formation/tools,
# beside <prefix>/bin): the build tree gets the same layout, so nothing needs the source path.
set(FORMATION_TOOLS plot_run.py plot_sweep.py plot_compare.py)
set(tools_out ${CMAKE_BINARY_DIR}/share/formation/tools)
set(tools_copied)
foreach(tool ${FORMATION_TOOLS})
  add_custom_command(OUTPUT ${tools_out}/${tool}
    COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/tools/${tool} ${tools_out}/${tool}
    DEPENDS ${PROJECT_SOURCE_DIR}/tools/${tool}
    VERBATIM)
  list(APPEND tools_copied ${tools_out}/${tool})
endforeach()
add_custom_target(formation_tools ALL DEPENDS ${tools_copied})
add_dependencies(formation formation_tools)
list(TRANSFORM FORMATION_TOOLS PREPEND ${PROJECT_SOURCE_DIR}/tools/)
install(PROGRAMS ${FORMATION_TOOLS} DESTINATION ${CMAKE_INSTALL_DATADIR}/formation/tools)
