add_subdirectory(common)
add_subdirectory(axis_sim)
add_subdirectory(axis_stability)
add_subdirectory(axis_ctl)
