add_library(axis_hal INTERFACE)
target_include_directories(axis_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
