# Small pieces the command-line tools share.
add_library(axis_tool_common STATIC json_out.cpp python_script.cpp)
target_include_directories(axis_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(axis_tool_common PRIVATE AXIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(axis_tool_common PUBLIC nlohmann_json::nlohmann_json CLI11::CLI11)
