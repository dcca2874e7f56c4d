# The `formation` Python module (python/formation): _formation, compiled with pybind11 from
# Debian (pybind11-dev, python3-dev), plus the pure-Python package around it. Built for
# Debian's /usr/bin/python3; in the tree it is build/python/formation (PYTHONPATH=build/python),
# installed in <prefix>/lib/python3/dist-packages/formation.
if(EXISTS /usr/bin/python3 AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_formation MODULE module.cpp)
target_link_libraries(_formation PRIVATE formation_scenario formation_io formation_core)
set(FORMATION_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/formation)
set_target_properties(_formation PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${FORMATION_PYTHON_DIR}
  # installed: <prefix>/lib/python3/dist-packages/formation -> <prefix>/lib
  INSTALL_RPATH "$ORIGIN/../../..")
# Copied at configure time; CMake re-runs itself when the file changes.
configure_file(formation/__init__.py ${FORMATION_PYTHON_DIR}/__init__.py COPYONLY)

install(TARGETS _formation LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/formation)
install(FILES formation/__init__.py DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/formation)
