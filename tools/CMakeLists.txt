add_subdirectory(axis_sim)
