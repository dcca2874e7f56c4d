# Message types generated from formation.idl by fastddsgen at build time (never committed).
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
# -typeobject: every type's TypeObject is registered (formationTypeObject.cxx), and Fast DDS
# publishes it with each endpoint's discovery data, so recorders and dynamic-type tools can
# decode the samples without the IDL (tests/test_run.cpp, DiscoveredTypeObjectDecodesSamples).
set(IDL_SOURCES ${IDL_OUT}/formation.cxx ${IDL_OUT}/formationPubSubTypes.cxx
                ${IDL_OUT}/formationTypeObject.cxx)
add_custom_command(
  OUTPUT ${IDL_SOURCES} ${IDL_OUT}/formation.h ${IDL_OUT}/formationPubSubTypes.h
         ${IDL_OUT}/formationTypeObject.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -typeobject -d ${IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/formation.idl
  # fastddsgen makes every message constructor call registerformationTypes(): a TypeObject
  # factory lookup per sample, and concurrent constructors (a listener thread, the main loop)
  # race in it (plants segfaulted). dds::Participant registers them once instead.
  COMMAND sed -i "/^ *registerformationTypes();$/d" ${IDL_OUT}/formation.cxx
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/formation.idl
  COMMENT "fastddsgen formation.idl"
  VERBATIM)
add_library(formation_idl STATIC ${IDL_SOURCES})
target_include_directories(formation_idl PUBLIC ${IDL_OUT})
target_link_libraries(formation_idl PUBLIC fastrtps fastcdr)
# Generated code is not ours to keep warning-free.
target_compile_options(formation_idl PRIVATE -w)
set_target_properties(formation_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
