# axis-stability: the firmware's stability certificate for one parameter set, and its Nyquist plot.
add_executable(axis-stability main.cpp)
target_link_libraries(axis-stability PRIVATE axis_firmware)
# main.cpp locates tools/plot/nyquist_plot.py.
target_compile_definitions(axis-stability PRIVATE AXIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
