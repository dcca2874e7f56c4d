# The live view's web server (cpp-httplib) and its page, built into the library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

file(GLOB page_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/page/*)
set(assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/assets.cpp)
add_custom_command(OUTPUT ${assets_cpp}
  COMMAND ${CMAKE_COMMAND} -DPAGE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/page -DOUT=${assets_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${page_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  VERBATIM)

add_library(formation_view STATIC server.cpp ${assets_cpp})
target_include_directories(formation_view PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(formation_view PUBLIC nlohmann_json::nlohmann_json PRIVATE PkgConfig::HTTPLIB)
set_target_properties(formation_view PROPERTIES POSITION_INDEPENDENT_CODE ON)
