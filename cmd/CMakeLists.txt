file(GLOB LENSMAP_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(lensmap ${LENSMAP_CMD_SOURCES})
target_link_libraries(lensmap PRIVATE lensmap_lib CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(lensmap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
